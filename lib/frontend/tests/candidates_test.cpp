// Link proposals from footprint overlap. Expected values by construction: overlaps of squares and
// triangles computed by hand, fan overlaps against a point-sampling estimate of the intersection area,
// and a lawnmower whose line spacing says which footprints can meet.
#include "frontend/candidates.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::frontend {
namespace {

Polygon square(double x0, double y0, double side) {
  return {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
}

bool inside(const Polygon& p, const Eigen::Vector2d& q) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i], b = p[(i + 1) % p.size()];
    if ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x() < 0) return false;
  }
  return true;
}

TEST(Candidates, ClippingGivesHandComputedAreas) {
  // Unit squares offset by (0.5, 0.25): intersection 0.5 x 0.75.
  const Polygon both = clip_convex(square(0, 0, 1), square(0.5, 0.25, 1));
  EXPECT_NEAR(signed_area(both), 0.375, 1e-12);
  EXPECT_NEAR(footprint_overlap(square(0, 0, 1), square(0.5, 0.25, 1)), 0.375, 1e-12);
  // Disjoint and contained.
  EXPECT_TRUE(clip_convex(square(0, 0, 1), square(2, 0, 1)).empty());
  EXPECT_NEAR(footprint_overlap(square(0, 0, 4), square(1, 1, 1)), 1.0, 1e-12);  // over the smaller
  // A square rotated 45 deg about the centre of another of the same size: the octagon's area is
  // 2 (sqrt 2 - 1) = 0.8284 of the square.
  const Polygon turned = transform(square(-0.5, -0.5, 1), {0, 0, std::numbers::pi / 4});
  EXPECT_NEAR(footprint_overlap(square(-0.5, -0.5, 1), turned), 2 * (std::sqrt(2.0) - 1), 1e-12);
}

TEST(Candidates, FanOverlapMatchesPointSampling) {
  const Polygon fan = sonar_fan_footprint(1, 12, geo::deg_to_rad(90), 16);
  EXPECT_GT(signed_area(fan), 0);
  // Area of the convex hull of an annular sector: sector of radius 12 minus the triangle cut by the near
  // chord, with the far arc inscribed by 16 chords: 0.5 R^2 n sin(fov / n) - 0.5 r^2 sin(fov).
  const double expected =
      0.5 * 144 * 16 * std::sin(std::numbers::pi / 2 / 16) - 0.5 * 1 * std::sin(std::numbers::pi / 2);
  EXPECT_NEAR(signed_area(fan), expected, 1e-9);
  const Polygon a = transform(fan, {0, 0, 0.0});
  const Polygon b = transform(fan, {4, 3, 0.6});
  // Sampling estimate on a 2 cm grid.
  int in_both = 0, in_a = 0;
  for (double x = -1; x < 20; x += 0.02) {
    for (double y = -12; y < 16; y += 0.02) {
      const bool ia = inside(a, {x, y});
      in_a += ia;
      in_both += ia && inside(b, {x, y});
    }
  }
  EXPECT_NEAR(footprint_overlap(a, b), static_cast<double>(in_both) / in_a, 0.005);
}

