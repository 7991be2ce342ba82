// nav.hydroblock: the text logs of CIDCO's Hydroblock 2.0 / Hydroball logger (CIDCO-dev/Poseidon,
// src/workspace/src/logger/src/loggerText.cpp). One file per sensor, a header line, then one record per
// line with a ';' separator (the logger's default; any single punctuation character is accepted):
//
//   Timestamp;Longitude;Latitude;EllipsoidalHeight;Status;Service     <- *_gnss.txt, ROS NavSatFix
//   2022-05-30 20:13:58.000000;-68.5146746670;48.4788570000;20.900;2;1
//   Timestamp;Depth                                                  <- *_sonar.txt, single-beam depth
//   2022-05-30 20:14:00.952522;4.800
//
// Timestamp: UTC (ROS time) "YYYY-MM-DD hh:mm:ss.uuuuuu". GNSS: degrees WGS84, height above the ellipsoid in
// metres (NavSatFix.altitude), Status = NavSatStatus.status (-1 no fix, 0 fix, 1 SBAS, 2 GBAS), Service =
// NavSatStatus.service bits (1 GPS, 2 GLONASS, 4 BeiDou, 8 Galileo). Sonar: depth below the transducer in
// metres, as the echosounder reported it (PointStamped.point.z); "nan" (no bottom) becomes a NaN range, and a
// GNSS line with status -1 and NaN coordinates a counted record without a fix.
//
// Mapping: GNSS -> auvkit.PositionFix on /nav/fix; depth -> auvkit.ProfilePing with one beam along the
// sonar's boresight on /sonar/profile/<sonar_sensor> (the topic convention for single-beam sonars), with a
// mounting that points the boresight down.
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "decode/decoders.h"
#include "decode/nav_common.h"
#include "decode/text.h"

namespace auvkit::decode {
namespace {

constexpr std::string_view kId = "nav.hydroblock";

enum class Kind { kUnknown, kGnss, kSonar };

struct Header {
  Kind kind = Kind::kUnknown;
  char separator = ';';
};

// The header line, with whatever separator the logger was configured with.
std::optional<Header> match_header(std::string_view line) {
  line = trim(strip_bom(line));
  constexpr std::string_view kFirst = "Timestamp";
  if (line.size() <= kFirst.size() || line.substr(0, kFirst.size()) != kFirst) return std::nullopt;
  const char sep = line[kFirst.size()];
  if (!std::ispunct(static_cast<unsigned char>(sep)) && sep != '\t' && sep != ' ') return std::nullopt;
  auto join = [&](std::initializer_list<std::string_view> names) {
    std::string s;
    for (auto n : names) s += (s.empty() ? "" : std::string(1, sep)) + std::string(n);
    return s;
  };
  if (line == join({"Timestamp", "Longitude", "Latitude", "EllipsoidalHeight", "Status", "Service"})) {
    return Header{Kind::kGnss, sep};
  }
  if (line == join({"Timestamp", "Depth"})) return Header{Kind::kSonar, sep};
  return std::nullopt;
}

// A header-less data line: its kind by field count, when the first field is a Hydroblock timestamp.
Kind kind_of_data_line(std::string_view line, char sep) {
  std::vector<std::string_view> f;
  split(line, sep, f);
  if (!parse_utc_timestamp(f[0])) return Kind::kUnknown;
  double v;
  for (size_t i = 1; i < f.size(); ++i)
    if (!parse_double(f[i], v)) return Kind::kUnknown;
  if (f.size() == 6) return Kind::kGnss;
  if (f.size() == 2) return Kind::kSonar;
  return Kind::kUnknown;
}

Confidence probe(std::span<const std::byte> head) {
  if (head.empty() || !looks_like_text(head)) return Confidence::kNone;
  const auto lines = head_lines(head, 4);
  if (lines.empty()) return Confidence::kNone;
  if (match_header(lines[0])) return Confidence::kCertain;
  // Header-less (a log cut out of a longer one): two data lines of one kind.
  if (lines.size() >= 2) {
    const Kind k = kind_of_data_line(strip_bom(lines[0]), ';');
    if (k != Kind::kUnknown && kind_of_data_line(lines[1], ';') == k) return Confidence::kMedium;
  }
  return Confidence::kNone;
}

// printf("%f") of a NaN: "nan" or "-nan".
bool is_nan(std::string_view s) {
  s = trim(s);
  return s == "nan" || s == "-nan" || s == "NaN" || s == "-NaN";
}

PositionFix::FixType fix_type_of(int64_t status) {
  switch (status) {
    case -1:
      return PositionFix::FIX_NONE;
    case 0:
      return PositionFix::FIX_SINGLE;
    case 1:  // SBAS
    case 2:  // GBAS: a ground-based correction (DGNSS or RTK; the log does not say which)
      return PositionFix::FIX_DGNSS;
    default:
      return PositionFix::FIX_UNKNOWN;
  }
}

class HydroblockDecoder final : public Decoder {
 public:
  HydroblockDecoder(core::ByteSource& source, const DecodeContext& context)
      : Decoder(std::string(kId), context),
        lines_(source, 1 << 16),
        gnss_sensor_(options().get_string("nav.hydroblock.gnss_sensor")),
        sonar_sensor_(options().get_string("nav.hydroblock.sonar_sensor")),
        sonar_topic_("/sonar/profile/" + sonar_sensor_) {}

