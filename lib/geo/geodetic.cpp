#include "geo/geodetic.h"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Math.hpp>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "geo/internal.h"

namespace auvkit::geo {
namespace internal {

std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

void fail(const std::string& context, const std::string& what) {
  throw core::UsageError("geo: " + context + ": " + what);
}

void require_valid(const GeodeticPoint& p, const std::string& context) {
  if (auto problem = check(p)) fail(context, *problem);
}

}  // namespace internal

using internal::format_number;

std::optional<std::string> check(const GeodeticPoint& p) {
  if (!std::isfinite(p.lat_deg)) return "latitude is " + format_number(p.lat_deg);
  if (std::abs(p.lat_deg) > 90.0) {
    return "latitude " + format_number(p.lat_deg) + " deg is outside [-90, 90]";
  }
  if (!std::isfinite(p.lon_deg)) return "longitude is " + format_number(p.lon_deg);
  // Both the [-180, 180] and the [0, 360) conventions; anything beyond is a unit or field mix-up.
  if (std::abs(p.lon_deg) > 360.0) {
    return "longitude " + format_number(p.lon_deg) + " deg is outside [-360, 360]";
  }
  if (!std::isfinite(p.height_m)) return "height is " + format_number(p.height_m);
  return std::nullopt;
}

Eigen::Vector3d to_ecef(const GeodeticPoint& p) {
  internal::require_valid(p, "to_ecef");
  Eigen::Vector3d x;
  GeographicLib::Geocentric::WGS84().Forward(p.lat_deg, p.lon_deg, p.height_m, x.x(), x.y(), x.z());
  return x;
}

GeodeticPoint from_ecef(const Eigen::Vector3d& p_ecef_m) {
  if (!p_ecef_m.allFinite()) internal::fail("from_ecef", "ECEF position is not finite");
  GeodeticPoint p;
  GeographicLib::Geocentric::WGS84().Reverse(p_ecef_m.x(), p_ecef_m.y(), p_ecef_m.z(), p.lat_deg, p.lon_deg,
                                             p.height_m);
  return p;
}

Eigen::Matrix3d rotation_ecef_ned(const GeodeticPoint& p) {
  internal::require_valid(p, "rotation_ecef_ned");
  // sincosd reduces the angle in degrees first, so 90 and 180 give exact zeros.
  double slat, clat, slon, clon;
  GeographicLib::Math::sincosd(p.lat_deg, slat, clat);
  GeographicLib::Math::sincosd(p.lon_deg, slon, clon);
  Eigen::Matrix3d R;
  R.col(0) << -slat * clon, -slat * slon, clat;   // north
  R.col(1) << -slon, clon, 0.0;                   // east
  R.col(2) << -clat * clon, -clat * slon, -slat;  // down
  return R;
}

LocalFrame::LocalFrame(const GeodeticPoint& origin) : origin_(origin) {
  internal::require_valid(origin, "LocalFrame origin");
  origin_ecef_m_ = to_ecef(origin);
  R_ecef_ned_ = geo::rotation_ecef_ned(origin);
}

Eigen::Vector3d LocalFrame::ecef_to_ned(const Eigen::Vector3d& p_ecef_m) const {
  return R_ecef_ned_.transpose() * (p_ecef_m - origin_ecef_m_);
}

Eigen::Vector3d LocalFrame::ned_to_ecef(const Eigen::Vector3d& p_ned_m) const {
  return origin_ecef_m_ + R_ecef_ned_ * p_ned_m;
}

Eigen::Vector3d LocalFrame::to_ned(const GeodeticPoint& p) const {
  internal::require_valid(p, "LocalFrame::to_ned");
  return ecef_to_ned(to_ecef(p));
}

GeodeticPoint LocalFrame::to_geodetic(const Eigen::Vector3d& p_ned_m) const {
  if (!p_ned_m.allFinite()) internal::fail("LocalFrame::to_geodetic", "NED position is not finite");
  return from_ecef(ned_to_ecef(p_ned_m));
}

}  // namespace auvkit::geo
