// auv-eval: measure auvkit products against ground truth (docs/tools/auv-eval.md).
#include "tools/auv_eval.h"

int main(int argc, char** argv) { return auvkit::tools::auv_eval_main(argc, argv); }