  bool decode_next(MessageSink& out) override {
    Line line;
    while (lines_.next(line)) {
      if (line.too_long) {
        skip(line.offset, line.number, "line too long for a Hydroblock record");
        return true;
      }
      std::string_view text = line.number == 1 ? strip_bom(line.text) : line.text;
      if (is_blank(text)) continue;
      if (auto h = match_header(text)) {
        if (kind_ != Kind::kUnknown && h->kind != kind_) {
          skip(line.offset, line.number, "header of a different Hydroblock log in the middle of the file");
          return true;
        }
        kind_ = h->kind;
        separator_ = h->separator;
        continue;
      }
      if (kind_ == Kind::kUnknown) kind_ = kind_of_data_line(text, separator_);
      if (kind_ == Kind::kUnknown) {
        skip(line.offset, line.number, "neither a Hydroblock header nor a GNSS or depth record");
        return true;
      }
      split(text, separator_, fields_);
      const std::string problem = kind_ == Kind::kGnss ? gnss(out, line) : sonar(out, line);
      if (!problem.empty()) {
        skip(line.offset, line.number, problem + (line.terminated ? "" : " (last line, cut off?)"));
      }
      return true;
    }
    return false;
  }

 private:
  std::string gnss(MessageSink& out, const Line& line) {
    (void)line;
    if (fields_.size() != 6) return "expected 6 fields, got " + std::to_string(fields_.size());
    const auto stamp = parse_utc_timestamp(fields_[0]);
    if (!stamp) return "bad timestamp '" + std::string(fields_[0]) + "'";
    double lon, lat, height = 0;
    int64_t status, service;
    if (!parse_int(fields_[4], status) || status < -1 || status > 2)
      return "bad status '" + std::string(fields_[4]) + "'";
    if (!parse_int(fields_[5], service) || service < 0)
      return "bad service '" + std::string(fields_[5]) + "'";
    if (status == -1 && (is_nan(fields_[1]) || is_nan(fields_[2]))) {
      count_ignored("gnss without fix");  // ROS NavSatFix without a fix: NaN coordinates, a valid record
      return {};
    }
    if (!parse_double(fields_[1], lon) || lon < -180 || lon > 180)
      return "bad longitude '" + std::string(fields_[1]) + "'";
    if (!parse_double(fields_[2], lat) || lat < -90 || lat > 90)
      return "bad latitude '" + std::string(fields_[2]) + "'";
    const bool has_height = !is_nan(fields_[3]);
    if (has_height && !parse_double(fields_[3], height))
      return "bad height '" + std::string(fields_[3]) + "'";
    sensor(unknown_mounting(gnss_sensor_, "CIDCO Hydroblock GNSS receiver"));
    fix_.Clear();
    fix_.set_stamp_ns(*stamp);
    fix_.set_frame_id(gnss_sensor_);
    fix_.set_sensor(gnss_sensor_);
    fix_.set_source(PositionFix::SOURCE_GNSS);
    fix_.set_fix_type(fix_type_of(status));
    fix_.set_latitude_deg(lat);
    fix_.set_longitude_deg(lon);
    if (has_height) fix_.set_height_m(height);
    count("gnss");
    emit(out, "/nav/fix", *stamp, fix_);
    return {};
  }

