// Keyframe selection by distance travelled and feature richness (HAUV; docs/slam/frontends.md).
//
// A frame is due once the vehicle has travelled min_distance_m along its path since the last keyframe,
// or max_interval_s has passed. From then on the first frame with at least min_features features opens a
// window of window_m further travel (or window_s, whichever ends first); the richest frame in that window
// (the first of equals) becomes the keyframe. Frames with fewer features never open or win a window, so a
// feature-poor stretch gives no keyframe however long it is (odometry spans it), and a rich one gives one
// about every min_distance_m. The very first keyframe is chosen the same way, with the first frame due.
//
// Streaming: push() every frame in time order; a decision is known only when its window closes, so
// push() returns the keyframe chosen when the frame closes a window, and finish() the one left open.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace auvkit::frontend {

struct KeyframeOptions {
  // Path length since the last keyframe before the next is due, m, > 0. Default 1.0 (for an FLS fan
  // 10 m deep, successive keyframes then share most of their view: NDT between them is well posed).
  double min_distance_m = 1.0;
  // Time since the last keyframe after which the next is due even without travel (a hovering vehicle),
  // s, > 0. Default 30.
  double max_interval_s = 30.0;
  // Features a frame needs to be a keyframe, >= 0. Default 90 (NdtOptions::min_matched: fewer cannot
  // pass registration).
  int min_features = 90;
  // Travel after the window opens during which a richer frame replaces the candidate, m, >= 0.
  // Default 0.5.
  double window_m = 0.5;
  // ... or this much time after it opened, s, >= 0 (so that a hovering vehicle's window closes).
  // Default 2.
  double window_s = 2.0;

  // nullopt, or what is wrong: "keyframes.min_distance_m = 0, must be > 0".
  std::optional<std::string> check() const;
};

struct FrameInfo {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();  // the vehicle's estimated position
  int feature_count = 0;
};

class KeyframeSelector {
 public:
  // Throws core::UsageError for bad options.
  explicit KeyframeSelector(KeyframeOptions options = {});

  // The frame's index is the count of frames pushed before it. Returns the index of a keyframe decided
  // by this frame (always an earlier or this frame), or nullopt. Throws core::UsageError for a stamp
  // earlier than the previous frame's, a non-finite position or a negative feature count.
  std::optional<std::size_t> push(const FrameInfo& frame);
  // The keyframe of a window still open at the end, or nullopt.
  std::optional<std::size_t> finish();

 private:
  KeyframeOptions options_;
  std::size_t next_index_ = 0;
  std::optional<FrameInfo> previous_;
  double path_m_ = 0;  // path length from the first frame
  // The last keyframe's path length and stamp (none yet: due at once).
  std::optional<double> last_key_path_m_;
  std::uint64_t last_key_stamp_ns_ = 0;
  // The open window: where it opened and the best frame so far.
  std::optional<double> window_open_path_m_;
  std::uint64_t window_open_stamp_ns_ = 0;
  std::size_t best_index_ = 0;
  int best_features_ = -1;
  double best_path_m_ = 0;
  std::uint64_t best_stamp_ns_ = 0;
};

// All keyframes of a sequence, in order.
std::vector<std::size_t> select_keyframes(std::span<const FrameInfo> frames,
                                          const KeyframeOptions& options = {});

}  // namespace auvkit::frontend
