// Trajectory text files: TUM (`stamp tx ty tz qx qy qz qw`) and KITTI (the 3x4 row-major [R | t] per
// line), for slam-batch's outputs and auv-eval's inputs (docs/slam/graph_files.md, "Trajectories").
//
// Poses are T_world_body. Writers throw core::OutputError when writing fails; readers throw
// core::InputError naming the file and "line N" for a malformed line (wrong count, not a number, not
// finite, a zero quaternion, a matrix that is not a rotation). Lines that are blank or start with '#'
// are skipped.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "geo/pose.h"
#include "posegraph/graph.h"

namespace auvkit::posegraph {

// (stamp, T_world_body): the stamp in seconds (TUM), or the 0-based line index (KITTI has no time).
using StampedPose = std::pair<double, geo::Pose3>;

// One line per pose of the graph, in the graph's pose order. The stamp is stamp_ns in seconds with
// exactly 9 decimals (integer arithmetic, no rounding) when the vertex has one, else the vertex id.
void write_tum(const PoseGraph& graph, std::ostream& out);
void write_tum(const PoseGraph& graph, const std::filesystem::path& path);
// Stamps written with the shortest text that reads back as the same double.
void write_tum(const std::vector<StampedPose>& poses, std::ostream& out);
void write_tum(const std::vector<StampedPose>& poses, const std::filesystem::path& path);

// One line per pose, r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz, in the graph's pose order.
void write_kitti(const PoseGraph& graph, std::ostream& out);
void write_kitti(const PoseGraph& graph, const std::filesystem::path& path);
void write_kitti(const std::vector<StampedPose>& poses, std::ostream& out);
void write_kitti(const std::vector<StampedPose>& poses, const std::filesystem::path& path);

// `name` is the file name used in error messages.
std::vector<StampedPose> read_tum(std::istream& in, const std::string& name);
std::vector<StampedPose> read_tum(const std::filesystem::path& path);
// The rotation is taken as the nearest unit quaternion of the 3x3 block, which must be a rotation to
// 1e-3 (|R^T R - I| and |det R - 1|; KITTI files print 6 to 9 digits).
std::vector<StampedPose> read_kitti(std::istream& in, const std::string& name);
std::vector<StampedPose> read_kitti(const std::filesystem::path& path);

}  // namespace auvkit::posegraph
