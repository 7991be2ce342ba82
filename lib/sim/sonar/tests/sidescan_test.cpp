#include <gtest/gtest.h>

#include "auvkit/sonar.pb.h"
#include "auvkit/truth.pb.h"
#include "core/error.h"
#include "sim/sonar/tests/sonar_test_world.h"

namespace auvkit::sim::testing {
namespace {

// 60 m per side in 601 samples: 0.1 m per sample.
nlohmann::json small_sss() {
  return {{"range_m", 60.0}, {"samples", 601}, {"speckle", false}, {"noise_db", -300.0}};
}

struct SssRun {
  SidescanPing ping;
  Sightings seen;
  CaptureSink sink;
};

SssRun run_sss(const AnalyticCaster& caster, const nlohmann::json& keys, double depth_m) {
  const World world = make_world(caster);
  auto sensor = make_sensor("sidescan", keys, world);
  SssRun run;
  sensor->sample({truth_at_depth(depth_m), world, caster, run.sink});
  EXPECT_EQ(run.sink.messages.size(), 2u);
  run.ping = run.sink.get<SidescanPing>(0);
  run.seen = run.sink.get<Sightings>(1);
  return run;
}

double range_of(const SidescanChannel& ch, double sample, double sound_speed_mps) {
  return ch.start_range_m() + sample * sound_speed_mps / (2.0 * ch.sample_rate_hz());
}

double mean_intensity(const SidescanChannel& ch, double from_m, double to_m, double c) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < sample_count(ch.samples()); ++i) {
    const double r = range_of(ch, i, c);
    if (r < from_m || r > to_m) continue;
    const double a = counts(ch.samples(), i);
    sum += a * a;
    ++n;
  }
  return sum / n;
}

TEST(Sidescan, NadirGapEndsAtTheAltitudeOnBothSides) {
  AnalyticCaster caster;  // seabed at 30 m
  for (double depth : {10.0, 15.0}) {
    const double altitude = 30.0 - depth;
    const SssRun run = run_sss(caster, small_sss(), depth);
    const SidescanPing& p = run.ping;
    ASSERT_EQ(p.channels_size(), 2);
    EXPECT_EQ(p.channels(0).side(), SidescanChannel::SIDE_PORT);
    EXPECT_EQ(p.channels(1).side(), SidescanChannel::SIDE_STARBOARD);
    ASSERT_TRUE(p.has_altitude_m());
    EXPECT_NEAR(p.altitude_m(), altitude, 0.01);
    for (const SidescanChannel& ch : p.channels()) {
      EXPECT_EQ(ch.samples().format(), SAMPLE_FORMAT_UINT16);
      ASSERT_EQ(sample_count(ch.samples()), 601u);
      EXPECT_NEAR(range_of(ch, 600, p.sound_speed_mps()), 60.0, 1e-9);
      std::size_t first = 601;
      for (std::size_t i = 0; i < 601; ++i) {
        if (counts(ch.samples(), i) > 0) {
          first = i;
          break;
        }
      }
      EXPECT_NEAR(range_of(ch, first, p.sound_speed_mps()), altitude, 0.2) << "depth " << depth;
    }
  }
}

TEST(Sidescan, SphereOnTheSeabedGivesAHighlightThenAShadowAndASighting) {
  AnalyticCaster caster;
  // Resting on the seabed 30 m to starboard: nearest face at |(30, 19)| - 1 = 34.51 m slant range.
  caster.spheres.push_back({11, Eigen::Vector3d(0, 30, 29), 1.0, 0.5f});
  const SssRun run = run_sss(caster, small_sss(), 10.0);
  const SidescanPing& p = run.ping;
  const SidescanChannel& stbd = p.channels(1);
  const SidescanChannel& port = p.channels(0);
  const double c = p.sound_speed_mps();
  std::size_t peak = 0;
  for (std::size_t i = 0; i < 601; ++i) {
    if (counts(stbd.samples(), i) > counts(stbd.samples(), peak)) peak = i;
  }
  EXPECT_NEAR(range_of(stbd, peak, c), 34.8, 0.6);
  // Rays grazing the sphere's top (28 m deep, 30 m out) meet the seabed 33.3 m out: slant 38.9 m.
  EXPECT_LT(mean_intensity(stbd, 37.0, 38.5, c), 0.1 * mean_intensity(port, 37.0, 38.5, c));
  // Beyond the shadow the seabed is back.
  EXPECT_NEAR(mean_intensity(stbd, 45, 55, c) / mean_intensity(port, 45, 55, c), 1.0, 0.05);

  ASSERT_EQ(run.seen.sightings_size(), 1);
  EXPECT_EQ(run.sink.messages[1].topic, "/truth/seen/sonar/sss/s");
  const Sighting& s = run.seen.sightings(0);
  EXPECT_EQ(s.object_id(), 11u);
  EXPECT_EQ(s.image().channel(), 1u);
  EXPECT_EQ(s.image().row(), static_cast<double>(p.ping_number()));
  EXPECT_GE(range_of(stbd, s.image().column_min(), c), 34.4);
  EXPECT_LE(range_of(stbd, s.image().column_max(), c), 35.6);
  EXPECT_NEAR(s.range_m(), std::hypot(30.0, 19.0), 1e-6);
  EXPECT_NEAR(s.bearing_rad(), 90 * kDeg, 1e-9);
  EXPECT_TRUE(s.shadow_visible());
}