  std::string sonar(MessageSink& out, const Line& line) {
    (void)line;
    if (fields_.size() != 2) return "expected 2 fields, got " + std::to_string(fields_.size());
    const auto stamp = parse_utc_timestamp(fields_[0]);
    if (!stamp) return "bad timestamp '" + std::string(fields_[0]) + "'";
    double depth;
    if (is_nan(fields_[1]))
      depth = std::numeric_limits<double>::quiet_NaN();  // no bottom detected
    else if (!parse_double(fields_[1], depth))
      return "bad depth '" + std::string(fields_[1]) + "'";
    if (!announced_sonar_) {
      // The Hydroblock's echosounder looks straight down: sonar x (boresight) = body down, i.e.
      // R_body_sonar = Ry(-90 deg), which maps (1, 0, 0) to (0, 0, 1).
      auto m = unknown_mounting(sonar_sensor_, "CIDCO Hydroblock single-beam echosounder");
      m.pitch_rad = -kPi / 2;
      m.extra["orientation"] = "boresight down (assumed: the logger does not record it)";
      sensor(m);
      announced_sonar_ = true;
    }
    ping_.Clear();
    ping_.set_stamp_ns(*stamp);
    ping_.set_frame_id(sonar_sensor_);
    ping_.set_sensor(sonar_sensor_);
    ping_.set_ping_number(ping_number_++);
    ping_.add_angles_rad(0.0f);
    ping_.add_ranges_m(static_cast<float>(depth));
    count("depth");
    emit(out, sonar_topic_, *stamp, ping_);
    return {};
  }

  LineReader lines_;
  std::string gnss_sensor_, sonar_sensor_, sonar_topic_;
  Kind kind_ = Kind::kUnknown;
  char separator_ = ';';
  std::vector<std::string_view> fields_;
  PositionFix fix_;
  ProfilePing ping_;
  uint64_t ping_number_ = 0;
  bool announced_sonar_ = false;
};

}  // namespace

DecoderInfo hydroblock_decoder() {
  DecoderInfo d;
  d.id = std::string(kId);
  d.description =
      "CIDCO Hydroblock 2.0 text logs: GNSS fixes (*_gnss.txt) and single-beam depths (*_sonar.txt)";
  d.docs = "docs/tools/sonar-decode.md#navhydroblock";
  d.topics = {"/nav/fix auvkit.PositionFix", "/sonar/profile/<sonar_sensor> auvkit.ProfilePing"};
  d.options.add(
      string_option("nav.hydroblock.gnss_sensor", "gnss", "sensor and frame name of the GNSS fixes"));
  d.options.add(
      string_option("nav.hydroblock.sonar_sensor", "sbes",
                    "sensor and frame name of the single-beam echosounder (topic /sonar/profile/NAME)"));
  d.probe = probe;
  d.create = [](core::ByteSource& source, const DecodeContext& context) -> std::unique_ptr<Decoder> {
    return std::make_unique<HydroblockDecoder>(source, context);
  };
  return d;
}

}  // namespace auvkit::decode
