// nav.dvl-a50: Water Linked DVL A50 (and A125) TCP JSON API reports, one JSON object per line, as a
// logger on the TCP port writes them (e.g. nschang/mr-dvl). A velocity report ("json_v1"):
//
//   {"time":104.90,"vx":0.0247,"vy":-0.0177,"vz":-0.0185,"fom":0.00018,"altitude":1.748,
//    "transducers":[{"id":0,"velocity":-0.029,"distance":1.864,"rssi":33.67,"nsd":20.22,"beam_valid":true},...],
//    "velocity_valid":true,"status":0,"format":"json_v1"}
//
// `time` is the milliseconds since the previous velocity report, not a clock: a json_v1 log carries no
// absolute time. Stamps are therefore  t_0 = start_time,  t_i = t_{i-1} + time_i  (i >= 1), where start_time
// is nav.dvl-a50.start_time, or 1970-01-01T00:00:00Z with a warning when it is not given (the first
// report's own delta refers to a report that was not logged). Reports of json_v2/v3 that carry
// `time_of_validity` (microseconds since the Unix epoch) are stamped with it instead.
//
// A line byte-identical to the last good report is the same report logged twice (the mr-dvl logs hold 22 such
// repeats: same delta, same four beams to 17 digits); it is dropped (nav.dvl-a50.drop_duplicates) and
// counted as "duplicate", not as damage.
//
// Mapping -> auvkit.DvlVelocity on /nav/dvl: vx/vy/vz -> velocity_mps (the DVL's frame: x forward, y
// starboard, z down, as Water Linked defines it), velocity_valid, fom -> figure_of_merit_mps, altitude ->
// altitude_m (when >= 0), status, covariance (v2+) -> velocity_covariance, each transducer -> a DvlBeam
// (id, velocity -> velocity_mps, distance -> range_m, rssi -> rssi_db, nsd -> nsd_db, beam_valid -> valid).
// The report has no lock-mode field: a valid velocity is taken as bottom lock (the A50's default mode).
#include <cmath>
#include <nlohmann/json.hpp>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "core/time.h"
#include "decode/decoders.h"
#include "decode/nav_common.h"
#include "decode/text.h"

namespace auvkit::decode {
namespace {

constexpr std::string_view kId = "nav.dvl-a50";

bool is_velocity_report(const nlohmann::json& j) {
  return j.is_object() && j.contains("vx") && j.contains("vy") && j.contains("vz") &&
         j.contains("transducers");
}

Confidence probe(std::span<const std::byte> head) {
  if (head.empty() || !looks_like_text(head)) return Confidence::kNone;
  const auto lines = head_lines(head, 8);
  Confidence best = Confidence::kNone;
  for (auto line : lines) {
    line = trim(strip_bom(line));
    if (line.empty()) continue;
    if (line.front() != '{') return best;
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded()) {
      if (is_velocity_report(j)) return Confidence::kCertain;
      if (j.is_object() && j.contains("format") && j["format"].is_string() &&
          j["format"].get<std::string>().rfind("json_v", 0) == 0) {
        best = Confidence::kHigh;
      }
    } else if (line.find("\"transducers\"") != std::string_view::npos &&
               line.find("\"vx\"") != std::string_view::npos) {
      best = std::max(best, Confidence::kHigh);  // a report cut by the head's end
    }
  }
  return best;
}

// Reads a number member; false when absent or not a number.
bool number(const nlohmann::json& j, const char* key, double& out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return false;
  out = it->get<double>();
  return std::isfinite(out);
}

class DvlA50Decoder final : public Decoder {
 public:
  DvlA50Decoder(core::ByteSource& source, const DecodeContext& context)
      : Decoder(std::string(kId), context),
        lines_(source, 1 << 16),
        sensor_(options().get_string("nav.dvl-a50.sensor")),
        drop_duplicates_(options().get_bool("nav.dvl-a50.drop_duplicates")) {
    const std::string start = options().get_string("nav.dvl-a50.start_time");
    if (!start.empty()) {
      try {
        clock_ns_ = core::parse_time_ns(start);
      } catch (const core::UsageError& e) {
        throw core::UsageError("nav.dvl-a50.start_time = " + start + ": " + e.what());
      }
      have_start_ = true;
    }
  }

  bool decode_next(MessageSink& out) override {
    Line line;
    while (lines_.next(line)) {
      if (line.too_long) {
        skip(line.offset, line.number, "line too long for a DVL report");
        return true;
      }
      const std::string_view text = trim(line.number == 1 ? strip_bom(line.text) : line.text);
      if (text.empty()) continue;
      if (drop_duplicates_ && text == previous_) {
        count_ignored("duplicate");
        continue;
      }
      std::string problem;
      try {
        problem = report(out, text);
      } catch (const nlohmann::json::exception& e) {
        problem = std::string("malformed report: ") + e.what();
      }
      if (problem.empty()) {
        previous_.assign(text);  // duplicates are repeats of the last good report, damage in between or not
      } else {
        skip(line.offset, line.number, problem + (line.terminated ? "" : " (last line, cut off?)"));
      }
      return true;
    }
    return false;
  }