// With the energy model of echo_model.h a flat seabed after TVG falls only as the incidence law beyond
// cos(iota): with incidence_exponent 1 the TVG'd level is rho h dtheta dr / sin(iota), nearly constant.
// Without TVG the same seabed falls as r^-4 10^(-2 alpha r / 10).
TEST(Sidescan, TvgMakesTheSeabedIntensityRoughlyRangeIndependent) {
  AnalyticCaster caster;
  nlohmann::json keys = {{"range_m", 80.0},           {"samples", 801},
                         {"speckle", false},          {"noise_db", -300.0},
                         {"incidence_exponent", 1.0}, {"beam_width_vertical_deg", 170.0},
                         {"depression_deg", 45.0}};
  const SssRun with = run_sss(caster, keys, 10.0);
  keys["tvg"] = false;
  keys["gain_db"] = 80.0;  // keep the raw echo inside the 16-bit range
  const SssRun without = run_sss(caster, keys, 10.0);
  const double c = 1500.0;
  for (int side = 0; side < 2; ++side) {
    const double tvg_ratio = mean_intensity(with.ping.channels(side), 70, 75, c) /
                             mean_intensity(with.ping.channels(side), 40, 45, c);
    const double raw_ratio = mean_intensity(without.ping.channels(side), 70, 75, c) /
                             mean_intensity(without.ping.channels(side), 40, 45, c);
    EXPECT_GT(tvg_ratio, 0.75);
    EXPECT_LT(tvg_ratio, 1.25);
    EXPECT_LT(raw_ratio, 0.15);
  }
}

TEST(Sidescan, SameSeedGivesTheSameBytesAndPingNumbersCount) {
  AnalyticCaster caster;
  caster.spheres.push_back({2, Eigen::Vector3d(0, -20, 29), 1.0, 0.5f});
  const World world = make_world(caster);
  const nlohmann::json keys = {{"range_m", 40.0}, {"samples", 400}};
  auto run = [&](uint64_t seed) {
    auto sensor = make_sensor("sidescan", keys, world, 0.0, seed);
    CaptureSink sink;
    for (int i = 0; i < 3; ++i) sensor->sample({truth_at_depth(10.0, i * 0.1), world, caster, sink});
    return sink;
  };
  const CaptureSink a = run(9), b = run(9), other = run(10);
  ASSERT_EQ(a.messages.size(), 6u);
  for (std::size_t i = 0; i < a.messages.size(); ++i) EXPECT_EQ(a.messages[i].bytes, b.messages[i].bytes);
  EXPECT_NE(a.messages[0].bytes, other.messages[0].bytes);
  EXPECT_EQ(a.get<SidescanPing>(4).ping_number(), 2u);
  EXPECT_EQ(a.get<Sightings>(5).sightings(0).image().row(), 2.0);
}

TEST(Sidescan, RejectsUnknownKeys) {
  AnalyticCaster caster;
  const World world = make_world(caster);
  try {
    make_sensor("sidescan", {{"rang_m", 50.0}}, world);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rang_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_sensor("sidescan", {{"samples", 2}}, world), core::InputError);
}

}  // namespace
}  // namespace auvkit::sim::testing
