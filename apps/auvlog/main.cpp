// auvlog: look at, cut, convert, combine, check and repair .auv files (docs/tools/auvlog.md).
#include "tools/auvlog.h"

int main(int argc, char** argv) { return auvkit::tools::run_auvlog(argc, argv); }
