#include "geo/utm.h"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/UTMUPS.hpp>
#include <cmath>
#include <string>

#include "geo/internal.h"
#include "geo/rotation.h"

namespace auvkit::geo {
namespace {

using GeographicLib::UTMUPS;

void require_zone(int zone, const std::string& context) {
  if (zone < UTMUPS::MINZONE || zone > UTMUPS::MAXZONE) {
    internal::fail(context, "zone " + std::to_string(zone) + " is outside [0, 60] (0 = UPS)");
  }
}

std::string grid_name(int zone, bool northern) {
  if (zone == UTMUPS::UPS) return northern ? "UPS N" : "UPS S";
  return std::to_string(zone) + (northern ? "N" : "S");
}

std::string point_text(const GeodeticPoint& p) {
  return "(" + internal::format_number(p.lat_deg) + ", " + internal::format_number(p.lon_deg) + ")";
}

}  // namespace

int utm_standard_zone(const GeodeticPoint& p) {
  internal::require_valid(p, "utm_standard_zone");
  return UTMUPS::StandardZone(p.lat_deg, p.lon_deg);
}

UtmProjection utm_projection(const GeodeticPoint& p, std::optional<int> zone, std::optional<bool> northern) {
  internal::require_valid(p, "to_utm");
  if (zone) require_zone(*zone, "to_utm");
  UtmProjection out;
  UtmPoint& u = out.point;
  double gamma_deg = 0.0;
  try {
    UTMUPS::Forward(p.lat_deg, p.lon_deg, u.zone, u.northern, u.easting_m, u.northing_m, gamma_deg, out.scale,
                    zone.value_or(UTMUPS::STANDARD));
    if (northern && *northern != u.northern) {
      // Same zone, other hemisphere's false northing: continues the northing across the equator.
      UTMUPS::Transfer(u.zone, u.northern, u.easting_m, u.northing_m, u.zone, *northern, u.easting_m,
                       u.northing_m, u.zone);
      u.northern = *northern;
    }
  } catch (const GeographicLib::GeographicErr& e) {
    const int z = zone.value_or(UTMUPS::StandardZone(p.lat_deg, p.lon_deg));
    internal::fail("to_utm", "point " + point_text(p) + " is outside the allowed range of grid " +
                                 grid_name(z, northern.value_or(p.lat_deg >= 0.0)) + " (" + e.what() + ")");
  }
  out.convergence_rad = deg_to_rad(gamma_deg);
  return out;
}

GeodeticPoint from_utm(const UtmPoint& u, double height_m) {
  require_zone(u.zone, "from_utm");
  if (!std::isfinite(u.easting_m) || !std::isfinite(u.northing_m) || !std::isfinite(height_m)) {
    internal::fail("from_utm", "easting, northing or height is not finite");
  }
  GeodeticPoint p;
  p.height_m = height_m;
  try {
    UTMUPS::Reverse(u.zone, u.northern, u.easting_m, u.northing_m, p.lat_deg, p.lon_deg);
  } catch (const GeographicLib::GeographicErr& e) {
    internal::fail("from_utm", "easting " + internal::format_number(u.easting_m) + " m, northing " +
                                   internal::format_number(u.northing_m) + " m is outside grid " +
                                   grid_name(u.zone, u.northern) + " (" + e.what() + ")");
  }
  return p;
}

int utm_epsg(int zone, bool northern) {
  require_zone(zone, "utm_epsg");
  // 32661 and 32761 are UPS North and South; 326zz and 327zz the UTM zones.
  if (zone == UTMUPS::UPS) return northern ? 32661 : 32761;
  return (northern ? 32600 : 32700) + zone;
}

}  // namespace auvkit::geo
