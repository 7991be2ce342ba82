#include "eval/mesh_io.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "core/io.h"

namespace auvkit::eval {
namespace {

constexpr const char* kStage = "eval.mesh_io: ";

[[noreturn]] void fail(const std::string& path, std::optional<uint64_t> offset, const std::string& what) {
  throw core::InputError(path, offset, kStage + what);
}

std::string read_whole_file(const std::string& path) {
  auto src = core::open_file_source(path);  // throws InputError naming the file
  std::string bytes;
  if (src->seekable()) {
    bytes.resize(src->size());
    const std::size_t got = core::read_fully(*src, bytes.data(), bytes.size());
    bytes.resize(got);
  } else {
    char buf[1 << 16];
    while (std::size_t n = src->read(buf, sizeof buf)) bytes.append(buf, n);
  }
  return bytes;
}

std::string lower_extension(const std::string& path) {
  const auto slash = path.find_last_of("/\\");
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// A number of a text format; from_chars takes no leading '+', files do.
std::optional<double> parse_number(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<long long> parse_integer(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  long long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// Whitespace-separated tokens of a text file, with the line and byte offset of each for errors.
class Tokenizer {
 public:
  Tokenizer(std::string_view text, std::size_t start = 0, std::size_t line = 1)
      : text_(text), pos_(start), line_(line) {}

  // The next token, or an empty view at the end. Sets line() and offset() to the token's.
  std::string_view next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    token_offset_ = pos_;
    token_line_ = line_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(begin, pos_ - begin);
  }
  // Skips to the start of the next line (the rest of a "solid name" line).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  std::size_t line() const { return token_line_; }
  std::size_t offset() const { return token_offset_; }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::size_t line_;
  std::size_t token_offset_ = 0;
  std::size_t token_line_ = 0;
};

[[noreturn]] void fail_at_line(const std::string& path, std::size_t offset, std::size_t line,
                               const std::string& what) {
  fail(path, offset, "line " + std::to_string(line) + ": " + what);
}

// Triangles of a polygon (v0, v1, v2), (v0, v2, v3), ...: exact for convex faces, which is what mesh
// files hold; a non-convex polygon would need ear clipping.
void add_fan(TriangleMesh& mesh, const std::vector<uint32_t>& polygon) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
    mesh.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
}

// --------------------------------------------------------------------------------------------- PLY
enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<Scalar> scalar_from_name(std::string_view n) {
  if (n == "char" || n == "int8") return Scalar::kInt8;
  if (n == "uchar" || n == "uint8") return Scalar::kUint8;
  if (n == "short" || n == "int16") return Scalar::kInt16;
  if (n == "ushort" || n == "uint16") return Scalar::kUint16;
  if (n == "int" || n == "int32") return Scalar::kInt32;
  if (n == "uint" || n == "uint32") return Scalar::kUint32;
  if (n == "float" || n == "float32") return Scalar::kFloat32;
  if (n == "double" || n == "float64") return Scalar::kFloat64;
  return std::nullopt;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
    case Scalar::kUint8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUint16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUint32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kFloat32;  // of the items, for a list
  bool is_list = false;
  Scalar count_type = Scalar::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

// Reads one binary scalar as a double (every PLY integer type fits exactly).
class BinaryReader {
 public:
  BinaryReader(const std::string& path, std::string_view data, std::size_t pos, bool big_endian)
      : path_(path), data_(data), pos_(pos), big_endian_(big_endian) {}

  double read(Scalar s, const std::string& context) {
    const std::size_t n = scalar_size(s);
    if (data_.size() - pos_ < n) fail(path_, pos_, context + ": file ends inside the data");
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (big_endian_ != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
    switch (s) {
      case Scalar::kInt8:
        return static_cast<int8_t>(b[0]);
      case Scalar::kUint8:
        return b[0];
      case Scalar::kInt16:
        return load<int16_t>(b);
      case Scalar::kUint16:
        return load<uint16_t>(b);
      case Scalar::kInt32:
        return load<int32_t>(b);
      case Scalar::kUint32:
        return load<uint32_t>(b);
      case Scalar::kFloat32:
        return load<float>(b);
      case Scalar::kFloat64:
        return load<double>(b);
    }
    return 0.0;
  }
  void skip(std::size_t n, const std::string& context) {
    if (data_.size() - pos_ < n) fail(path_, pos_, context + ": file ends inside the data");
    pos_ += n;
  }
  std::size_t position() const { return pos_; }

 private:
  template <class T>
  static double load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  }
  const std::string& path_;
  std::string_view data_;
  std::size_t pos_;
  bool big_endian_;
};

// A list length or vertex index: a non-negative integer below 2^32.
uint32_t as_index(double v, const std::string& path, std::size_t offset, const std::string& context) {
  if (!(v >= 0.0) || v > 4294967295.0 || v != std::floor(v))
    fail(path, offset, context + ": " + std::to_string(v) + " is not a valid index or count");
  return static_cast<uint32_t>(v);
}

TriangleMesh load_ply(const std::string& path, const std::string& bytes) {
  // Header: lines up to "end_header".
  std::size_t pos = 0;
  std::size_t line_no = 0;
  auto next_line = [&](std::size_t& line_offset) -> std::optional<std::string_view> {
    if (pos >= bytes.size()) return std::nullopt;
    line_offset = pos;
    const std::size_t nl = bytes.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? bytes.size() : nl;
    std::string_view line(bytes.data() + pos, end - pos);
    pos = nl == std::string::npos ? bytes.size() : nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  auto words = [](std::string_view line) {
    std::vector<std::string_view> w;
    Tokenizer t(line);
    for (auto tok = t.next(); !tok.empty(); tok = t.next()) w.push_back(tok);
    return w;
  };

  std::size_t line_offset = 0;
  auto first = next_line(line_offset);
  if (!first || *first != "ply") fail(path, 0, "not a PLY file (the first line is not 'ply')");
  std::optional<PlyFormat> format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (auto line = next_line(line_offset)) {
    const auto w = words(*line);
    auto bad = [&](const std::string& what) {
      fail_at_line(path, line_offset, line_no, "PLY header: " + what);
    };
    if (w.empty()) continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() < 2) bad("format without a type");
      if (w[1] == "ascii")
        format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian")
        format = PlyFormat::kBinaryLittle;
      else if (w[1] == "binary_big_endian")
        format = PlyFormat::kBinaryBig;
      else
        bad("unknown format '" + std::string(w[1]) + "'");
    } else if (w[0] == "element") {
      if (w.size() != 3) bad("'element' needs a name and a count");
      const auto count = parse_integer(w[2]);
      if (!count || *count < 0)
        bad("element count '" + std::string(w[2]) + "' is not a non-negative integer");
      elements.push_back({std::string(w[1]), static_cast<uint64_t>(*count), {}});
    } else if (w[0] == "property") {
      if (elements.empty()) bad("property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        const auto ct = scalar_from_name(w[2]);
        const auto it = scalar_from_name(w[3]);
        if (!ct || !it) bad("unknown list type '" + std::string(w[2]) + " " + std::string(w[3]) + "'");
        if (*ct == Scalar::kFloat32 || *ct == Scalar::kFloat64) bad("list count type must be an integer");
        p = {std::string(w[4]), *it, true, *ct};
      } else if (w.size() == 3) {
        const auto t = scalar_from_name(w[1]);
        if (!t) bad("unknown property type '" + std::string(w[1]) + "'");
        p = {std::string(w[2]), *t, false, Scalar::kUint8};
      } else {
        bad("malformed property line");
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      bad("unknown keyword '" + std::string(w[0]) + "'");
    }
  }
  if (!ended) fail(path, bytes.size(), "PLY header has no end_header");
  if (!format) fail(path, 0, "PLY header has no format line");

  TriangleMesh mesh;
  bool have_vertices = false;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, iface = -1;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (is_vertex && !p.is_list) {
        if (p.name == "x") ix = static_cast<int>(k);
        if (p.name == "y") iy = static_cast<int>(k);
        if (p.name == "z") iz = static_cast<int>(k);
      }
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        iface = static_cast<int>(k);
    }
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
      fail(path, std::nullopt, "PLY element vertex lacks an x, y or z property");
    if (is_face && iface < 0) fail(path, std::nullopt, "PLY element face lacks a vertex_indices list");
    // Each record takes at least a byte, so a count beyond the bytes left is a lie: reserve no more.
    const auto plausible = static_cast<std::size_t>(std::min<uint64_t>(e.count, bytes.size() - pos));
    if (is_vertex) {
      have_vertices = true;
      mesh.vertices_m.reserve(plausible);
    }
    if (is_face) mesh.triangles.reserve(plausible);
    if (e.properties.empty()) continue;  // records of nothing: no bytes to read, however many

    std::vector<uint32_t> polygon;
    std::array<double, 3> xyz{};
    if (*format == PlyFormat::kAscii) {
      Tokenizer tok(bytes, pos, line_no + 1);
      auto number = [&](const std::string& context) {
        const auto t = tok.next();
        if (t.empty()) fail_at_line(path, tok.offset(), tok.line(), context + ": file ends inside the data");
        const auto v = parse_number(t);
        if (!v)
          fail_at_line(path, tok.offset(), tok.line(),
                       context + ": '" + std::string(t) + "' is not a number");
        return *v;
      };
      for (uint64_t i = 0; i < e.count; ++i) {
        const std::string context = "PLY " + e.name + " " + std::to_string(i);
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const auto& p = e.properties[k];
          if (!p.is_list) {
            const double v = number(context);
            if (static_cast<int>(k) == ix) xyz[0] = v;
            if (static_cast<int>(k) == iy) xyz[1] = v;
            if (static_cast<int>(k) == iz) xyz[2] = v;
            continue;
          }
          const double length = number(context);
          const uint32_t n = as_index(length, path, tok.offset(), context + " list length");
          if (static_cast<int>(k) == iface) polygon.clear();
          for (uint32_t j = 0; j < n; ++j) {
            const double v = number(context);
            if (static_cast<int>(k) == iface) polygon.push_back(as_index(v, path, tok.offset(), context));
          }
        }
        if (is_vertex) mesh.vertices_m.emplace_back(xyz[0], xyz[1], xyz[2]);
        if (is_face) add_fan(mesh, polygon);
      }
      // Continue after the last token of this element.
      tok.next();
      pos = tok.offset();
      line_no = tok.line() - 1;
    } else {
      BinaryReader in(path, bytes, pos, *format == PlyFormat::kBinaryBig);
      for (uint64_t i = 0; i < e.count; ++i) {
        const std::string context = "PLY " + e.name + " " + std::to_string(i);
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const auto& p = e.properties[k];
          if (!p.is_list) {
            const double v = in.read(p.type, context);
            if (static_cast<int>(k) == ix) xyz[0] = v;
            if (static_cast<int>(k) == iy) xyz[1] = v;
            if (static_cast<int>(k) == iz) xyz[2] = v;
            continue;
          }
          const std::size_t at = in.position();
          const uint32_t n = as_index(in.read(p.count_type, context), path, at, context + " list length");
          if (static_cast<int>(k) == iface) {
            polygon.clear();
            for (uint32_t j = 0; j < n; ++j) {
              const std::size_t item_at = in.position();
              polygon.push_back(as_index(in.read(p.type, context), path, item_at, context));
            }
          } else {
            // Skip the items, checking that they are there.
            in.skip(std::size_t{n} * scalar_size(p.type), context);
          }
        }
        if (is_vertex) mesh.vertices_m.emplace_back(xyz[0], xyz[1], xyz[2]);
        if (is_face) add_fan(mesh, polygon);
      }
      pos = in.position();
    }
  }
  if (!have_vertices) fail(path, std::nullopt, "PLY file has no vertex element");
  mesh.validate(path);
  return mesh;
}

