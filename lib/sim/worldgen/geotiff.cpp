#include "sim/worldgen/geotiff.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <vector>

#include "core/error.h"

namespace auvkit::sim {
namespace {

// Byte access with bounds checks and the file's byte order.
class Bytes {
 public:
  Bytes(std::string path, std::vector<unsigned char> data) : path_(std::move(path)), data_(std::move(data)) {}
  [[noreturn]] void fail(std::optional<uint64_t> offset, const std::string& what) const {
    throw core::InputError(path_, offset, "GeoTIFF: " + what);
  }
  void need(uint64_t offset, uint64_t size) const {
    if (offset + size > data_.size() || offset + size < offset) fail(offset, "truncated (needs " + std::to_string(size) + " bytes here)");
  }
  uint64_t get(uint64_t offset, int size) const {
    need(offset, size);
    uint64_t v = 0;
    for (int i = 0; i < size; ++i) {
      const uint64_t b = data_[offset + i];
      v |= little_ ? b << (8 * i) : b << (8 * (size - 1 - i));
    }
    return v;
  }
  uint16_t u16(uint64_t o) const { return static_cast<uint16_t>(get(o, 2)); }
  uint32_t u32(uint64_t o) const { return static_cast<uint32_t>(get(o, 4)); }
  double f64(uint64_t o) const {
    const uint64_t v = get(o, 8);
    double d;
    std::memcpy(&d, &v, 8);
    return d;
  }
  float f32(uint64_t o) const {
    const uint32_t v = u32(o);
    float f;
    std::memcpy(&f, &v, 4);
    return f;
  }
  std::size_t size() const { return data_.size(); }
  bool little_ = true;

