// sonar-decode: native sonar and navigation logs into .auv (docs/tools/sonar-decode.md).
#include "tools/sonar_decode.h"

int main(int argc, char** argv) { return auvkit::tools::sonar_decode_main(argc, argv); }
