#include "frontend/keyframes.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace auvkit::frontend {

std::optional<std::string> KeyframeOptions::check() const {
  std::ostringstream s;
  if (!(min_distance_m > 0) || !std::isfinite(min_distance_m)) {
    s << "keyframes.min_distance_m = " << min_distance_m << ", must be > 0";
  } else if (!(max_interval_s > 0)) {
    s << "keyframes.max_interval_s = " << max_interval_s << ", must be > 0";
  } else if (min_features < 0) {
    s << "keyframes.min_features = " << min_features << ", must be >= 0";
  } else if (!(window_m >= 0) || !std::isfinite(window_m)) {
    s << "keyframes.window_m = " << window_m << ", must be >= 0";
  } else if (!(window_s >= 0) || !std::isfinite(window_s)) {
    s << "keyframes.window_s = " << window_s << ", must be >= 0";
  } else {
    return std::nullopt;
  }
  return s.str();
}

KeyframeSelector::KeyframeSelector(KeyframeOptions options) : options_(options) {
  if (const auto problem = options_.check()) throw core::UsageError(*problem);
}

std::optional<std::size_t> KeyframeSelector::push(const FrameInfo& frame) {
  const std::size_t index = next_index_;
  if (!frame.p_world_m.allFinite() || frame.feature_count < 0) {
    throw core::UsageError("keyframes: frame " + std::to_string(index) +
                           " has a non-finite position or a negative feature count");
  }
  if (previous_ && frame.stamp_ns < previous_->stamp_ns) {
    throw core::UsageError("keyframes: frame " + std::to_string(index) +
                           " is earlier than the frame before it");
  }
  if (previous_) path_m_ += (frame.p_world_m - previous_->p_world_m).norm();
  previous_ = frame;
  ++next_index_;

  std::optional<std::size_t> decided;
  // A window closes with the first frame beyond window_m; that frame may itself open the next window.
  if (window_open_path_m_ &&
      (path_m_ - *window_open_path_m_ > options_.window_m ||
       static_cast<double>(frame.stamp_ns - window_open_stamp_ns_) * 1e-9 > options_.window_s)) {
    decided = best_index_;
    last_key_path_m_ = best_path_m_;
    last_key_stamp_ns_ = best_stamp_ns_;
    window_open_path_m_.reset();
  }
  const bool rich = frame.feature_count >= options_.min_features;
  if (window_open_path_m_) {
    if (rich && frame.feature_count > best_features_) {
      best_index_ = index, best_features_ = frame.feature_count, best_path_m_ = path_m_;
      best_stamp_ns_ = frame.stamp_ns;
    }
    return decided;
  }
  const bool due = !last_key_path_m_ || path_m_ - *last_key_path_m_ >= options_.min_distance_m ||
                   static_cast<double>(frame.stamp_ns - last_key_stamp_ns_) * 1e-9 >= options_.max_interval_s;
  if (due && rich) {
    window_open_path_m_ = path_m_;
    window_open_stamp_ns_ = frame.stamp_ns;
    best_index_ = index, best_features_ = frame.feature_count, best_path_m_ = path_m_;
    best_stamp_ns_ = frame.stamp_ns;
  }
  return decided;
}

std::optional<std::size_t> KeyframeSelector::finish() {
  if (!window_open_path_m_) return std::nullopt;
  window_open_path_m_.reset();
  last_key_path_m_ = best_path_m_;
  last_key_stamp_ns_ = best_stamp_ns_;
  return best_index_;
}

std::vector<std::size_t> select_keyframes(std::span<const FrameInfo> frames, const KeyframeOptions& options) {
  KeyframeSelector selector(options);
  std::vector<std::size_t> out;
  for (const FrameInfo& f : frames) {
    if (const auto k = selector.push(f)) out.push_back(*k);
  }
  if (const auto k = selector.finish()) out.push_back(*k);
  return out;
}

}  // namespace auvkit::frontend
