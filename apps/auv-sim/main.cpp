// auv-sim: simulate a whole AUV mission with ground truth (docs/tools/auv-sim.md).
#include "tools/auv_sim.h"

int main(int argc, char** argv) { return auvkit::tools::auv_sim_main(argc, argv); }
