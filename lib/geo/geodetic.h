// Geodetic positions on WGS84, Earth-centred Earth-fixed (ECEF) coordinates and the mission's local
// north-east-down (NED) tangent frame. See docs/frames.md.
//
// Degrees appear only in GeodeticPoint, the user's edge; everything else is metres and radians.
// Conversions are exact (GeographicLib's Geocentric, accurate to nanometres), not flat-earth, so a
// point 100 km or 10 000 km from the origin round-trips to well under a millimetre.
//
// Errors: an invalid argument (NaN, latitude outside [-90, 90], ...) throws core::UsageError with a
// message starting "geo: ". Code that reads positions from input data should call check() first and
// report a problem as core::InputError naming the file and record.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

namespace auvkit::geo {

// A position on the WGS84 ellipsoid.
//   lat_deg   geodetic latitude, degrees, in [-90, 90], positive north
//   lon_deg   longitude, degrees, positive east; any value in [-360, 360] is accepted on input
//             (both the [-180, 180] and [0, 360) conventions); outputs are in [-180, 180]
//   height_m  height above the ellipsoid, metres, positive up (a vehicle at depth has height < 0
//             near the geoid; this is not depth below the sea surface)
struct GeodeticPoint {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;
};

// What is wrong with p ("latitude 91 deg is outside [-90, 90]"), or nullopt when it is valid.
std::optional<std::string> check(const GeodeticPoint& p);

// Geodetic -> ECEF (metres; x through (0, 0), z through the north pole). Throws UsageError on invalid p.
Eigen::Vector3d to_ecef(const GeodeticPoint& p);
// ECEF -> geodetic. Throws UsageError if p_ecef_m is not finite.
GeodeticPoint from_ecef(const Eigen::Vector3d& p_ecef_m);

// Rotation from the NED frame at p to ECEF; its columns are north, east and down in ECEF:
//   n = (-sin(lat) cos(lon), -sin(lat) sin(lon),  cos(lat))
//   e = (-sin(lon),           cos(lon),           0       )
//   d = (-cos(lat) cos(lon), -cos(lat) sin(lon), -sin(lat))
// At a pole the longitude still fixes which way "north" and "east" point. Height does not matter.
Eigen::Matrix3d rotation_ecef_ned(const GeodeticPoint& p);

// The local NED tangent frame at a mission origin: x north, y east, z down, origin on the ellipsoid
// normal through the origin at the origin's height. It is a rigid rotation of ECEF, so it covers the
// whole Earth, but "north" and "down" are those of the origin: far away, z is no longer the local
// vertical (100 km away, about 0.9 deg off).
class LocalFrame {
 public:
  // Throws UsageError when origin is invalid.
  explicit LocalFrame(const GeodeticPoint& origin);

  const GeodeticPoint& origin() const { return origin_; }
  const Eigen::Vector3d& origin_ecef_m() const { return origin_ecef_m_; }
  const Eigen::Matrix3d& rotation_ecef_ned() const { return R_ecef_ned_; }

  // Geodetic -> NED metres. Throws UsageError on invalid p.
  Eigen::Vector3d to_ned(const GeodeticPoint& p) const;
  // NED metres -> geodetic. Throws UsageError if p_ned_m is not finite.
  GeodeticPoint to_geodetic(const Eigen::Vector3d& p_ned_m) const;

  //   p_ned = R_ecef_ned^T (p_ecef - o_ecef)
  Eigen::Vector3d ecef_to_ned(const Eigen::Vector3d& p_ecef_m) const;
  //   p_ecef = o_ecef + R_ecef_ned p_ned
  Eigen::Vector3d ned_to_ecef(const Eigen::Vector3d& p_ned_m) const;

 private:
  GeodeticPoint origin_;
  Eigen::Vector3d origin_ecef_m_;
  Eigen::Matrix3d R_ecef_ned_;
};

// NED <-> ENU (east-north-up, the ROS/Foxglove world convention) for vectors and points:
//   (n, e, d) <-> (e, n, -d). The same matrix both ways.
inline Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v_ned) { return {v_ned.y(), v_ned.x(), -v_ned.z()}; }
inline Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu) { return {v_enu.y(), v_enu.x(), -v_enu.z()}; }

}  // namespace auvkit::geo
