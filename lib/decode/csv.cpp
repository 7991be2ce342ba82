// nav.csv: any delimited text navigation log, with a column mapping. Columns are found by header name
// (case-insensitive; units in brackets such as "Depth (m)" are ignored) or given with --set
// nav.csv.<quantity>_column=NAME or =N (1-based index; required without a header line). "none" turns a
// quantity off. Per row:
//
//   time                        -> the stamp (nav.csv.time_format: ISO 8601 UTC or Unix s/ms/us/ns)
//   lat + lon [+ height]        -> /nav/fix auvkit.PositionFix (degrees WGS84; height above the ellipsoid)
//   depth                       -> /nav/depth auvkit.Depth (m, positive down)
//   altitude                    -> /nav/altitude auvkit.Altitude (m above the seabed)
//   heading, roll, pitch        -> /nav/attitude auvkit.Attitude (nav.csv.angle_unit; absent ones NaN)
//
// An empty cell means "not in this row". A row whose mapped cells do not parse is a skipped record. A
// header whose columns cannot be mapped is bad input (core::InputError); an option naming a column the
// header does not have is a usage error.
// Quoted fields ("...") are unquoted; a delimiter inside quotes is not supported.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "decode/decoders.h"
#include "decode/nav_common.h"
#include "decode/text.h"