// --------------------------------------------------------------------------------------------- OBJ
TriangleMesh load_obj(const std::string& path, const std::string& bytes) {
  TriangleMesh mesh;
  std::vector<std::size_t> triangle_line;  // for errors about indices found only at the end
  std::vector<uint32_t> polygon;
  std::size_t pos = 0;
  std::size_t line_no = 0;
  while (pos < bytes.size()) {
    const std::size_t line_offset = pos;
    const std::size_t nl = bytes.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? bytes.size() : nl;
    const std::string_view line(bytes.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    Tokenizer tok(line);
    const auto keyword = tok.next();
    auto bad = [&](const std::string& what) {
      fail_at_line(path, line_offset + tok.offset(), line_no, what);
    };
    if (keyword == "v") {
      double xyz[3];
      for (double& c : xyz) {
        const auto t = tok.next();
        const auto v = parse_number(t);
        if (!v)
          bad(t.empty() ? "vertex with fewer than 3 coordinates"
                        : "'" + std::string(t) + "' is not a number");
        c = *v;
      }
      mesh.vertices_m.emplace_back(xyz[0], xyz[1], xyz[2]);  // an optional w or colour is ignored
    } else if (keyword == "f") {
      polygon.clear();
      for (auto t = tok.next(); !t.empty(); t = tok.next()) {
        // "v", "v/vt", "v//vn", "v/vt/vn": the vertex index is before the first slash.
        const auto slash = t.find('/');
        const auto index_text = t.substr(0, slash);
        const auto i = parse_integer(index_text);
        if (!i || *i == 0) bad("'" + std::string(t) + "' is not a vertex index (1-based, or negative)");
        // Negative indices count back from the latest vertex: -1 is the last one defined so far.
        const long long zero_based = *i > 0 ? *i - 1 : static_cast<long long>(mesh.vertices_m.size()) + *i;
        if (zero_based < 0 || zero_based > 0xFFFFFFFFll)
          bad("vertex index " + std::to_string(*i) + " with " + std::to_string(mesh.vertices_m.size()) +
              " vertices defined so far");
        polygon.push_back(static_cast<uint32_t>(zero_based));
      }
      if (polygon.size() < 3) bad("face with fewer than 3 vertices");
      add_fan(mesh, polygon);
      triangle_line.resize(mesh.triangles.size(), line_no);
    }
    // vt, vn, g, o, s, usemtl, mtllib, l, p, comments: not geometry we need.
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (uint32_t k : mesh.triangles[t]) {
      if (k >= mesh.vertices_m.size())
        fail(path, std::nullopt,
             "line " + std::to_string(triangle_line[t]) + ": face uses vertex " + std::to_string(k + 1) +
                 " of " + std::to_string(mesh.vertices_m.size()));
    }
  }
  mesh.validate(path);
  return mesh;
}

// --------------------------------------------------------------------------------------------- STL
TriangleMesh load_stl_ascii(const std::string& path, const std::string& bytes) {
  TriangleMesh mesh;
  Tokenizer tok(bytes);
  auto bad = [&](const std::string& what) {
    fail_at_line(path, tok.offset(), tok.line(), "ASCII STL: " + what);
  };
  auto expect = [&](std::string_view word) {
    const auto t = tok.next();
    if (t != word) bad("expected '" + std::string(word) + "', found '" + std::string(t) + "'");
  };
  auto number = [&]() {
    const auto t = tok.next();
    const auto v = parse_number(t);
    if (!v) bad("'" + std::string(t) + "' is not a number");
    return *v;
  };
  std::vector<uint32_t> polygon;
  bool in_solid = false;
  for (auto t = tok.next(); !t.empty(); t = tok.next()) {
    if (t == "solid") {
      tok.skip_line();  // the solid's name, which may contain spaces
      in_solid = true;
    } else if (t == "endsolid") {
      tok.skip_line();
      in_solid = false;
    } else if (t == "facet" && in_solid) {
      expect("normal");
      for (int k = 0; k < 3; ++k) number();  // recomputed from the winding when needed
      expect("outer");
      expect("loop");
      polygon.clear();
      for (auto v = tok.next(); v != "endloop"; v = tok.next()) {
        if (v != "vertex") bad("expected 'vertex' or 'endloop', found '" + std::string(v) + "'");
        const double x = number(), y = number(), z = number();
        polygon.push_back(static_cast<uint32_t>(mesh.vertices_m.size()));
        mesh.vertices_m.emplace_back(x, y, z);
      }
      if (polygon.size() < 3) bad("facet with fewer than 3 vertices");
      add_fan(mesh, polygon);
      expect("endfacet");
    } else {
      bad("unexpected '" + std::string(t) + "'");
    }
  }
  return mesh;
}

float load_le_float(const char* p) {
  unsigned char b[4];
  std::memcpy(b, p, 4);
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
  float v;
  std::memcpy(&v, b, 4);
  return v;
}

uint32_t load_le_u32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
}