 private:
  std::string path_;
  std::vector<unsigned char> data_;
};

struct Entry {
  uint16_t type = 0;
  uint32_t count = 0;
  uint64_t value_offset = 0;  // where the values are (inline in the entry when they fit in 4 bytes)
};

int type_size(uint16_t type) {
  switch (type) {
    case 1: case 2: case 6: case 7: return 1;
    case 3: case 8: return 2;
    case 4: case 9: case 11: return 4;
    case 5: case 10: case 12: return 8;
    default: return 0;
  }
}

// The i-th value of an integer or floating-point tag as a double.
double value(const Bytes& b, const Entry& e, uint32_t i) {
  const uint64_t o = e.value_offset + static_cast<uint64_t>(i) * type_size(e.type);
  switch (e.type) {
    case 1: case 7: return static_cast<double>(b.get(o, 1));
    case 3: return b.u16(o);
    case 4: return b.u32(o);
    case 8: return static_cast<int16_t>(b.u16(o));
    case 9: return static_cast<int32_t>(b.u32(o));
    case 11: return b.f32(o);
    case 12: return b.f64(o);
    case 5: return static_cast<double>(b.u32(o)) / std::max<uint32_t>(1, b.u32(o + 4));
    default: b.fail(e.value_offset, "tag value of unsupported type " + std::to_string(e.type));
  }
}

}  // namespace

Seabed read_geotiff_seabed(const std::string& path, const GeoTiffPlacement& place) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path, std::nullopt, "GeoTIFF: cannot open the file");
  Bytes b(path, std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {}));
  b.need(0, 8);
  const uint16_t order = static_cast<uint16_t>(b.get(0, 2));
  if (order == 0x4949) b.little_ = true;
  else if (order == 0x4d4d) b.little_ = false;
  else b.fail(0, "not a TIFF file (no II/MM byte-order mark)");
  const uint16_t magic = b.u16(2);
  if (magic == 43) b.fail(2, "BigTIFF is not supported");
  if (magic != 42) b.fail(2, "not a TIFF file (magic " + std::to_string(magic) + ", expected 42)");

  const uint32_t ifd = b.u32(4);
  const uint16_t n = b.u16(ifd);
  std::map<uint16_t, Entry> tags;
  for (uint16_t k = 0; k < n; ++k) {
    const uint64_t o = ifd + 2 + 12ull * k;
    Entry e{b.u16(o + 2), b.u32(o + 4), 0};
    const uint64_t bytes = static_cast<uint64_t>(e.count) * type_size(e.type);
    e.value_offset = bytes <= 4 ? o + 8 : b.u32(o + 8);
    if (type_size(e.type) > 0) b.need(e.value_offset, bytes);
    tags[b.u16(o)] = e;
  }
  auto tag = [&](uint16_t id, const char* name) -> const Entry& {
    const auto it = tags.find(id);
    if (it == tags.end() || it->second.count == 0) b.fail(ifd, std::string("required tag ") + name + " (" + std::to_string(id) + ") is missing");
    return it->second;
  };
  auto scalar = [&](uint16_t id, double fallback) {
    const auto it = tags.find(id);
    return it == tags.end() || it->second.count == 0 ? fallback : value(b, it->second, 0);
  };
  const auto width = static_cast<std::size_t>(value(b, tag(256, "ImageWidth"), 0));
  const auto height = static_cast<std::size_t>(value(b, tag(257, "ImageLength"), 0));
  if (width < 2 || height < 2) b.fail(ifd, "image must be at least 2 x 2 pixels");
  if (scalar(259, 1) != 1) b.fail(ifd, "compressed TIFF (Compression " + std::to_string(static_cast<int>(scalar(259, 1))) + ") is not supported; write it uncompressed");
  if (scalar(277, 1) != 1) b.fail(ifd, "only one sample per pixel is supported");
  if (scalar(317, 1) != 1) b.fail(ifd, "a Predictor is not supported");
  const int bits = static_cast<int>(scalar(258, 1));
  const int format = static_cast<int>(scalar(339, 1));  // 1 unsigned, 2 signed, 3 IEEE float
  const bool supported = (format == 3 && (bits == 32 || bits == 64)) || (format == 2 && (bits == 16 || bits == 32)) ||
                         (format == 1 && bits == 16);
  if (!supported) b.fail(ifd, "sample format " + std::to_string(format) + " with " + std::to_string(bits) + " bits is not supported (float32/64, int16/32, uint16)");
  const int sample_bytes = bits / 8;
  auto sample = [&](uint64_t o) -> double {
    if (format == 3) return bits == 32 ? static_cast<double>(b.f32(o)) : b.f64(o);
    if (format == 2) return bits == 16 ? static_cast<double>(static_cast<int16_t>(b.u16(o))) : static_cast<int32_t>(b.u32(o));
    return b.u16(o);
  };

  // Pixels, from strips (whole rows) or tiles (blocks padded to the tile size at the right and bottom).
  std::vector<double> pixels(width * height);
  const bool tiled = tags.count(324) > 0;
  const std::size_t block_w = tiled ? static_cast<std::size_t>(value(b, tag(322, "TileWidth"), 0)) : width;
  const std::size_t block_h = tiled ? static_cast<std::size_t>(value(b, tag(323, "TileLength"), 0))
                                    : static_cast<std::size_t>(std::min<double>(scalar(278, height), height));
  if (block_w == 0 || block_h == 0) b.fail(ifd, "tile or strip size is zero");
  const Entry& offsets = tiled ? tag(324, "TileOffsets") : tag(273, "StripOffsets");
  const std::size_t across = (width + block_w - 1) / block_w, down = (height + block_h - 1) / block_h;
  if (offsets.count < across * down) b.fail(offsets.value_offset, "fewer tile/strip offsets than blocks");
  for (std::size_t by = 0; by < down; ++by) {
    for (std::size_t bx = 0; bx < across; ++bx) {
      const auto start = static_cast<uint64_t>(value(b, offsets, static_cast<uint32_t>(by * across + bx)));
      const std::size_t rows_here = std::min(block_h, height - by * block_h);
      b.need(start, static_cast<uint64_t>((rows_here - 1) * block_w + std::min(block_w, width - bx * block_w)) * sample_bytes);
      for (std::size_t y = 0; y < rows_here; ++y) {
        for (std::size_t x = 0; x < block_w && bx * block_w + x < width; ++x) {
          pixels[(by * block_h + y) * width + bx * block_w + x] = sample(start + (y * block_w + x) * sample_bytes);
        }
      }
    }
  }

  const Entry& scale = tag(33550, "ModelPixelScale");
  const Entry& tie = tag(33922, "ModelTiepoint");
  if (scale.count < 2 || tie.count < 6) b.fail(scale.value_offset, "ModelPixelScale needs 2+ and ModelTiepoint 6 values");
  const double sx = value(b, scale, 0), sy = value(b, scale, 1);
  if (!(sx > 0) || std::fabs(sx - sy) > 1e-6 * sx) b.fail(scale.value_offset, "pixels must be square and positive (ModelPixelScale " + std::to_string(sx) + " x " + std::to_string(sy) + ")");
  const double ti = value(b, tie, 0), tj = value(b, tie, 1), tx = value(b, tie, 3), ty = value(b, tie, 4);
  double area_shift = 0.5;  // GTRasterTypeGeoKey (1025): 1 PixelIsArea (default), 2 PixelIsPoint
  if (const auto it = tags.find(34735); it != tags.end() && it->second.count >= 4) {
    const auto keys = static_cast<uint32_t>(value(b, it->second, 3));
    for (uint32_t k = 0; k < keys && 4 + 4 * k + 3 < it->second.count; ++k) {
      if (value(b, it->second, 4 + 4 * k) == 1025 && value(b, it->second, 4 + 4 * k + 3) == 2) area_shift = 0.0;
    }
  }
  std::optional<double> nodata;
  if (const auto it = tags.find(42113); it != tags.end() && it->second.type == 2) {
    std::string text;
    for (uint32_t i = 0; i < it->second.count; ++i) {
      const char ch = static_cast<char>(b.get(it->second.value_offset + i, 1));
      if (ch) text += ch;
    }
    try {
      nodata = std::stod(text);
    } catch (...) {
    }
  }

  Seabed s;
  s.cell_m = sx;
  s.columns = height;
  s.rows = width;
  // Pixel centre (i, j) -> X, Y -> world north/east; seabed column c = file row (height - 1 - c).
  s.origin_east_m = tx + (0 - ti + area_shift) * sx - place.origin_x_m;
  s.origin_north_m = ty - (static_cast<double>(height - 1) - tj + area_shift) * sy - place.origin_y_m;
  s.depth_m.resize(width * height);
  std::size_t missing = 0;
  for (std::size_t j = 0; j < height; ++j) {
    for (std::size_t i = 0; i < width; ++i) {
      const double v = pixels[j * width + i];
      if (!std::isfinite(v) || (nodata && v == *nodata)) ++missing;
      s.depth_m[s.index(i, height - 1 - j)] = static_cast<float>(place.values_are_depth ? v : -v);
    }
  }
  if (missing) b.fail(std::nullopt, std::to_string(missing) + " no-data pixels; fill them before using the grid as a seabed");
  return s;
}

}  // namespace auvkit::sim