TEST(Candidates, CameraFootprintOfADownLookingCamera) {
  // Looking straight down from 0 (plane 4 m below): image right = starboard, image top = forward
  // (docs/frames.md), so the footprint is 4 m * (w/2)/fx either side and 4 m * (h/2)/fy fore and aft.
  geo::Pose3 T;
  T.q = geo::from_roll_pitch_yaw(0, -std::numbers::pi / 2, 0) *
        Eigen::Quaterniond(Eigen::Matrix3d((Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished()));
  const Polygon p = camera_footprint(T, 800, 800, 400, 300, 800, 600, 4.0);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_NEAR(signed_area(p), (4.0 * 800 / 800) * (4.0 * 600 / 800), 1e-9);
  double max_x = 0, max_y = 0;
  for (const auto& v : p) max_x = std::max(max_x, std::abs(v.x())), max_y = std::max(max_y, std::abs(v.y()));
  EXPECT_NEAR(max_y, 2.0, 1e-9);
  EXPECT_NEAR(max_x, 1.5, 1e-9);
  // A camera looking forward never meets the seabed with its upper corners.
  EXPECT_THROW(camera_footprint(geo::Pose3{Eigen::Quaterniond(Eigen::Matrix3d(
                                               (Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished())),
                                           {0, 0, 0}},
                                800, 800, 400, 300, 800, 600, 4.0),
               core::UsageError);
}

// Lawnmower: 5 lines 40 m long, 6 m apart, alternating north and south, a keyframe every 2 m, a forward
// fan 1-12 m deep and 90 deg wide. Fans on adjacent lines meet; two lines apart (12 m) only the far
// corners can touch, far less than min_overlap = 0.3; three or more apart never.
struct Lawnmower {
  std::vector<FootprintKeyframe> keyframes;
  std::map<posegraph::Key, int> line_of;
};
Lawnmower lawnmower(double sigma_m) {
  Lawnmower l;
  const Polygon fan = sonar_fan_footprint(1, 12, geo::deg_to_rad(90));
  posegraph::Key id = 0;
  for (int line = 0; line < 5; ++line) {
    for (int s = 0; s <= 20; ++s) {
      const bool north = line % 2 == 0;
      FootprintKeyframe k;
      k.id = id++;
      k.T_world_frame = {north ? 2.0 * s : 40.0 - 2.0 * s, 6.0 * line, north ? 0.0 : std::numbers::pi};
      k.covariance = Eigen::Vector3d(sigma_m * sigma_m, sigma_m * sigma_m, 1e-4).asDiagonal();
      k.footprint = fan;
      l.line_of[k.id] = line;
      l.keyframes.push_back(k);
    }
  }
  return l;
}

TEST(Candidates, LawnmowerProposesAdjacentLinesAndNeverFarOnes) {
  const Lawnmower l = lawnmower(0.3);
  const CandidateOptions options;
  const auto pairs = propose_links(l.keyframes, options);
  std::map<int, int> by_separation;
  std::map<posegraph::Key, int> per_to;
  for (const Candidate& c : pairs) {
    const int separation = std::abs(l.line_of.at(c.from) - l.line_of.at(c.to));
    ++by_separation[separation];
    ++per_to[c.to];
    EXPECT_LE(separation, 1) << c.from << "->" << c.to << " overlap " << c.overlap;
    EXPECT_GE(c.to - c.from, options.min_index_gap);
    EXPECT_GE(c.probability, options.min_probability);
  }
  for (const auto& [to, n] : per_to) EXPECT_LE(n, options.k);
  std::printf("lawnmower: %zu pairs, %d within a line, %d between adjacent lines\n", pairs.size(),
              by_separation[0], by_separation[1]);
  EXPECT_GT(by_separation[1], 40);
  // Every keyframe of lines 1..4 whose counterpart exists is linked to the line before it. Adjacent
  // lines run in opposite directions, so a fan meets the previous line's fans of keyframes about 12 m
  // behind it along track (overlap 0.45 at 14 m, 0.28 at 10 m): a southbound keyframe at x >= 14 m, a
  // northbound one at x <= 26 m has one.
  for (const auto& k : l.keyframes) {
    const int line = l.line_of.at(k.id);
    const double x = k.T_world_frame.x_m;
    if (line == 0 || (line % 2 == 1 && x < 14) || (line % 2 == 0 && x > 26)) continue;
    bool linked = false;
    for (const Candidate& c : pairs) linked |= c.to == k.id && l.line_of.at(c.from) == line - 1;
    EXPECT_TRUE(linked) << "keyframe " << k.id << " on line " << line << " at x " << x;
  }
}

// Uncertainty: a pair whose overlap at the estimate is just above min_overlap is certain with no
// uncertainty and only probable with a large one; a pair just below is proposed only with uncertainty.
TEST(Candidates, UncertaintyTurnsOverlapIntoAProbability) {
  const Polygon sq = square(0, 0, 10);
  auto pair = [&](double offset_m, double sigma_m) {
    std::vector<FootprintKeyframe> k(2);
    k[0].id = 1, k[1].id = 9;
    k[0].footprint = k[1].footprint = sq;
    k[1].T_world_frame = {offset_m, 0, 0};
    k[0].covariance = k[1].covariance = Eigen::Vector3d(sigma_m * sigma_m, sigma_m * sigma_m, 0).asDiagonal();
    CandidateOptions o;
    o.min_index_gap = 1;
    o.min_probability = 0;
    return propose_links(k, o);
  };
  // Overlap = (10 - offset) / 10: 0.35 at 6.5 m, 0.25 at 7.5 m.
  const auto certain = pair(6.5, 0.0);
  ASSERT_EQ(certain.size(), 1u);
  EXPECT_NEAR(certain[0].overlap, 0.35, 1e-12);
  EXPECT_DOUBLE_EQ(certain[0].probability, 1.0);
  const auto uncertain = pair(6.5, 1.0);
  ASSERT_EQ(uncertain.size(), 1u);
  EXPECT_LT(uncertain[0].probability, 1.0);
  EXPECT_GT(uncertain[0].probability, 0.5);
  EXPECT_TRUE(pair(7.5, 0.0).empty());
  const auto maybe = pair(7.5, 1.0);
  ASSERT_EQ(maybe.size(), 1u);
  EXPECT_GT(maybe[0].probability, 0.0);
  EXPECT_NEAR(maybe[0].T_from_to.x_m, 7.5, 1e-12);
}

TEST(Candidates, BadInputIsNamed) {
  EXPECT_EQ(CandidateOptions{}.check(), std::nullopt);
  CandidateOptions o;
  o.k = 0;
  EXPECT_EQ(*o.check(), "candidates.k = 0, must be >= 1");
  std::vector<FootprintKeyframe> k(1);
  k[0].id = 42;
  k[0].footprint = {{0, 0}, {1, 0}};
  try {
    propose_links(k, {});
    FAIL() << "expected a UsageError";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("keyframe 42"), std::string::npos) << e.what();
  }
  k[0].footprint = {{0, 0}, {2, 0}, {1, 0.2}, {2, 2}, {0, 2}};  // a notch: not convex
  EXPECT_THROW(propose_links(k, {}), core::UsageError);
  k[0].footprint = square(0, 0, 1);
  k[0].covariance = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  EXPECT_THROW(propose_links(k, {}), core::UsageError);
  EXPECT_THROW(sonar_fan_footprint(5, 2, 1.0), core::UsageError);
}

}  // namespace
}  // namespace auvkit::frontend