TriangleMesh load_stl_binary(const std::string& bytes, uint32_t count) {
  TriangleMesh mesh;
  mesh.vertices_m.reserve(std::size_t{count} * 3);
  mesh.triangles.reserve(count);
  // Record: normal (3 float), 3 corners (3 float each), 2-byte attribute.
  for (uint32_t t = 0; t < count; ++t) {
    const char* r = bytes.data() + 84 + std::size_t{t} * 50;
    const auto first = static_cast<uint32_t>(mesh.vertices_m.size());
    for (int k = 0; k < 3; ++k) {
      const char* v = r + 12 + 12 * k;
      mesh.vertices_m.emplace_back(load_le_float(v), load_le_float(v + 4), load_le_float(v + 8));
    }
    mesh.triangles.push_back({first, first + 1, first + 2});
  }
  return mesh;
}

TriangleMesh load_stl(const std::string& path, const std::string& bytes) {
  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. Its header may start with "solid"
  // too, so the size decides first: a file of exactly 84 + 50 n bytes is binary.
  std::optional<uint32_t> binary_count;
  if (bytes.size() >= 84) {
    const uint32_t n = load_le_u32(bytes.data() + 80);
    if (84 + uint64_t{n} * 50 == bytes.size()) binary_count = n;
  }
  std::size_t first = 0;
  while (first < bytes.size() && is_space(bytes[first])) ++first;
  const bool says_solid = bytes.compare(first, 5, "solid") == 0;
  TriangleMesh mesh;
  if (binary_count) {
    mesh = load_stl_binary(bytes, *binary_count);
  } else if (says_solid) {
    mesh = load_stl_ascii(path, bytes);
  } else if (bytes.size() >= 84) {
    const uint32_t n = load_le_u32(bytes.data() + 80);
    const uint64_t expected = 84 + uint64_t{n} * 50;
    if (expected > bytes.size())
      fail(path, bytes.size(),
           "binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(expected) +
               " bytes) but the file ends at byte " + std::to_string(bytes.size()));
    // Trailing bytes after the declared triangles (some exporters pad): read liberally.
    mesh = load_stl_binary(bytes, n);
  } else {
    fail(path, 0, "neither ASCII STL (no 'solid') nor binary STL (shorter than the 84-byte header)");
  }
  mesh.validate(path);
  // Each facet carries its own corners: weld the exact duplicates so that neighbours share vertices.
  return weld_vertices(mesh, 0.0);
}

