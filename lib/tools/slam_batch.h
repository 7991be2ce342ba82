// slam-batch: pose-graph SLAM (docs/tools/slam-batch.md).
//
//   slam-batch solve torus3D.g2o -o torus3D-solved.g2o --tum torus3D.tum
//   slam-batch evaluate torus3D.g2o --solution torus3D-solved.g2o
//   slam-batch convert csail.toro -o csail.g2o
//
// `solve` reads a graph file (g2o, TORO, iSAM), checks and repairs its information matrices, rejects
// inconsistent loop closures (PCM and/or GNC), initialises (chordal relaxation by default), optimises on
// Ceres and writes the graph, the trajectory (TUM, KITTI), landmarks and per-pose covariances. Its
// summary gives the SE-Sync objective (the accuracy yardstick of docs/slam/objective.md) at the file's
// guess, after initialisation and at the solution.
#pragma once

#include <vector>

#include "core/cli.h"

namespace auvkit::tools {

std::vector<core::Subcommand> slam_batch_subcommands();
int slam_batch_main(int argc, char** argv);

}  // namespace auvkit::tools
