// A minimal GeoTIFF depth-grid reader: baseline uncompressed TIFF (not BigTIFF), one sample per pixel,
// stored in strips or tiles, float32 / float64 / int16 / uint16 / int32, little or big endian, with the
// GeoTIFF tags ModelPixelScale (33550) and ModelTiepoint (33922), the raster type (PixelIsArea or
// PixelIsPoint, from the GeoKeyDirectory 34735) and GDAL's no-data tag (42113).
//
// Placement: the file's CRS must be projected in metres (UTM, a local grid). A pixel (column i, row j)
// centre is at
//   X = X_tie + (i - I_tie + a) s_x,   Y = Y_tie - (j - J_tie + a) s_y,   a = 0.5 for PixelIsArea, 0 for Point
// and maps to the world as north = Y - origin_y_m, east = X - origin_x_m (origin_*: the world origin in the
// file's CRS). Pixels must be square (s_x = s_y). The seabed's columns run north, so file row j becomes
// seabed column (height - 1 - j) and file column i seabed row i.
#pragma once

#include <string>

#include "sim/world.h"

namespace auvkit::sim {

struct GeoTiffPlacement {
  double origin_x_m = 0.0;  // easting of the world origin in the file's CRS
  double origin_y_m = 0.0;  // northing
  bool values_are_depth = false;  // false: values are elevations (negative below the sea), depth = -value
};

// depth_m filled, backscatter left empty. Throws core::InputError naming the file, the byte offset where
// known, and what is unsupported or wrong (compression, no-data pixels, missing georeferencing, ...).
Seabed read_geotiff_seabed(const std::string& path, const GeoTiffPlacement& placement);

}  // namespace auvkit::sim