namespace auvkit::decode {
namespace {

constexpr std::string_view kId = "nav.csv";

enum Quantity { kTime, kLat, kLon, kHeight, kDepth, kAltitude, kHeading, kRoll, kPitch, kQuantities };

constexpr std::array<std::string_view, kQuantities> kNames = {
    "time", "lat", "lon", "height", "depth", "altitude", "heading", "roll", "pitch"};

// Header names each quantity is found by, after normalize().
const std::array<std::vector<std::string_view>, kQuantities>& aliases() {
  static const std::array<std::vector<std::string_view>, kQuantities> a = {{
      {"time", "timestamp", "datetime", "date_time", "utc", "time_utc", "utc_time", "utctime", "unix_time",
       "unixtime", "epoch", "stamp", "stamp_ns", "time_s", "t"},
      {"lat", "latitude", "lat_deg", "latitude_deg"},
      {"lon", "lng", "long", "longitude", "lon_deg", "longitude_deg"},
      {"height", "ellipsoidalheight", "ellipsoidal_height", "ellipsoid_height", "height_m", "hae"},
      {"depth", "depth_m", "vehicle_depth"},
      {"altitude", "altitude_m", "alt", "height_above_seabed"},
      {"heading", "heading_deg", "yaw", "hdg"},
      {"roll", "roll_deg"},
      {"pitch", "pitch_deg"},
  }};
  return a;
}

// "Depth (m)" -> "depth"; "Time [UTC]" -> "time"; spaces and dashes -> '_'.
std::string normalize(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  const size_t bracket = s.find_first_of("([");
  if (bracket != std::string_view::npos && bracket > 0) s = trim(s.substr(0, bracket));
  std::string out;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (c == ' ' || c == '-' || c == '_' || c == '.')
      out += '_';
  }
  return out;
}

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

// The delimiter of a header line: the most frequent of , ; tab |.
char detect_delimiter(std::string_view line) {
  char best = ',';
  size_t best_n = 0;
  for (char c : {',', ';', '\t', '|'}) {
    const size_t n = static_cast<size_t>(std::count(line.begin(), line.end(), c));
    if (n > best_n) {
      best = c;
      best_n = n;
    }
  }
  return best_n ? best : ' ';
}

std::optional<char> parse_delimiter(const std::string& s) {
  if (s == "auto") return std::nullopt;
  if (s == "tab" || s == "\\t") return '\t';
  if (s == "space") return ' ';
  if (s == "comma") return ',';
  if (s == "semicolon") return ';';
  if (s == "pipe") return '|';
  if (s.size() == 1) return s[0];
  throw core::UsageError("nav.csv.delimiter = " + s +
                         ", must be auto, one character, tab, space, comma, semicolon or pipe");
}

// Column index of each quantity (-1 = not mapped), from the options and the header.
struct Mapping {
  std::array<int, kQuantities> column;
  Mapping() { column.fill(-1); }
  bool has(Quantity q) const { return column[q] >= 0; }
  bool any_output() const {
    return (has(kLat) && has(kLon)) || has(kDepth) || has(kAltitude) || has(kHeading) || has(kRoll) ||
           has(kPitch);
  }
};

// Auto-maps a header by name; for probing and the defaults.
Mapping auto_map(const std::vector<std::string_view>& header) {
  Mapping m;
  for (int q = 0; q < kQuantities; ++q) {
    for (size_t i = 0; i < header.size() && m.column[q] < 0; ++i) {
      const std::string n = normalize(header[i]);
      for (auto a : aliases()[q]) {
        if (n == a) {
          m.column[q] = static_cast<int>(i);
          break;
        }
      }
    }
  }
  return m;
}

// Unix time from a number whose unit is guessed from its magnitude (1e9 s is 2001; 1e12 ms, 1e15 us, 1e18
// ns).
std::optional<uint64_t> unix_time(double v, std::string_view format) {
  if (v < 0) return std::nullopt;
  double scale;
  if (format == "unix_s")
    scale = 1e9;
  else if (format == "unix_ms")
    scale = 1e6;
  else if (format == "unix_us")
    scale = 1e3;
  else if (format == "unix_ns")
    scale = 1;
  else
    scale = v < 1e11 ? 1e9 : v < 1e14 ? 1e6 : v < 1e17 ? 1e3 : 1;
  const double ns = v * scale;
  if (ns >= 1.8e19) return std::nullopt;
  return static_cast<uint64_t>(std::llround(ns));
}

std::optional<uint64_t> parse_time(std::string_view cell, std::string_view format) {
  cell = unquote(cell);
  if (format == "iso" || format == "auto") {
    if (auto t = parse_utc_timestamp(cell)) return t;
    if (format == "iso") return std::nullopt;
  }
  int64_t i;
  if (format == "unix_ns" && parse_int(cell, i))
    return i >= 0 ? std::optional<uint64_t>(uint64_t(i)) : std::nullopt;
  double v;
  if (!parse_double(cell, v)) return std::nullopt;
  return unix_time(v, format);
}

Confidence probe(std::span<const std::byte> head) {
  if (head.empty() || !looks_like_text(head)) return Confidence::kNone;
  const auto lines = head_lines(head, 8);
  if (lines.size() < 2) return Confidence::kNone;
  const std::string_view header = strip_bom(lines[0]);
  const char d = detect_delimiter(header);
  std::vector<std::string_view> h, row;
  split(header, d, h);
  if (h.size() < 2) return Confidence::kNone;
  const Mapping m = auto_map(h);
  if (!m.has(kTime) || !m.any_output()) return Confidence::kNone;
  split(lines[1], d, row);
  if (row.size() != h.size() || !parse_time(row[m.column[kTime]], "auto")) return Confidence::kNone;
  return Confidence::kLow;
}

class CsvDecoder final : public Decoder {
 public:
  CsvDecoder(core::ByteSource& source, const DecodeContext& context)
      : Decoder(std::string(kId), context),
        lines_(source, 1 << 20),
        header_(options().get_bool("nav.csv.header")),
        skip_lines_(static_cast<uint64_t>(options().get_int("nav.csv.skip_lines"))),
        time_format_(options().get_string("nav.csv.time_format")),
        radians_(options().get_string("nav.csv.angle_unit") == "rad"),
        sensor_(options().get_string("nav.csv.sensor")),
        delimiter_(parse_delimiter(options().get_string("nav.csv.delimiter"))) {
    if (!header_) {
      // Without a header every column is given by index; the mapping is known now.
      map_columns({}, 0);
    }
  }

  bool decode_next(MessageSink& out) override {
    Line line;
    while (lines_.next(line)) {
      if (line.number <= skip_lines_) continue;
      if (line.too_long) {
        skip(line.offset, line.number, "line too long");
        return true;
      }
      std::string_view text = line.number == 1 ? strip_bom(line.text) : line.text;
      if (is_blank(text)) continue;
      if (!delimiter_) delimiter_ = detect_delimiter(text);
      if (!mapped_) {
        split(text, *delimiter_, fields_);
        map_columns(fields_, line.offset);
        continue;
      }
      const std::string problem = row(out, text);
      if (!problem.empty())
        skip(line.offset, line.number, problem + (line.terminated ? "" : " (last line, cut off?)"));
      return true;
    }
    return false;
  }