 private:
  std::string report(MessageSink& out, std::string_view text) {
    auto j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded()) return "not valid JSON";
    if (!j.is_object()) return "not a JSON object";
    if (auto type = j.find("type"); type != j.end() && type->is_string() && *type != "velocity") {
      count_ignored(type->get<std::string>());  // dead-reckoning "position_local", command responses, ...
      return {};
    }
    if (j.contains("response_to")) {
      count_ignored("response");
      return {};
    }
    if (!is_velocity_report(j)) return "not a velocity report (no vx, vy, vz, transducers)";
    double dt_ms = 0, vx, vy, vz;
    const bool has_tov = j.contains("time_of_validity");
    if (!has_tov) {
      if (!number(j, "time", dt_ms)) return "missing or bad 'time'";
      if (dt_ms < 0 || dt_ms > 3.6e6)
        return "implausible 'time' " + std::to_string(dt_ms) + " ms since the last report";
    }
    if (!number(j, "vx", vx) || !number(j, "vy", vy) || !number(j, "vz", vz)) return "bad vx, vy or vz";
    const auto& beams = j["transducers"];
    if (!beams.is_array()) return "'transducers' is not an array";

    dvl_.Clear();
    for (const auto& b : beams) {
      double id, v, d, rssi = 0, nsd = 0;
      if (!b.is_object() || !number(b, "id", id) || !number(b, "velocity", v) || !number(b, "distance", d)) {
        return "bad transducer entry";
      }
      auto* beam = dvl_.add_beams();
      beam->set_id(static_cast<uint32_t>(std::max(0.0, id)));
      beam->set_velocity_mps(v);
      beam->set_range_m(d);
      auto valid = b.find("beam_valid");
      beam->set_valid(valid != b.end() && valid->is_boolean() && valid->get<bool>());
      if (number(b, "rssi", rssi)) beam->set_rssi_db(rssi);
      if (number(b, "nsd", nsd)) beam->set_nsd_db(nsd);
    }

    uint64_t stamp;
    if (has_tov) {
      double tov_us;
      if (!number(j, "time_of_validity", tov_us) || tov_us < 0) return "bad 'time_of_validity'";
      stamp = static_cast<uint64_t>(std::llround(tov_us * 1e3));
    } else {
      if (!have_start_ && !warned_) {
        warn(
            "the reports carry no absolute time ('time' is the ms since the previous report): stamps count "
            "from "
            "1970-01-01T00:00:00Z; give --set nav.dvl-a50.start_time=YYYY-MM-DDThh:mm:ssZ");
        warned_ = true;
      }
      if (started_) clock_ns_ += static_cast<uint64_t>(std::llround(dt_ms * 1e6));
      started_ = true;
      stamp = clock_ns_;
    }

    const auto vv = j.find("velocity_valid");
    const bool valid = vv != j.end() && vv->is_boolean() && vv->get<bool>();
    dvl_.set_stamp_ns(stamp);
    dvl_.set_frame_id(sensor_);
    dvl_.set_sensor(sensor_);
    dvl_.set_lock(valid ? DvlVelocity::LOCK_BOTTOM : DvlVelocity::LOCK_NONE);
    dvl_.mutable_velocity_mps()->set_x(vx);
    dvl_.mutable_velocity_mps()->set_y(vy);
    dvl_.mutable_velocity_mps()->set_z(vz);
    dvl_.set_velocity_valid(valid);
    double fom, altitude, status;
    if (number(j, "fom", fom)) dvl_.set_figure_of_merit_mps(fom);
    if (number(j, "altitude", altitude) && altitude >= 0) dvl_.set_altitude_m(altitude);
    if (number(j, "status", status)) dvl_.set_status(static_cast<uint32_t>(std::max(0.0, status)));
    if (auto cov = j.find("covariance"); cov != j.end() && cov->is_array() && cov->size() == 3) {
      std::vector<double> c;
      for (const auto& row : *cov) {
        if (!row.is_array() || row.size() != 3) break;
        for (const auto& x : row)
          if (x.is_number()) c.push_back(x.get<double>());
      }
      if (c.size() == 9)
        for (double x : c) dvl_.add_velocity_covariance(x);
    }
    sensor(unknown_mounting(sensor_, "Water Linked DVL A50"));
    count("velocity");
    emit(out, "/nav/dvl", stamp, dvl_);
    return {};
  }

  LineReader lines_;
  std::string sensor_;
  bool drop_duplicates_;
  std::string previous_;
  uint64_t clock_ns_ = 0;
  bool have_start_ = false;
  bool started_ = false;
  bool warned_ = false;
  DvlVelocity dvl_;
};

}  // namespace

DecoderInfo dvl_a50_decoder() {
  DecoderInfo d;
  d.id = std::string(kId);
  d.description = "Water Linked DVL A50 TCP JSON velocity reports (json_v1..v3), one per line";
  d.docs = "docs/tools/sonar-decode.md#navdvl-a50";
  d.topics = {"/nav/dvl auvkit.DvlVelocity"};
  d.options.add(
      string_option("nav.dvl-a50.start_time", "",
                    "UTC time of the first report (json_v1 logs have no clock; default 1970-01-01 with a "
                    "warning): ns since the epoch or ISO 8601",
                    "TIME"));
  d.options.add(string_option("nav.dvl-a50.sensor", "dvl", "sensor and frame name of the DVL"));
  d.options.add(bool_option(
      "nav.dvl-a50.drop_duplicates", true,
      "drop a line identical to the last good report (the same report logged twice) (default true)"));
  d.probe = probe;
  d.create = [](core::ByteSource& source, const DecodeContext& context) -> std::unique_ptr<Decoder> {
    return std::make_unique<DvlA50Decoder>(source, context);
  };
  return d;
}

}  // namespace auvkit::decode
