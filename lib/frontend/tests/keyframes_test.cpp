// Keyframe selection. Expected values by construction: a straight track at 0.1 m per frame whose feature
// counts are set per stretch, so which frames can be keyframes is known.
#include "frontend/keyframes.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace auvkit::frontend {
namespace {

std::vector<FrameInfo> track(const std::vector<int>& features, double step_m = 0.1, double dt_s = 0.5) {
  std::vector<FrameInfo> frames;
  for (std::size_t i = 0; i < features.size(); ++i) {
    frames.push_back({static_cast<std::uint64_t>(i * dt_s * 1e9), {step_m * i, 0, 10}, features[i]});
  }
  return frames;
}

TEST(Keyframes, FeaturePoorStretchGivesNoneAndRichOneGivesOneEveryDistance) {
  // 10 m rich (frames 0-99), 10 m poor (100-199), 10 m rich (200-299).
  std::vector<int> features(300, 150);
  for (int i = 100; i < 200; ++i) features[i] = 20;
  const auto keys = select_keyframes(track(features), KeyframeOptions{});
  int in_poor = 0, in_first = 0, in_last = 0;
  for (std::size_t k : keys) {
    in_poor += k >= 100 && k < 200;
    in_first += k < 100;
    in_last += k >= 200;
  }
  EXPECT_EQ(in_poor, 0);
  // 10 m at one keyframe per >= 1 m of travel: 10 (the first at frame 0, then every 1 m).
  EXPECT_EQ(in_first, 10);
  EXPECT_GE(in_last, 9);
  EXPECT_EQ(keys.front(), 0u);
  // The first keyframe after the gap is the first rich frame (it is long overdue).
  for (std::size_t k : keys) {
    if (k >= 200) {
      EXPECT_EQ(k, 200u);
      break;
    }
  }
  // Successive keyframes in a uniformly rich stretch are at least min_distance_m apart.
  for (std::size_t i = 1; i < keys.size(); ++i) {
    if (keys[i] < 100) {
      EXPECT_GE(0.1 * (keys[i] - keys[i - 1]), 1.0 - 1e-9);
    }
  }
}

TEST(Keyframes, RichestFrameInTheWindowWins) {
  // After the first keyframe, the frame due at 1 m (index 10) opens a 0.5 m window (indices 10..15);
  // index 13 has the most features and wins, a richer one after the window (index 17) does not.
  std::vector<int> features(20, 100);
  features[13] = 400;
  features[17] = 900;
  const auto keys = select_keyframes(track(features), KeyframeOptions{});
  ASSERT_GE(keys.size(), 2u);
  EXPECT_EQ(keys[0], 0u);
  EXPECT_EQ(keys[1], 13u);
}

TEST(Keyframes, MaxIntervalMakesAHoveringVehicleTakeKeyframes) {
  // Hovering (no travel), a frame every 1 s for 100 s: due every 30 s.
  const auto keys = select_keyframes(track(std::vector<int>(100, 150), 0.0, 1.0), KeyframeOptions{});
  EXPECT_EQ(keys, (std::vector<std::size_t>{0, 30, 60, 90}));
}

TEST(Keyframes, BadInputIsAUsageError) {
  EXPECT_EQ(KeyframeOptions{}.check(), std::nullopt);
  KeyframeOptions o;
  o.min_distance_m = 0;
  EXPECT_EQ(*o.check(), "keyframes.min_distance_m = 0, must be > 0");
  EXPECT_THROW(KeyframeSelector{o}, core::UsageError);
  KeyframeSelector s;
  s.push({10, {0, 0, 0}, 100});
  EXPECT_THROW(s.push({5, {0, 0, 0}, 100}), core::UsageError);
  EXPECT_THROW(s.push({20, {0, 0, 0}, -1}), core::UsageError);
}

}  // namespace
}  // namespace auvkit::frontend