 private:
  // Resolves every nav.csv.<q>_column against the header (empty when there is none).
  void map_columns(const std::vector<std::string_view>& header, uint64_t header_offset) {
    const Mapping automatic = auto_map(header);
    std::string header_list;
    for (auto h : header) header_list += (header_list.empty() ? "" : ", ") + std::string(unquote(h));
    for (int q = 0; q < kQuantities; ++q) {
      const std::string key = "nav.csv." + std::string(kNames[q]) + "_column";
      const std::string spec = options().get_string(key);
      if (spec.empty()) {
        mapping_.column[q] = automatic.column[q];
        continue;
      }
      if (spec == "none") continue;
      int64_t index;
      if (parse_int(spec, index)) {
        if (index < 1) throw core::UsageError(key + " = " + spec + ", column numbers start at 1");
        mapping_.column[q] = static_cast<int>(index - 1);
        continue;
      }
      for (size_t i = 0; i < header.size(); ++i) {
        if (unquote(header[i]) == spec || normalize(header[i]) == normalize(spec)) {
          mapping_.column[q] = static_cast<int>(i);
          break;
        }
      }
      if (!mapping_.has(static_cast<Quantity>(q))) {
        throw core::UsageError(header.empty()
                                   ? key + " = " + spec + ": without a header line, give a column number"
                                   : key + " = " + spec + ": no such column in " + context().file +
                                         " (its header has: " + header_list + ")");
      }
    }
    if (!mapping_.has(kTime) || !mapping_.any_output() || mapping_.has(kLat) != mapping_.has(kLon)) {
      const std::string what =
          "nav.csv: cannot map the columns" +
          (header.empty() ? std::string() : " (header: " + header_list + ")") +
          "; give nav.csv.time_column and lat_column + lon_column, depth_column, altitude_column or "
          "heading/roll/pitch_column with --set";
      // Without a header the options alone are at fault (exit 2); with one, the file's columns (exit 3).
      if (header.empty()) throw core::UsageError(what);
      throw core::InputError(context().file, header_offset, what);
    }
    for (int c : mapping_.column) needed_ = std::max(needed_, c + 1);
    mapped_ = true;
  }

  // A mapped cell: nullopt when empty; false when it does not parse.
  bool cell(Quantity q, std::optional<double>& out) const {
    out.reset();
    if (!mapping_.has(q)) return true;
    const std::string_view s = unquote(fields_[static_cast<size_t>(mapping_.column[q])]);
    if (s.empty()) return true;
    double v;
    if (!parse_double(s, v)) return false;
    out = v;
    return true;
  }

  std::string row(MessageSink& out, std::string_view text) {
    split(text, *delimiter_, fields_);
    if (static_cast<int>(fields_.size()) < needed_) {
      return "expected at least " + std::to_string(needed_) + " fields, got " +
             std::to_string(fields_.size());
    }
    const auto stamp = parse_time(fields_[static_cast<size_t>(mapping_.column[kTime])], time_format_);
    if (!stamp) return "bad time '" + std::string(fields_[static_cast<size_t>(mapping_.column[kTime])]) + "'";
    std::array<std::optional<double>, kQuantities> v;
    for (int q = kLat; q < kQuantities; ++q) {
      if (!cell(static_cast<Quantity>(q), v[q])) {
        return "bad " + std::string(kNames[q]) + " '" +
               std::string(fields_[static_cast<size_t>(mapping_.column[q])]) + "'";
      }
    }
    if (v[kLat].has_value() != v[kLon].has_value()) return "latitude without longitude or the reverse";
    if (v[kLat] && (std::abs(*v[kLat]) > 90 || std::abs(*v[kLon]) > 180))
      return "latitude or longitude out of range";
    bool wrote = false;
    if (v[kLat]) {
      PositionFix fix;
      fix.set_stamp_ns(*stamp);
      fix.set_frame_id(sensor_);
      fix.set_sensor(sensor_);
      fix.set_latitude_deg(*v[kLat]);
      fix.set_longitude_deg(*v[kLon]);
      if (v[kHeight]) fix.set_height_m(*v[kHeight]);
      emit(out, "/nav/fix", *stamp, fix);
      wrote = true;
    }
    if (v[kDepth]) {
      Depth depth;
      depth.set_stamp_ns(*stamp);
      depth.set_frame_id(sensor_);
      depth.set_sensor(sensor_);
      depth.set_depth_m(*v[kDepth]);
      emit(out, "/nav/depth", *stamp, depth);
      wrote = true;
    }
    if (v[kAltitude]) {
      Altitude altitude;
      altitude.set_stamp_ns(*stamp);
      altitude.set_frame_id(sensor_);
      altitude.set_sensor(sensor_);
      altitude.set_altitude_m(*v[kAltitude]);
      altitude.set_valid(true);
      emit(out, "/nav/altitude", *stamp, altitude);
      wrote = true;
    }
    if (v[kHeading] || v[kRoll] || v[kPitch]) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      auto angle = [&](Quantity q) { return v[q] ? (radians_ ? *v[q] : deg_to_rad(*v[q])) : nan; };
      Attitude a;
      a.set_stamp_ns(*stamp);
      a.set_frame_id(sensor_);
      a.set_sensor(sensor_);
      a.set_heading_rad(angle(kHeading));
      a.set_roll_rad(angle(kRoll));
      a.set_pitch_rad(angle(kPitch));
      emit(out, "/nav/attitude", *stamp, a);
      wrote = true;
    }
    if (!announced_) {
      sensor(unknown_mounting(sensor_, "CSV navigation log"));
      announced_ = true;
    }
    if (wrote)
      count("row");
    else
      count_ignored("row without values");
    return {};
  }

