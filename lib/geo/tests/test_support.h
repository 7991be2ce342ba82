// Shared helpers for the geo tests: an independent error measure, a portable fixed-seed sampler and a
// check for UsageError messages.
#pragma once

#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <random>
#include <string>

#include "core/error.h"
#include "geo/geodetic.h"

namespace auvkit::geo::test_support {

// 3-D distance between two geodetic points in metres, through GeographicLib's ECEF directly (not the
// code under test), so a wrong latitude, longitude or height all show up in metres.
inline double distance_m(const GeodeticPoint& a, const GeodeticPoint& b) {
  double ax, ay, az, bx, by, bz;
  GeographicLib::Geocentric::WGS84().Forward(a.lat_deg, a.lon_deg, a.height_m, ax, ay, az);
  GeographicLib::Geocentric::WGS84().Forward(b.lat_deg, b.lon_deg, b.height_m, bx, by, bz);
  return std::hypot(ax - bx, ay - by, az - bz);
}

// Uniform doubles from a fixed seed. std::uniform_real_distribution differs between standard libraries;
// this does not, so a failing sample reproduces everywhere.
class Sampler {
 public:
  explicit Sampler(uint64_t seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1p-53;
  }
  // A point uniform over the sphere's area, height in [-11000, 1000] m (ocean trench to low flight).
  GeodeticPoint anywhere() {
    const double lat_deg = std::asin(uniform(-1.0, 1.0)) * 180.0 / std::numbers::pi;
    return {lat_deg, uniform(-180.0, 180.0), uniform(-11000.0, 1000.0)};
  }

 private:
  std::mt19937_64 engine_;
};

// Expects fn to throw core::UsageError whose message contains every one of parts.
inline void expect_usage_error(const std::function<void()>& fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "expected core::UsageError";
  } catch (const core::UsageError& e) {
    const std::string message = e.what();
    for (const auto& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
  }
}

}  // namespace auvkit::geo::test_support
