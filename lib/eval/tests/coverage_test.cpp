// Plan coverage against hand-computed cases: a plate seen head-on, half outside the field of view,
// hidden behind another plate, seen too obliquely, below a down-looking sensor.
#include "eval/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"

namespace auvkit::eval {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Appends the rectangle centre +- u +- v (two triangles).
void add_plate(TriangleMesh& m, const Eigen::Vector3d& centre, const Eigen::Vector3d& u,
               const Eigen::Vector3d& v) {
  const auto base = static_cast<uint32_t>(m.vertices_m.size());
  m.vertices_m.push_back(centre - u - v);
  m.vertices_m.push_back(centre + u - v);
  m.vertices_m.push_back(centre + u + v);
  m.vertices_m.push_back(centre - u + v);
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
}

// A 10 m x 10 m vertical plate facing the vehicle: x = 20 m, y in [-5, 5], z in [5, 15] (depth).
TriangleMesh wall() {
  TriangleMesh m;
  add_plate(m, {20, 0, 10}, {0, 5, 0}, {0, 0, 5});
  return m;
}

// From (0, 0, 10) looking north, the wall's corners are 14.0 deg off the boresight in azimuth and in
// elevation, 21.2 m away, seen at most 19.5 deg from the normal.
Viewpoint facing_wall(double yaw_deg = 0.0) {
  Viewpoint v;
  v.position_m = {0, 0, 10};
  v.yaw_rad = yaw_deg * kDeg;
  return v;
}

CoverageOptions options(std::size_t samples = 4000) {
  CoverageOptions o;
  o.samples = samples;
  o.sensor.max_range_m = 30;
  o.sensor.horizontal_fov_rad = 60 * kDeg;
  o.sensor.vertical_fov_rad = 40 * kDeg;
  o.sensor.max_incidence_rad = 75 * kDeg;
  return o;
}

// Four binomial standard deviations of a fraction p estimated from n samples.
double binomial_tolerance(double p, std::size_t n) {
  return 4.0 * std::sqrt(p * (1 - p) / static_cast<double>(n));
}

TEST(Coverage, PlateSeenHeadOnWithinTheFieldOfViewIsFullyCovered) {
  const std::vector<Viewpoint> views = {facing_wall()};
  const CoverageResult r = evaluate_coverage(wall(), views, options());
  EXPECT_EQ(r.samples, 4000u);
  EXPECT_EQ(r.covered_samples, 4000u);
  EXPECT_DOUBLE_EQ(r.coverage_fraction, 1.0);
  EXPECT_DOUBLE_EQ(r.surface_area_m2, 100.0);
  EXPECT_DOUBLE_EQ(r.covered_area_m2, 100.0);
  EXPECT_DOUBLE_EQ(r.uncovered_area_m2, 0.0);
  EXPECT_EQ(r.viewpoints, 1u);
}

TEST(Coverage, PlateHalfOutsideTheFieldOfViewIsHalfCovered) {
  // Yawed 30 deg to starboard with a 60 deg wide beam: the port edge of the beam points north, through
  // the middle of the wall, so the half with y > 0 is in view.
  const std::vector<Viewpoint> views = {facing_wall(30)};
  const CoverageResult r = evaluate_coverage(wall(), views, options());
  EXPECT_NEAR(r.coverage_fraction, 0.5, binomial_tolerance(0.5, r.samples));
  EXPECT_NEAR(r.covered_area_m2 + r.uncovered_area_m2, 100.0, 1e-9);
  EXPECT_EQ(r.out_of_view, r.samples - r.covered_samples);
  EXPECT_NEAR(r.coverage_stderr, std::sqrt(0.25 / 4000), 1e-3);
  // The sensor mounted 30 deg to port on the yawed vehicle looks straight at the wall again.
  CoverageOptions o = options();
  o.sensor.mounting_yaw_rad = -30 * kDeg;
  EXPECT_DOUBLE_EQ(evaluate_coverage(wall(), views, o).coverage_fraction, 1.0);
}

TEST(Coverage, PlateBehindAnotherIsOccluded) {
  // A 2 m x 2 m plate 1 m in front of the sensor hides the wall; it is itself closer than the minimum
  // range, so nothing is covered: the wall's samples are occluded, the blocker's out of range.
  TriangleMesh m = wall();
  add_plate(m, {1, 0, 10}, {0, 1, 0}, {0, 0, 1});
  CoverageOptions o = options();
  o.sensor.min_range_m = 2.0;
  o.sensor.horizontal_fov_rad = o.sensor.vertical_fov_rad = 120 * kDeg;
  const std::vector<Viewpoint> views = {facing_wall()};
  const CoverageResult r = evaluate_coverage(m, views, o);
  EXPECT_EQ(r.covered_samples, 0u);
  EXPECT_EQ(r.occluded + r.out_of_range, r.samples);
  // The wall holds 100 of the 104 m^2.
  EXPECT_NEAR(static_cast<double>(r.occluded) / r.samples, 100.0 / 104.0,
              binomial_tolerance(100.0 / 104.0, r.samples));
  // Without the minimum range the blocker is covered, the wall still is not.
  o.sensor.min_range_m = 0.0;
  const CoverageResult seen = evaluate_coverage(m, views, o);
  EXPECT_NEAR(seen.coverage_fraction, 4.0 / 104.0, binomial_tolerance(4.0 / 104.0, seen.samples));
  EXPECT_EQ(seen.occluded, seen.samples - seen.covered_samples);
}

TEST(Coverage, GrazingIncidenceBeyondTheLimitIsNotCovered) {
  // A horizontal 4 m x 4 m plate at 10 m depth, 18..22 m north of a sensor 2 m above its plane: every
  // view ray meets it 83.7..84.8 deg from its normal.
  TriangleMesh m;
  add_plate(m, {20, 0, 10}, {2, 0, 0}, {0, 2, 0});
  Viewpoint v;
  v.position_m = {0, 0, 8};
  const std::vector<Viewpoint> views = {v};
  CoverageOptions o = options();
  const CoverageResult r = evaluate_coverage(m, views, o);
  EXPECT_EQ(r.covered_samples, 0u);
  EXPECT_EQ(r.too_oblique, r.samples);
  o.sensor.max_incidence_rad = 85 * kDeg;
  EXPECT_DOUBLE_EQ(evaluate_coverage(m, views, o).coverage_fraction, 1.0);
}

TEST(Coverage, DownLookingSensorNeedsNegativePitch) {
  // A seabed patch 10 m below the vehicle: seen with the boresight pitched down 90 deg, not when level.
  TriangleMesh m;
  add_plate(m, {0, 0, 20}, {2, 0, 0}, {0, 2, 0});
  Viewpoint v;
  v.position_m = {0, 0, 10};
  const std::vector<Viewpoint> views = {v};
  CoverageOptions o = options(500);
  EXPECT_DOUBLE_EQ(evaluate_coverage(m, views, o).coverage_fraction, 0.0);
  o.sensor.mounting_pitch_rad = -90 * kDeg;
  EXPECT_DOUBLE_EQ(evaluate_coverage(m, views, o).coverage_fraction, 1.0);
  // The same with the vehicle pitched nose down instead.
  o.sensor.mounting_pitch_rad = 0;
  std::vector<Viewpoint> pitched = views;
  pitched[0].pitch_rad = -90 * kDeg;
  EXPECT_DOUBLE_EQ(evaluate_coverage(m, pitched, o).coverage_fraction, 1.0);
}

TEST(Coverage, OutOfRangeIsNotCovered) {
  CoverageOptions o = options(500);
  o.sensor.max_range_m = 15;  // the wall is 20 m away
  const std::vector<Viewpoint> views = {facing_wall()};
  const CoverageResult r = evaluate_coverage(wall(), views, o);
  EXPECT_EQ(r.covered_samples, 0u);
  EXPECT_EQ(r.out_of_range, r.samples);
  EXPECT_DOUBLE_EQ(evaluate_coverage(wall(), {}, o).coverage_fraction, 0.0);
}

TEST(Coverage, PerViewpointGainsSumToTheCoverage) {
  // First the half view, then the full one: gains 1/2 and 1/2, visible 1/2 and 1.
  CoverageOptions o = options();
  o.per_viewpoint = true;
  const std::vector<Viewpoint> views = {facing_wall(30), facing_wall(0)};
  const CoverageResult r = evaluate_coverage(wall(), views, o);
  ASSERT_EQ(r.per_viewpoint.size(), 2u);
  EXPECT_DOUBLE_EQ(r.coverage_fraction, 1.0);
  EXPECT_NEAR(r.per_viewpoint[0].gain, 0.5, binomial_tolerance(0.5, r.samples));
  EXPECT_DOUBLE_EQ(r.per_viewpoint[0].gain, r.per_viewpoint[0].visible_fraction);
  EXPECT_DOUBLE_EQ(r.per_viewpoint[1].visible_fraction, 1.0);
  EXPECT_DOUBLE_EQ(r.per_viewpoint[0].gain + r.per_viewpoint[1].gain, 1.0);
  const auto j = r.to_json();
  ASSERT_EQ(j["per_viewpoint"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["coverage_fraction"].get<double>(), 1.0);
}

TEST(Coverage, ResultsDoNotDependOnThreads) {
  CoverageOptions o = options(3000);
  o.per_viewpoint = true;
  const std::vector<Viewpoint> views = {facing_wall(30), facing_wall(-20), facing_wall(0)};
  o.threads = 1;
  const CoverageResult one = evaluate_coverage(wall(), views, o);
  o.threads = 4;
  const CoverageResult four = evaluate_coverage(wall(), views, o);
  EXPECT_EQ(one.covered_samples, four.covered_samples);
  for (std::size_t k = 0; k < views.size(); ++k) {
    EXPECT_EQ(one.per_viewpoint[k].visible_samples, four.per_viewpoint[k].visible_samples);
    EXPECT_EQ(one.per_viewpoint[k].new_samples, four.per_viewpoint[k].new_samples);
  }
}

TEST(Coverage, BadOptionsAndMeshesThrow) {
  const std::vector<Viewpoint> views = {facing_wall()};
  CoverageOptions o = options();
  EXPECT_NO_THROW(CoverageOptions{}.validate());  // the defaults are valid
  o.sensor.max_range_m = 0;
  EXPECT_THROW(evaluate_coverage(wall(), views, o), core::UsageError);
  o = options();
  o.sensor.min_range_m = 40;
  EXPECT_THROW(evaluate_coverage(wall(), views, o), core::UsageError);
  o = options();
  o.sensor.max_incidence_rad = 100 * kDeg;
  try {
    evaluate_coverage(wall(), views, o);
    ADD_FAILURE() << "no throw";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("max_incidence_rad"), std::string::npos) << e.what();
  }
  o = options();
  o.samples = 0;
  EXPECT_THROW(evaluate_coverage(wall(), views, o), core::UsageError);
  EXPECT_THROW(evaluate_coverage(TriangleMesh{}, views, options()), core::InputError);
  std::vector<Viewpoint> bad = views;
  bad[0].yaw_rad = std::nan("");
  EXPECT_THROW(evaluate_coverage(wall(), bad, options()), core::InputError);
}

TEST(Coverage, RowsNameTheFigures) {
  const std::vector<Viewpoint> views = {facing_wall()};
  const std::string table = evaluate_coverage(wall(), views, options(100)).brief();
  EXPECT_NE(table.find("coverage.fraction"), std::string::npos) << table;
  EXPECT_NE(table.find("coverage.uncovered_area"), std::string::npos) << table;
}

}  // namespace
}  // namespace auvkit::eval
