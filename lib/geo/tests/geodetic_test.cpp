#include "geo/geodetic.h"

#include <gtest/gtest.h>

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <vector>

#include "geo/rotation.h"
#include "geo/tests/test_support.h"

namespace auvkit::geo {
namespace {

using test_support::distance_m;
using test_support::expect_usage_error;
using test_support::Sampler;

constexpr double kMillimetre = 1e-3;

// GeographicLib's LocalCartesian is east-north-up; NED = (y, x, -z).
Eigen::Vector3d reference_ned(const GeodeticPoint& origin, const GeodeticPoint& p) {
  const GeographicLib::LocalCartesian enu(origin.lat_deg, origin.lon_deg, origin.height_m);
  double e, n, u;
  enu.Forward(p.lat_deg, p.lon_deg, p.height_m, e, n, u);
  return {n, e, -u};
}

// A point at distance_m along azimuth_deg (clockwise from north) from p on the ellipsoid, at height_m.
GeodeticPoint travel(const GeodeticPoint& p, double azimuth_deg, double distance, double height_m) {
  GeodeticPoint q{0, 0, height_m};
  GeographicLib::Geodesic::WGS84().Direct(p.lat_deg, p.lon_deg, azimuth_deg, distance, q.lat_deg, q.lon_deg);
  return q;
}

void expect_round_trip(const LocalFrame& frame, const GeodeticPoint& p) {
  const Eigen::Vector3d ned = frame.to_ned(p);
  const GeodeticPoint back = frame.to_geodetic(ned);
  EXPECT_LT(distance_m(p, back), kMillimetre)
      << "origin (" << frame.origin().lat_deg << ", " << frame.origin().lon_deg << ") point (" << p.lat_deg
      << ", " << p.lon_deg << ", " << p.height_m << ")";
  // The NED coordinates themselves must be right, not just invertible.
  EXPECT_LT((ned - reference_ned(frame.origin(), p)).norm(), kMillimetre);
}

TEST(LocalFrame, AxesPointNorthEastDown) {
  const GeodeticPoint origin{43.0, 5.0, -20.0};
  const LocalFrame frame(origin);
  EXPECT_LT(frame.to_ned(origin).norm(), 1e-9);

  // 1 km away on the ellipsoid is 1 km (1 + h / R) at height h (R = 6365 km north-south here), and the
  // tangent plane has risen above it by s^2 / 2R = 7.9 cm.
  const Eigen::Vector3d north = frame.to_ned(travel(origin, 0.0, 1000.0, origin.height_m));
  EXPECT_NEAR(north.x(), 1000.0 * (1.0 + origin.height_m / 6365e3), 1e-4);
  EXPECT_NEAR(north.y(), 0.0, 1e-6);
  EXPECT_NEAR(north.z(), 0.0785, 1e-3);

  const Eigen::Vector3d east = frame.to_ned(travel(origin, 90.0, 1000.0, origin.height_m));
  EXPECT_GT(east.y(), 999.9);
  EXPECT_NEAR(east.x(), 0.0, 0.2);  // a geodesic leaving eastwards stays in the east-down plane

  const Eigen::Vector3d above = frame.to_ned({origin.lat_deg, origin.lon_deg, origin.height_m + 10.0});
  EXPECT_LT((above - Eigen::Vector3d(0, 0, -10.0)).norm(), 1e-9);
}

TEST(LocalFrame, RotationIsOrthonormalAndMatchesOrigin) {
  const LocalFrame frame({-33.9, 151.2, 5.0});
  const Eigen::Matrix3d& R = frame.rotation_ecef_ned();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
  // Down points into the Earth: towards the centre, up to the geodetic/geocentric latitude difference.
  const Eigen::Vector3d to_centre = -frame.origin_ecef_m().normalized();
  EXPECT_GT(R.col(2).dot(to_centre), std::cos(deg_to_rad(0.2)));
}

TEST(LocalFrame, RoundTripsAnywhereOnEarthAtMillimetreLevel) {
  Sampler rng(20240601);
  for (int i = 0; i < 2000; ++i) {
    const LocalFrame frame(rng.anywhere());
    // Local points (within 100 km), and points anywhere else, antipode included.
    for (int j = 0; j < 5; ++j) {
      const GeodeticPoint near =
          travel(frame.origin(), rng.uniform(-180, 180), rng.uniform(0, 100e3), rng.uniform(-11000, 100));
      expect_round_trip(frame, near);
    }
    expect_round_trip(frame, rng.anywhere());
  }
}

TEST(LocalFrame, RoundTripsHundredKilometresAwayInEveryDirection) {
  const LocalFrame frame({59.9, 10.7, 0.0});
  for (double azimuth = -180.0; azimuth < 180.0; azimuth += 15.0) {
    for (double height : {-6000.0, 0.0, 500.0}) {
      const GeodeticPoint p = travel(frame.origin(), azimuth, 100e3, height);
      expect_round_trip(frame, p);
      // Horizontally about the distance (scaled by the height: the point's vertical is tilted 0.9 deg
      // from the origin's); the curvature drops the tangent plane by s^2 / 2R = 783 m.
      const Eigen::Vector3d ned = frame.to_ned(p);
      EXPECT_NEAR(ned.head<2>().norm(), 100e3 * (1.0 + height / 6.38e6), 10.0);
      EXPECT_NEAR(ned.z(), 783.0 - height, 10.0);
    }
  }
}

TEST(LocalFrame, CrossesTheAntimeridian) {
  const LocalFrame frame({10.0, 179.99, 0.0});
  const GeodeticPoint across{10.0, -179.99, 0.0};
  expect_round_trip(frame, across);
  // 0.02 deg of longitude at 10 deg N is about 2.19 km, to the east.
  const Eigen::Vector3d ned = frame.to_ned(across);
  EXPECT_NEAR(ned.y(), 2192.0, 2.0);
  EXPECT_NEAR(ned.x(), 0.0, 1.0);
  // Longitudes written in [0, 360) mean the same place.
  EXPECT_LT((frame.to_ned({10.0, 180.01, 0.0}) - ned).norm(), 1e-6);
  // Going back returns longitudes in [-180, 180].
  const GeodeticPoint back = frame.to_geodetic(ned);
  EXPECT_NEAR(back.lon_deg, -179.99, 1e-9);
  for (double lon : {-179.0, -179.999999, 180.0, -180.0, 179.0}) expect_round_trip(frame, {10.0, lon, -50.0});
}

TEST(LocalFrame, WorksNearAndAcrossBothPoles) {
  for (double pole : {90.0, -90.0}) {
    const double lat = pole > 0 ? 89.9999 : -89.9999;
    const LocalFrame frame({lat, 30.0, 0.0});
    // Across the pole: the same latitude on the opposite meridian, 22 m away.
    const GeodeticPoint across{lat, -150.0, 0.0};
    expect_round_trip(frame, across);
    EXPECT_NEAR(frame.to_ned(across).norm(), 22.3, 0.1);
    expect_round_trip(frame, {pole, 0.0, -100.0});
    for (double lon = -180.0; lon < 180.0; lon += 10.0) expect_round_trip(frame, {lat, lon, -30.0});
    // Across the pole is north of us near the north pole, south of us near the south pole.
    EXPECT_GT(frame.to_ned(across).x() * (pole > 0 ? 1.0 : -1.0), 22.0);
  }
  // An origin exactly on a pole is still a frame: its longitude orients north and east.
  const LocalFrame pole_frame({90.0, 0.0, 0.0});
  EXPECT_GT(pole_frame.to_ned({89.99, 180.0, 0.0}).x(), 1000.0);
  EXPECT_GT(pole_frame.to_ned({89.99, 90.0, 0.0}).y(), 1000.0);
  expect_round_trip(pole_frame, {89.5, 123.0, 10.0});
}

TEST(LocalFrame, EcefConversionsAreInverse) {
  const LocalFrame frame({0.0, 0.0, 0.0});
  // On the equator at lon 0: north = +z, east = +y, down = -x in ECEF.
  EXPECT_LT((frame.origin_ecef_m() - Eigen::Vector3d(6378137.0, 0, 0)).norm(), 1e-6);
  EXPECT_LT((frame.ned_to_ecef({1, 2, 3}) - Eigen::Vector3d(6378137.0 - 3, 2, 1)).norm(), 1e-6);
  const Eigen::Vector3d p_ecef(1e6, -2e6, 5e6);
  EXPECT_LT((frame.ned_to_ecef(frame.ecef_to_ned(p_ecef)) - p_ecef).norm(), 1e-8);
  const GeodeticPoint p{-45.0, -60.0, -4000.0};
  EXPECT_LT(distance_m(from_ecef(to_ecef(p)), p), 1e-6);
}

TEST(LocalFrame, NedEnuSwapAxes) {
  EXPECT_EQ(ned_to_enu({1, 2, 3}), Eigen::Vector3d(2, 1, -3));
  EXPECT_EQ(enu_to_ned(ned_to_enu({1, 2, 3})), Eigen::Vector3d(1, 2, 3));
}

TEST(GeodeticValidation, RejectsInvalidPointsWithAClearMessage) {
  EXPECT_FALSE(check({45.0, 10.0, 0.0}));
  EXPECT_FALSE(check({-90.0, 359.0, -11000.0}));
  EXPECT_EQ(*check({91.0, 0.0, 0.0}), "latitude 91 deg is outside [-90, 90]");
  EXPECT_TRUE(check({0.0, 361.0, 0.0}));
  EXPECT_TRUE(check({0.0, 0.0, INFINITY}));
  expect_usage_error([] { LocalFrame({90.5, 0.0, 0.0}); }, {"geo: LocalFrame origin", "latitude 90.5"});
  expect_usage_error([] { LocalFrame({NAN, 0.0, 0.0}); }, {"latitude is nan"});
  const LocalFrame frame({1.0, 2.0, 3.0});
  expect_usage_error([&] { frame.to_ned({0.0, NAN, 0.0}); }, {"LocalFrame::to_ned", "longitude is nan"});
  expect_usage_error([&] { frame.to_geodetic({0.0, NAN, 0.0}); }, {"not finite"});
  expect_usage_error([] { from_ecef({INFINITY, 0, 0}); }, {"from_ecef"});
}

}  // namespace
}  // namespace auvkit::geo
