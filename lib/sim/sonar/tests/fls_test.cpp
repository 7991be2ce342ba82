#include <gtest/gtest.h>

#include "auvkit/sonar.pb.h"
#include "auvkit/truth.pb.h"
#include "core/error.h"
#include "sim/sonar/echo_model.h"
#include "sim/sonar/tests/sonar_test_world.h"

namespace auvkit::sim::testing {
namespace {

// The sonar 10 m deep over a seabed at 30 m (altitude 20 m), tilted 20 degrees down, 20-degree vertical
// aperture: the fan's lowest ray is 30 degrees down, so the seabed starts at 20 / sin(30 deg) = 40 m.
nlohmann::json small_fls() {
  return {{"beams", 32},         {"field_of_view_deg", 60.0},  {"vertical_aperture_deg", 20.0},
          {"max_range_m", 80.0}, {"range_resolution_m", 0.25}, {"speckle", false},
          {"noise_db", -300.0}};
}

struct FlsRun {
  ImagingPing ping;
  Sightings seen;
  CaptureSink sink;
};

FlsRun run_fls(const AnalyticCaster& caster, const nlohmann::json& keys) {
  const World world = make_world(caster);
  auto sensor = make_sensor("fls", keys, world, -20 * kDeg);
  FlsRun run;
  const VehicleTruth truth = truth_at_depth(10.0);
  sensor->sample({truth, world, caster, run.sink});
  EXPECT_EQ(run.sink.messages.size(), 2u);
  run.ping = run.sink.get<ImagingPing>(0);
  run.seen = run.sink.get<Sightings>(1);
  return run;
}

double sample_at(const ImagingPing& p, std::size_t row, std::size_t beam) {
  return counts(p.samples(), row * p.beam_count() + beam);
}
double row_range(const ImagingPing& p, std::size_t row) {
  return p.start_range_m() + row * p.range_resolution_m();
}

TEST(Fls, TiltedDownSeesTheSeabedFirstAtTheGeometricRange) {
  AnalyticCaster caster;
  const FlsRun run = run_fls(caster, small_fls());
  const ImagingPing& p = run.ping;
  ASSERT_EQ(p.beam_count(), 32u);
  ASSERT_EQ(sample_count(p.samples()), p.beam_count() * p.range_count());
  for (std::size_t beam : {15u, 16u}) {  // the two beams next to boresight (+-0.94 deg)
    std::size_t first = p.range_count();
    for (std::size_t r = 0; r < p.range_count(); ++r) {
      if (sample_at(p, r, beam) > 0) {
        first = r;
        break;
      }
    }
    // The lowest ray cell's footprint reaches 40 m - r tan(60 deg) dphi / 2 = 39.2 m.
    EXPECT_NEAR(row_range(p, first), 40.0, 1.0) << "beam " << beam;
    // Beyond the edge the seabed fills every bin.
    for (std::size_t r = first + 8; r < p.range_count(); ++r) EXPECT_GT(sample_at(p, r, beam), 0) << r;
  }
  EXPECT_EQ(run.seen.sightings_size(), 0);
}

TEST(Fls, SphereAppearsAtItsBearingAndRangeWithAShadowAndIsNamedInTheSightings) {
  AnalyticCaster caster;
  // 30 m from the sonar along its 15-degree-starboard beam axis (boresight pitched 20 deg down).
  const Eigen::Matrix3d R = geo::from_roll_pitch_yaw(0, -20 * kDeg, 0).toRotationMatrix();
  const Eigen::Vector3d centre =
      Eigen::Vector3d(0, 0, 10) + R * (30.0 * Eigen::Vector3d(std::cos(15 * kDeg), std::sin(15 * kDeg), 0));
  caster.spheres.push_back({7, centre, 1.0, 0.5f});
  const FlsRun run = run_fls(caster, small_fls());
  const ImagingPing& p = run.ping;

  // The brightest sample is the sphere's face: beam 23 or 24 (centres 14.06 and 15.94 deg), 29 m.
  std::size_t best_row = 0, best_beam = 0;
  double best = -1;
  for (std::size_t r = 0; r < p.range_count(); ++r) {
    for (std::size_t b = 0; b < p.beam_count(); ++b) {
      if (sample_at(p, r, b) > best) {
        best = sample_at(p, r, b);
        best_row = r;
        best_beam = b;
      }
    }
  }
  EXPECT_TRUE(best_beam == 23 || best_beam == 24) << best_beam;
  EXPECT_NEAR(row_range(p, best_row), 29.0, 1.0);

  // Its shadow: the rays through it would have met the seabed 53.6 to 64.4 m out. Compare with the
  // mirror beams (7, 8) on the port side, which see bare seabed.
  double shadow = 0, bare = 0;
  for (std::size_t r = 0; r < p.range_count(); ++r) {
    const double range = row_range(p, r);
    if (range < 56.0 || range > 62.0) continue;
    shadow += sample_at(p, r, 23) + sample_at(p, r, 24);
    bare += sample_at(p, r, 7) + sample_at(p, r, 8);
  }
  EXPECT_GT(bare, 0.0);
  EXPECT_LT(shadow, 0.3 * bare);

  ASSERT_EQ(run.seen.sightings_size(), 1);
  const Sighting& s = run.seen.sightings(0);
  EXPECT_EQ(run.sink.messages[1].topic, "/truth/seen/sonar/fls/s");
  EXPECT_EQ(run.seen.stamp_ns(), p.stamp_ns());
  EXPECT_EQ(run.seen.source_topic(), "/sonar/fls/s");
  EXPECT_EQ(s.object_id(), 7u);
  EXPECT_NEAR(s.range_m(), 30.0, 1e-6);
  EXPECT_NEAR(s.bearing_rad(), 15 * kDeg, 1e-6);
  EXPECT_GE(s.image().column_min(), 22.0);
  EXPECT_LE(s.image().column_max(), 25.0);
  EXPECT_NEAR(s.image().column(), 23.5, 0.6);
  // Rows of the front face: (29 m - start 0.5 m) / 0.25 m = 114, the near side within a radius.
  EXPECT_NEAR(s.image().row(), (29.3 - 0.5) / 0.25, 4.0);
  EXPECT_GE(s.image().row_min(), (28.9 - 0.5) / 0.25);
  EXPECT_LE(s.image().row_max(), (30.0 - 0.5) / 0.25);
  EXPECT_TRUE(s.shadow_visible());
  // Distinct (row, beam) cells, no more than the bounding box holds.
  EXPECT_GE(s.image().pixel_count(), 2u);
  EXPECT_LE(s.image().pixel_count(), (s.image().row_max() - s.image().row_min() + 2) *
                                         (s.image().column_max() - s.image().column_min() + 1));
  // The sonar sees at most its near half.
  EXPECT_GT(s.visible_fraction(), 0.05);
  EXPECT_LE(s.visible_fraction(), 0.6);
}

// Tilted 20 degrees up from 5 m deep, the fan's highest ray is 30 degrees up: the sea surface (surface
// reverberation) starts at 5 / sin(30 deg) = 10 m, and only when it backscatters.
TEST(Fls, TiltedUpSeesSurfaceReverberationFromTheGeometricRange) {
  AnalyticCaster caster;
  const World world = make_world(caster);
  for (double surface : {0.0, 0.05}) {
    nlohmann::json keys = small_fls();
    keys["surface_backscatter"] = surface;
    auto sensor = make_sensor("fls", keys, world, 20 * kDeg);
    CaptureSink sink;
    sensor->sample({truth_at_depth(5.0), world, caster, sink});
    const ImagingPing p = sink.get<ImagingPing>(0);
    std::size_t first = p.range_count();
    for (std::size_t r = 0; r < p.range_count() && first == p.range_count(); ++r) {
      if (sample_at(p, r, 16) > 0) first = r;
    }
    if (surface == 0.0) {
      EXPECT_EQ(first, p.range_count()) << "a non-scattering surface returns nothing";
    } else {
      EXPECT_NEAR(row_range(p, first), 10.0, 0.5);
    }
  }
}

TEST(Fls, TvgRowGainsCompensateSpreadingAndAbsorption) {
  AnalyticCaster caster;
  const FlsRun run = run_fls(caster, small_fls());
  const ImagingPing& p = run.ping;
  ASSERT_EQ(p.row_gains_size(), static_cast<int>(p.range_count()));
  // Amplitude gain: sqrt(r^4 10^(2 alpha r / 10)) = r^2 10^(alpha r / 10), alpha(455 kHz) = 0.1002 dB/m.
  const double alpha = sonar::thorp_absorption_db_per_km(455e3) / 1000.0;
  EXPECT_NEAR(alpha, 0.1002, 0.0002);
  for (int r : {0, 100, 300}) {
    const double range = std::max(row_range(p, r), 1.0);
    EXPECT_NEAR(p.row_gains(r) / (range * range * std::pow(10.0, alpha * range / 10.0)), 1.0, 1e-9);
  }
}

TEST(Fls, PresetsGiveTheirBeamCountsAndFieldOfView) {
  AnalyticCaster caster;
  struct Expect {
    const char* preset;
    uint32_t beams;
    double fov_deg, beam_width_deg, frequency_hz;
  };
  for (const Expect& e :
       {Expect{"seabat6012", 60, 90.0, 1.5, 455e3}, Expect{"oculus_m750d", 256, 130.0, 1.0, 750e3}}) {
    const FlsRun run = run_fls(caster, {{"preset", e.preset}, {"max_range_m", 20.0}});
    const ImagingPing& p = run.ping;
    EXPECT_EQ(p.beam_count(), e.beams) << e.preset;
    ASSERT_EQ(p.beam_angles_rad_size(), static_cast<int>(e.beams));
    const double spacing = p.beam_angles_rad(1) - p.beam_angles_rad(0);
    const double fov = p.beam_angles_rad(e.beams - 1) - p.beam_angles_rad(0) + spacing;
    EXPECT_NEAR(fov, e.fov_deg * kDeg, 1e-9) << e.preset;
    EXPECT_NEAR(p.beam_angles_rad(0), -p.beam_angles_rad(e.beams - 1), 1e-12);
    EXPECT_NEAR(p.beam_width_horizontal_rad(), e.beam_width_deg * kDeg, 1e-12);
    EXPECT_EQ(p.frequency_hz(), e.frequency_hz);
    EXPECT_EQ(p.samples().format(), SAMPLE_FORMAT_UINT8);
  }
  // Overrides win over the preset.
  const FlsRun run = run_fls(caster, {{"preset", "oculus_m750d"}, {"beams", 64}, {"max_range_m", 10.0}});
  EXPECT_EQ(run.ping.beam_count(), 64u);
  EXPECT_NEAR(run.ping.range_count(), (10.0 - 0.5) / 0.12 + 1, 1.0);
}

TEST(Fls, SameSeedGivesTheSameBytesAndAnotherSeedDifferent) {
  AnalyticCaster caster;
  caster.spheres.push_back({3, Eigen::Vector3d(30, 2, 25), 1.0, 0.5f});
  const World world = make_world(caster);
  const nlohmann::json keys = {{"beams", 16}, {"max_range_m", 40.0}, {"range_resolution_m", 0.5}};
  auto bytes = [&](uint64_t seed) {
    auto sensor = make_sensor("fls", keys, world, -20 * kDeg, seed);
    CaptureSink sink;
    for (int i = 0; i < 3; ++i) sensor->sample({truth_at_depth(10.0, i * 0.1), world, caster, sink});
    std::string all;
    for (const auto& m : sink.messages) all += m.topic + m.bytes;
    return all;
  };
  EXPECT_EQ(bytes(5), bytes(5));
  EXPECT_NE(bytes(5), bytes(6));
}

TEST(Fls, RejectsUnknownKeysAndPresets) {
  AnalyticCaster caster;
  const World world = make_world(caster);
  try {
    make_sensor("fls", {{"beams", 8}, {"bogus_key", 1}}, world);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bogus_key"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_sensor("fls", {{"preset", "seabat9999"}}, world), core::InputError);
  EXPECT_THROW(make_sensor("fls", {{"sample_bits", 12}}, world), core::InputError);
  EXPECT_THROW(make_sensor("fls", {{"min_range_m", 50.0}, {"max_range_m", 10.0}}, world), core::InputError);
}

}  // namespace
}  // namespace auvkit::sim::testing
