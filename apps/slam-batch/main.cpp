// slam-batch: docs/tools/slam-batch.md.
#include "tools/slam_batch.h"

int main(int argc, char** argv) { return auvkit::tools::slam_batch_main(argc, argv); }
