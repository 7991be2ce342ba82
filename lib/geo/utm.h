// UTM and UPS grid coordinates on WGS84 for map products (GeoTIFF, BAG, GeoJSON exports).
//
// Zones 1..60 are UTM; zone 0 is UPS (Universal Polar Stereographic), used by the standard rules
// north of 84 deg N and south of 80 deg S. Conversions go through GeographicLib's UTMUPS (Krueger's
// series to 6th order, about 5 nm accurate within the zone and well beyond it).
//
// Errors: invalid points, zones outside [0, 60] and coordinates outside the grid's allowed range
// throw core::UsageError starting "geo: ".
#pragma once

#include <optional>

#include "geo/geodetic.h"

namespace auvkit::geo {

struct UtmPoint {
  int zone = 0;          // 1..60 UTM, 0 UPS
  bool northern = true;  // hemisphere of the grid (false: false northing 10 000 km for UTM)
  double easting_m = 0.0;
  double northing_m = 0.0;
};

// A projected point with the grid's local properties at it.
struct UtmProjection {
  UtmPoint point;
  // Meridian convergence: the bearing of grid north measured clockwise from true north, so
  //   grid_bearing = true_bearing - convergence_rad.
  double convergence_rad = 0.0;
  // Point scale factor k: grid distance = k * distance on the ellipsoid (0.9996 on a UTM central meridian,
  // 0.994 at a pole in UPS).
  double scale = 1.0;
};

// The standard zone of p: 1..60 with the Norway (32V) and Svalbard (31X, 33X, 35X, 37X) exceptions,
// or 0 (UPS) for latitude >= 84 or < -80. Latitude and longitude bands are closed below, open above.
int utm_standard_zone(const GeodeticPoint& p);

// Geodetic -> grid. By default the standard zone and the point's own hemisphere. A map product that
// spans a zone edge or the equator forces one grid for all its points: zone (0..60) and/or northern;
// northings then continue across the equator (negative in a northern grid, above 10 000 km in a southern
// one). Throws UsageError if the point lies too far outside the forced grid (UTM easting outside
// [0, 1000] km, UPS outside [1200, 2800] km north or [700, 3300] km south). The height is ignored.
UtmProjection utm_projection(const GeodeticPoint& p, std::optional<int> zone = std::nullopt,
                             std::optional<bool> northern = std::nullopt);
inline UtmPoint to_utm(const GeodeticPoint& p, std::optional<int> zone = std::nullopt,
                       std::optional<bool> northern = std::nullopt) {
  return utm_projection(p, zone, northern).point;
}

// Grid -> geodetic, with height_m passed through. Throws UsageError for a zone outside [0, 60] or an
// easting/northing outside the grid's allowed range (see utm_projection).
GeodeticPoint from_utm(const UtmPoint& u, double height_m = 0.0);

// EPSG code of the WGS84 grid, for map exports: 326zz (UTM north), 327zz (UTM south),
// 32661 (UPS north), 32761 (UPS south). Throws UsageError for a zone outside [0, 60].
int utm_epsg(int zone, bool northern);

}  // namespace auvkit::geo