  LineReader lines_;
  bool header_;
  uint64_t skip_lines_;
  std::string time_format_;
  bool radians_;
  std::string sensor_;
  std::optional<char> delimiter_;
  Mapping mapping_;
  bool mapped_ = false;
  int needed_ = 0;
  bool announced_ = false;
  std::vector<std::string_view> fields_;
};

}  // namespace

DecoderInfo csv_decoder() {
  DecoderInfo d;
  d.id = std::string(kId);
  d.description =
      "generic delimited text (CSV, TSV, ';'): time plus position, depth, altitude or attitude columns";
  d.docs = "docs/tools/sonar-decode.md#navcsv";
  d.topics = {"/nav/fix auvkit.PositionFix", "/nav/depth auvkit.Depth", "/nav/altitude auvkit.Altitude",
              "/nav/attitude auvkit.Attitude"};
  d.options.add(
      string_option("nav.csv.delimiter", "auto",
                    "field delimiter: auto (the most frequent of , ; tab | in the header), one character, "
                    "tab, space, comma, semicolon or pipe"));
  d.options.add(bool_option("nav.csv.header", true,
                            "the first line (after nav.csv.skip_lines) names the columns (default true)"));
  d.options.add({.key = "nav.csv.skip_lines", .type = core::OptionType::kInt, .default_value = "0",
                 .help = "lines to ignore before the header (a logger's preamble)", .min = 0, .max = 1e9});
  static constexpr std::array<std::string_view, kQuantities> kWhat = {"time",
                                                                      "latitude (deg)",
                                                                      "longitude (deg)",
                                                                      "height above the ellipsoid (m)",
                                                                      "depth (m, down)",
                                                                      "altitude above the seabed (m)",
                                                                      "heading",
                                                                      "roll",
                                                                      "pitch"};
  for (int q = 0; q < kQuantities; ++q) {
    const std::string name(kNames[q]);
    std::string help = "column of the " + std::string(kWhat[q]) +
                       ": header name or 1-based number; empty = found by name; none = off";
    d.options.add(string_option("nav.csv." + name + "_column", "", help, "COLUMN"));
  }
  d.options.add(
      choice_option("nav.csv.time_format", {"auto", "iso", "unix_s", "unix_ms", "unix_us", "unix_ns"}, "auto",
                    "time column: ISO 8601 UTC or Unix time; auto = ISO, else Unix with the unit guessed "
                    "from the magnitude"));
  d.options.add(
      choice_option("nav.csv.angle_unit", {"deg", "rad"}, "deg", "unit of heading, roll and pitch"));
  d.options.add(string_option("nav.csv.sensor", "nav", "sensor and frame name of the messages"));
  d.probe = probe;
  d.create = [](core::ByteSource& source, const DecodeContext& context) -> std::unique_ptr<Decoder> {
    return std::make_unique<CsvDecoder>(source, context);
  };
  return d;
}

}  // namespace auvkit::decode
