#include "geo/utm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geo/rotation.h"
#include "geo/tests/test_support.h"

namespace auvkit::geo {
namespace {

using test_support::distance_m;
using test_support::expect_usage_error;
using test_support::Sampler;

constexpr double kMillimetre = 1e-3;
constexpr double kA = 6378137.0;               // WGS84 semi-major axis
constexpr double kF = 1.0 / 298.257223563;     // WGS84 flattening
const double kE = std::sqrt(kF * (2.0 - kF));  // first eccentricity

void expect_round_trip(const GeodeticPoint& p, std::optional<int> zone = std::nullopt,
                       std::optional<bool> northern = std::nullopt) {
  const UtmPoint u = to_utm(p, zone, northern);
  const GeodeticPoint back = from_utm(u, p.height_m);
  EXPECT_LT(distance_m(p, back), kMillimetre)
      << "(" << p.lat_deg << ", " << p.lon_deg << ") zone " << u.zone << (u.northern ? "N " : "S ")
      << u.easting_m << " " << u.northing_m;
}

// Meridian arc from the equator to latitude phi (Helmert's series in n, error below 1e-7 m):
//   M = a / (1 + n) [(1 + n^2/4 + n^4/64) phi - 3/2 (n - n^3/8) sin 2phi + 15/16 (n^2 - n^4/4) sin 4phi
//                    - 35/48 n^3 sin 6phi + 315/512 n^4 sin 8phi]
double meridian_arc_m(double lat_deg) {
  const double n = kF / (2.0 - kF), phi = deg_to_rad(lat_deg);
  const double n2 = n * n, n3 = n2 * n, n4 = n3 * n;
  return kA / (1.0 + n) *
         ((1.0 + n2 / 4.0 + n4 / 64.0) * phi - 1.5 * (n - n3 / 8.0) * std::sin(2 * phi) +
          15.0 / 16.0 * (n2 - n4 / 4.0) * std::sin(4 * phi) - 35.0 / 48.0 * n3 * std::sin(6 * phi) +
          315.0 / 512.0 * n4 * std::sin(8 * phi));
}

// Polar stereographic distance from the pole (Snyder, Map Projections: A Working Manual, 15-9 and 21-33)
// with UPS's scale k0 = 0.994, for a northern latitude:
//   t = tan(pi/4 - phi/2) / ((1 - e sin phi) / (1 + e sin phi))^(e/2)
//   rho = 2 a k0 t / sqrt((1 + e)^(1 + e) (1 - e)^(1 - e))
double ups_rho_m(double lat_deg) {
  const double phi = deg_to_rad(lat_deg), es = kE * std::sin(phi);
  const double t = std::tan(std::numbers::pi / 4 - phi / 2) / std::pow((1 - es) / (1 + es), kE / 2);
  return 2 * kA * 0.994 * t / std::sqrt(std::pow(1 + kE, 1 + kE) * std::pow(1 - kE, 1 - kE));
}

TEST(Utm, MatchesAPublishedCoordinate) {
  // CN Tower, Toronto: 43 deg 38' 33.24" N, 79 deg 23' 13.7" W is 17T 630084 4833438 (Wikipedia,
  // "Universal Transverse Mercator coordinate system", rounded to the metre).
  const GeodeticPoint cn_tower{43 + 38 / 60.0 + 33.24 / 3600.0, -(79 + 23 / 60.0 + 13.7 / 3600.0), 0.0};
  const UtmPoint u = to_utm(cn_tower);
  EXPECT_EQ(u.zone, 17);
  EXPECT_TRUE(u.northern);
  EXPECT_NEAR(u.easting_m, 630084.0, 1.0);
  EXPECT_NEAR(u.northing_m, 4833438.0, 1.0);
}

TEST(Utm, CentralMeridianNorthingIsScaledMeridianArc) {
  for (double lat : {0.0, 10.0, 45.0, 60.0, 79.9, 83.9}) {
    const UtmProjection north = utm_projection({lat, 15.0, 0.0});  // zone 33, central meridian 15 E
    EXPECT_EQ(north.point.zone, 33);
    EXPECT_NEAR(north.point.easting_m, 500000.0, 1e-6);
    EXPECT_NEAR(north.point.northing_m, 0.9996 * meridian_arc_m(lat), 1e-6) << lat;
    EXPECT_NEAR(north.convergence_rad, 0.0, 1e-15);
    EXPECT_NEAR(north.scale, 0.9996, 1e-12);
    if (lat == 0.0 || lat > 80.0) continue;  // south of 80 S is UPS
    const UtmPoint south = to_utm({-lat, 15.0, 0.0});
    EXPECT_FALSE(south.northern);
    EXPECT_NEAR(south.northing_m, 10e6 - 0.9996 * meridian_arc_m(lat), 1e-6);
  }
  // The textbook value: 45 deg N on a central meridian is 4 982 950.40 m north.
  EXPECT_NEAR(to_utm({45.0, 9.0, 0.0}).northing_m, 4982950.40, 0.01);
}

TEST(Utm, UpsMatchesPolarStereographicFormula) {
  for (double pole : {1.0, -1.0}) {
    const UtmPoint at_pole = to_utm({90.0 * pole, 17.0, 0.0});
    EXPECT_EQ(at_pole.zone, 0);
    EXPECT_EQ(at_pole.northern, pole > 0);
    EXPECT_NEAR(at_pole.easting_m, 2e6, 1e-6);
    EXPECT_NEAR(at_pole.northing_m, 2e6, 1e-6);
    for (double lat : {84.5, 87.0, 89.9999}) {
      for (double lon : {0.0, 90.0, -135.0}) {
        // North: x = 2000 km + rho sin(lon), y = 2000 km - rho cos(lon); south: y = 2000 km + rho cos(lon).
        const UtmPoint u = to_utm({lat * pole, lon, 0.0});
        const double rho = ups_rho_m(lat);
        EXPECT_EQ(u.zone, 0);
        EXPECT_NEAR(u.easting_m, 2e6 + rho * std::sin(deg_to_rad(lon)), 1e-6);
        EXPECT_NEAR(u.northing_m, 2e6 - pole * rho * std::cos(deg_to_rad(lon)), 1e-6);
      }
    }
  }
  EXPECT_NEAR(utm_projection({90.0, 0.0, 0.0}).scale, 0.994, 1e-12);
}

TEST(Utm, RoundTripsAnywhereOnEarthAtMillimetreLevel) {
  Sampler rng(8675309);
  for (int i = 0; i < 20000; ++i) expect_round_trip(rng.anywhere());
}

TEST(Utm, RoundTripsInAForcedNeighbourZoneNearZoneEdges) {
  Sampler rng(42);
  for (int i = 0; i < 5000; ++i) {
    // Within 1 deg of a zone edge, forced into the zone on the other side of it.
    const int edge = static_cast<int>(rng.uniform(0, 60));
    const double lon = -180.0 + 6.0 * edge + rng.uniform(-1.0, 1.0);
    const GeodeticPoint p{rng.uniform(-79.9, 55.9), lon, rng.uniform(-5000, 0)};
    const int standard = utm_standard_zone(p);
    const int west_of_edge = edge == 0 ? 60 : edge, east_of_edge = edge + 1;
    const int other = standard == east_of_edge ? west_of_edge : east_of_edge;
    ASSERT_TRUE(standard == west_of_edge || standard == east_of_edge) << p.lon_deg;
    expect_round_trip(p, other);
    EXPECT_EQ(to_utm(p, other).zone, other);
  }
}

TEST(Utm, ZoneEdgesAreClosedBelowOpenAbove) {
  EXPECT_EQ(utm_standard_zone({40.0, 5.9999, 0}), 31);
  EXPECT_EQ(utm_standard_zone({40.0, 6.0, 0}), 32);
  EXPECT_EQ(utm_standard_zone({40.0, 6.0001, 0}), 32);
  for (double lon : {5.9999, 6.0001}) {
    expect_round_trip({40.0, lon, 0});
    expect_round_trip({40.0, lon, 0}, 31);
    expect_round_trip({40.0, lon, 0}, 32);
  }
  // Both sides of an edge describe one continuous world: in a common zone the two points are 17 m apart.
  const UtmPoint a = to_utm({40.0, 5.9999, 0}, 32), b = to_utm({40.0, 6.0001, 0}, 32);
  EXPECT_NEAR(std::hypot(a.easting_m - b.easting_m, a.northing_m - b.northing_m), 17.08, 0.1);
}

TEST(Utm, NorwayAndSvalbardExceptions) {
  // Band V (56-64 N): zone 32 is widened west to 3 E.
  EXPECT_EQ(utm_standard_zone({60.0, 2.9999, 0}), 31);
  EXPECT_EQ(utm_standard_zone({60.0, 3.0, 0}), 32);
  EXPECT_EQ(utm_standard_zone({60.0, 4.0, 0}), 32);
  EXPECT_EQ(utm_standard_zone({55.9999, 4.0, 0}), 31);
  EXPECT_EQ(utm_standard_zone({64.0, 4.0, 0}), 31);
  // Band X (72-84 N): zones 31, 33, 35, 37 are widened; 32, 34, 36 are not used.
  const struct {
    double lon;
    int zone;
  } svalbard[] = {{0.0, 31},     {8.9999, 31}, {9.0, 33},     {20.9999, 33}, {21.0, 35},
                  {32.9999, 35}, {33.0, 37},   {41.9999, 37}, {42.0, 38}};
  for (const auto& c : svalbard) {
    EXPECT_EQ(utm_standard_zone({78.0, c.lon, 0}), c.zone) << c.lon;
    expect_round_trip({78.0, c.lon, 0});
  }
  EXPECT_EQ(utm_standard_zone({71.9999, 8.9999, 0}), 32);
  expect_round_trip({60.0, 3.0, 0});
  expect_round_trip({60.0, 11.9999, 0});
}

TEST(Utm, SwitchesToUpsAt84NorthAnd80South) {
  EXPECT_EQ(utm_standard_zone({83.9999, 10.0, 0}), 33);
  EXPECT_EQ(utm_standard_zone({84.0, 10.0, 0}), 0);
  EXPECT_EQ(utm_standard_zone({-80.0, 10.0, 0}), 32);
  EXPECT_EQ(utm_standard_zone({-80.0001, 10.0, 0}), 0);
  for (double lat : {83.9999, 84.0, 89.9999, 90.0, -80.0, -80.0001, -89.9999, -90.0}) {
    for (double lon = -180.0; lon < 180.0; lon += 7.5) expect_round_trip({lat, lon, -100});
  }
  // UPS can be forced over the overlap with UTM, e.g. for a polar map that reaches 83 N.
  expect_round_trip({83.0, 10.0, 0}, 0);
}

TEST(Utm, CrossesTheAntimeridian) {
  EXPECT_EQ(to_utm({10.0, 179.9999, 0}).zone, 60);
  EXPECT_EQ(to_utm({10.0, -179.9999, 0}).zone, 1);
  EXPECT_EQ(to_utm({10.0, 180.0, 0}).zone, 1);
  EXPECT_EQ(to_utm({10.0, -180.0, 0}).zone, 1);
  // A map across the antimeridian stays in zone 60: eastings keep increasing eastwards.
  const UtmPoint west = to_utm({10.0, 179.99, 0}, 60), east = to_utm({10.0, -179.99, 0}, 60);
  EXPECT_NEAR(east.easting_m - west.easting_m, 2194.7, 1.0);  // 2192.7 m on the ground, k = 1.0009
  for (double lon : {179.99, 180.0, -180.0, -179.99, 180.01}) {
    expect_round_trip({10.0, lon, 0}, 60);
    expect_round_trip({10.0, lon, 0}, 1);
  }
  const GeodeticPoint back = from_utm(east);
  EXPECT_NEAR(back.lon_deg, -179.99, 1e-9);
}

TEST(Utm, EquatorAndForcedHemisphere) {
  const UtmPoint on = to_utm({0.0, 3.0, 0});
  EXPECT_TRUE(on.northern);
  EXPECT_NEAR(on.easting_m, 500000.0, 1e-6);
  EXPECT_NEAR(on.northing_m, 0.0, 1e-6);
  const UtmPoint just_south = to_utm({-1e-9, 3.0, 0});
  EXPECT_FALSE(just_south.northern);
  EXPECT_NEAR(just_south.northing_m, 10e6, 1e-3);
  // A survey across the equator kept on the northern grid: northings go negative, continuously.
  const UtmPoint south_on_north_grid = to_utm({-1.0, 3.0, 0}, std::nullopt, true);
  EXPECT_TRUE(south_on_north_grid.northern);
  EXPECT_NEAR(south_on_north_grid.northing_m, to_utm({-1.0, 3.0, 0}).northing_m - 10e6, 1e-6);
  for (double lat : {-1.0, -1e-6, 0.0, 1e-6, 1.0}) {
    expect_round_trip({lat, 3.0, -10}, std::nullopt, true);
    expect_round_trip({lat, 3.0, -10}, std::nullopt, false);
    expect_round_trip({lat, 3.0, -10});
  }
}

TEST(Utm, ConvergenceAndScaleAwayFromTheCentralMeridian) {
  // 2 deg east of zone 31's central meridian (3 E) at 45 N: convergence ~ dlon sin(lat) = 1.414 deg,
  // grid north east of true north; scale 0.9996 (1 + (dlon cos lat)^2 / 2) ~ 1.00021.
  const UtmProjection p = utm_projection({45.0, 5.0, 0});
  EXPECT_NEAR(rad_to_deg(p.convergence_rad), 2.0 * std::sin(deg_to_rad(45.0)), 0.01);
  EXPECT_NEAR(p.scale, 0.9996 * (1 + std::pow(deg_to_rad(2.0) * std::cos(deg_to_rad(45.0)), 2) / 2), 1e-5);
  EXPECT_LT(utm_projection({45.0, 1.0, 0}).convergence_rad, 0.0);
  EXPECT_LT(utm_projection({-45.0, 5.0, 0}).convergence_rad, 0.0);
}

TEST(Utm, EpsgCodes) {
  EXPECT_EQ(utm_epsg(32, true), 32632);
  EXPECT_EQ(utm_epsg(1, false), 32701);
  EXPECT_EQ(utm_epsg(60, true), 32660);
  EXPECT_EQ(utm_epsg(0, true), 32661);
  EXPECT_EQ(utm_epsg(0, false), 32761);
  expect_usage_error([] { utm_epsg(61, true); }, {"geo: utm_epsg", "zone 61 is outside [0, 60]"});
}

TEST(Utm, RejectsBadZonesAndOutOfRangeCoordinates) {
  expect_usage_error([] { to_utm({45.0, 3.0, 0}, 61); }, {"geo: to_utm", "zone 61"});
  expect_usage_error([] { to_utm({45.0, 3.0, 0}, -1); }, {"zone -1"});
  expect_usage_error([] { to_utm({45.0, 3.0, 0}, 40); }, {"(45, 3)", "grid 40N"});
  expect_usage_error([] { to_utm({60.0, 3.0, 0}, 0); }, {"grid UPS N"});
  expect_usage_error([] { to_utm({95.0, 3.0, 0}); }, {"latitude 95"});
  expect_usage_error([] { from_utm({31, true, 2e6, 5e6}); }, {"geo: from_utm", "grid 31N"});
  expect_usage_error([] { from_utm({-1, true, 5e5, 5e6}); }, {"zone -1"});
  expect_usage_error([] { from_utm({31, true, NAN, 5e6}); }, {"not finite"});
}

}  // namespace
}  // namespace auvkit::geo