// -------------------------------------------------------------------------------------- PLY writer
void put_u32(std::string& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
}
void put_f32(std::string& out, float f) { put_u32(out, std::bit_cast<uint32_t>(f)); }

}  // namespace

TriangleMesh load_mesh(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext != "ply" && ext != "obj" && ext != "stl")
    fail(path, std::nullopt, "unknown mesh file extension '" + ext + "' (expected .ply, .obj or .stl)");
  const std::string bytes = read_whole_file(path);
  if (ext == "ply") return load_ply(path, bytes);
  if (ext == "obj") return load_obj(path, bytes);
  return load_stl(path, bytes);
}

void save_ply(const TriangleMesh& mesh, const std::string& path) {
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by auvkit\nelement vertex " +
                    std::to_string(mesh.vertices_m.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(mesh.triangles.size()) +
                    "\nproperty list uchar uint vertex_indices\nend_header\n";
  out.reserve(out.size() + mesh.vertices_m.size() * 12 + mesh.triangles.size() * 13);
  for (const auto& v : mesh.vertices_m) {
    put_f32(out, static_cast<float>(v.x()));
    put_f32(out, static_cast<float>(v.y()));
    put_f32(out, static_cast<float>(v.z()));
  }
  for (const auto& t : mesh.triangles) {
    out.push_back(3);
    for (uint32_t k : t) put_u32(out, k);
  }
  auto sink = core::open_file_sink(path);  // tmp + rename on commit; OutputError on failure
  sink->write(out.data(), out.size());
  sink->commit();
}

}  // namespace auvkit::eval
