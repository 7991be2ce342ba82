// auv-eval: measure auvkit products in .auv files against the ground truth (/truth/*) with the metrics of
// lib/eval (docs/tools/auv-eval.md). Subcommands:
//   auv-eval trajectory EST.auv [TRUTH.auv]   ATE and RPE of /nav/pose (or any NavState,
//                                             PoseWithCovariance or Trajectory topic) against /truth/pose
//   auv-eval detections DET.auv [TRUTH.auv]   precision, recall, F1 of /detect/* against /truth/objects
//   auv-eval tracking TRACKS.auv [TRUTH.auv]  OSPA, GOSPA, CLEAR MOT of /track against /truth/objects
// Without TRUTH the truth topics are read from the first file. A table on standard output, or --json.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/cli.h"
#include "core/summary.h"
#include "eval/detection.h"
#include "eval/tracking.h"
#include "eval/trajectory.h"

namespace auvkit::tools {

// The library calls behind the subcommands (tests and auv-runner call them directly).
// Reads every pose on `topic` (exact name; NavState, PoseWithCovariance or Trajectory messages; a
// Trajectory's poses replace earlier ones with the same stamp). Damaged records are counted in
// `summary` (exit 4). Throws core::InputError (exit 3) for a missing file or when no pose is on `topic`.
eval::Trajectory read_trajectory(const std::string& path, const std::string& topic,
                                 core::RunSummary& summary);
// Every detection with a world position on the topics matching `topic_regex` (auvkit.Detections), pooled.
// Throws core::InputError when no topic matches or no Detections message is found.
std::vector<eval::ObjectPoint> read_detections(const std::string& path, const std::string& topic_regex,
                                               core::RunSummary& summary);
// The true objects on `topic` (auvkit.TruthObjects): the union over messages by id, the latest position.
std::vector<eval::ObjectPoint> read_truth_objects(const std::string& path, const std::string& topic,
                                                  core::RunSummary& summary);

// One frame per auvkit.Tracks message on `topic` (estimates only; truth left empty), in time order.
std::vector<eval::TrackingFrame> read_track_frames(const std::string& path, const std::string& topic,
                                                   bool all_statuses, core::RunSummary& summary);
// Every auvkit.TruthObjects message on `topic`, by stamp.
std::map<uint64_t, std::vector<eval::ObjectPoint>> read_truth_snapshots(const std::string& path,
                                                                        const std::string& topic,
                                                                        core::RunSummary& summary);

std::vector<core::Subcommand> auv_eval_commands();
int auv_eval_main(int argc, char** argv);

}  // namespace auvkit::tools
