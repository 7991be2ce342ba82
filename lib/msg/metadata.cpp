#include "msg/metadata.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/error.h"

namespace auvkit::msg {
namespace {

constexpr std::string_view kGridPrefix = "auvkit.grid.";
constexpr std::string_view kGridLayerPrefix = "auvkit.grid.layer.";

std::string format_double(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

[[noreturn]] void bad(std::string_view record, const std::string& what) {
  throw core::InputError(std::string(record), std::nullopt,
                         "metadata record " + std::string(record) + ": " + what);
}

double parse_double(std::string_view record, const std::string& key, const std::string& text) {
  double v = 0.0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    bad(record, key + " = \"" + text + "\" is not a number");
  return v;
}

uint64_t parse_u64(std::string_view record, const std::string& key, std::string_view text) {
  uint64_t v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
    bad(record, key + ": \"" + std::string(text) + "\" is not a non-negative integer");
  }
  return v;
}

// Removes and returns entries[key]; nullopt when absent.
std::optional<std::string> take(MetadataMap& entries, const std::string& key) {
  auto it = entries.find(key);
  if (it == entries.end()) return std::nullopt;
  std::string v = std::move(it->second);
  entries.erase(it);
  return v;
}

double take_double(std::string_view record, MetadataMap& entries, const std::string& key,
                   std::optional<double> fallback) {
  auto v = take(entries, key);
  if (!v) {
    if (!fallback) bad(record, "missing key " + key);
    return *fallback;
  }
  return parse_double(record, key, *v);
}

// Throws when `version` ("major.minor") is of a newer major version than this build reads.
void check_format_version(std::string_view record, const std::string& version) {
  const auto dot = version.find('.');
  const uint64_t major = parse_u64(record, "format_version", std::string_view(version).substr(0, dot));
  if (major > static_cast<uint64_t>(kFormatMajorVersion)) {
    bad(record, "format_version " + version + " is newer than this build reads (major version " +
                    std::to_string(kFormatMajorVersion) + ")");
  }
}

void put_all(MetadataMap& out, std::string_view prefix, const MetadataMap& values) {
  for (const auto& [k, v] : values) out[std::string(prefix) + k] = v;
}

}  // namespace

MetadataMap MissionMetadata::to_metadata() const {
  MetadataMap m = extra;
  m["format_version"] = format_version;
  m["origin_lat_deg"] = format_double(origin_lat_deg);
  m["origin_lon_deg"] = format_double(origin_lon_deg);
  m["origin_height_m"] = format_double(origin_height_m);
  m["vehicle"] = vehicle;
  m["mission"] = mission;
  // Conventions, fixed for the format; written so that the file describes itself.
  m["units"] = "SI";
  m["angles"] = "rad";
  m["time"] = "ns since the Unix epoch, UTC";
  m["world_frame"] = "NED at origin";
  m["body_frame"] = "FRD";
  return m;
}

MissionMetadata MissionMetadata::from_metadata(const MetadataMap& entries) {
  constexpr std::string_view r = kMissionRecord;
  MetadataMap m = entries;
  MissionMetadata out;
  out.format_version = take(m, "format_version").value_or(std::string(kFormatVersion));
  check_format_version(r, out.format_version);
  out.origin_lat_deg = take_double(r, m, "origin_lat_deg", std::nullopt);
  out.origin_lon_deg = take_double(r, m, "origin_lon_deg", std::nullopt);
  out.origin_height_m = take_double(r, m, "origin_height_m", 0.0);
  if (!(std::abs(out.origin_lat_deg) <= 90.0) || !(std::abs(out.origin_lon_deg) <= 180.0) ||
      !std::isfinite(out.origin_height_m)) {
    bad(r, "origin (" + format_double(out.origin_lat_deg) + ", " + format_double(out.origin_lon_deg) + ", " +
               format_double(out.origin_height_m) + ") is not on the globe");
  }
  out.vehicle = take(m, "vehicle").value_or("");
  out.mission = take(m, "mission").value_or("");
  for (const char* fixed : {"units", "angles", "time", "world_frame", "body_frame"}) take(m, fixed);
  out.extra = std::move(m);
  return out;
}

MetadataMap SensorMounting::to_metadata() const {
  MetadataMap m = extra;
  m["sensor"] = sensor;
  m["frame_id"] = frame_id.empty() ? sensor : frame_id;
  m["parent_frame_id"] = parent_frame_id;
  m["x_m"] = format_double(x_m);
  m["y_m"] = format_double(y_m);
  m["z_m"] = format_double(z_m);
  m["roll_rad"] = format_double(roll_rad);
  m["pitch_rad"] = format_double(pitch_rad);
  m["yaw_rad"] = format_double(yaw_rad);
  return m;
}

SensorMounting SensorMounting::from_metadata(std::string_view record_name, const MetadataMap& entries) {
  MetadataMap m = entries;
  SensorMounting out;
  std::string_view suffix = record_name;
  if (suffix.starts_with(kMountingRecordPrefix)) suffix.remove_prefix(kMountingRecordPrefix.size());
  out.sensor = take(m, "sensor").value_or(std::string(suffix));
  if (out.sensor.empty()) bad(record_name, "no sensor name");
  out.frame_id = take(m, "frame_id").value_or(out.sensor);
  out.parent_frame_id = take(m, "parent_frame_id").value_or("body");
  out.x_m = take_double(record_name, m, "x_m", 0.0);
  out.y_m = take_double(record_name, m, "y_m", 0.0);
  out.z_m = take_double(record_name, m, "z_m", 0.0);
  out.roll_rad = take_double(record_name, m, "roll_rad", 0.0);
  out.pitch_rad = take_double(record_name, m, "pitch_rad", 0.0);
  out.yaw_rad = take_double(record_name, m, "yaw_rad", 0.0);
  for (double v : {out.x_m, out.y_m, out.z_m, out.roll_rad, out.pitch_rad, out.yaw_rad}) {
    if (!std::isfinite(v)) bad(record_name, "lever arm and angles must be finite");
  }
  out.extra = std::move(m);
  return out;
}

MetadataMap Provenance::to_metadata() const {
  MetadataMap m;
  m["tool"] = tool;
  m["version"] = version;
  m["format_version"] = format_version;
  for (size_t i = 0; i < arguments.size(); ++i) m["arg." + std::to_string(i)] = arguments[i];
  for (size_t i = 0; i < inputs.size(); ++i) {
    const std::string p = "input." + std::to_string(i) + ".";
    m[p + "name"] = inputs[i].name;
    m[p + "sha256"] = inputs[i].sha256;
    m[p + "size_bytes"] = std::to_string(inputs[i].size_bytes);
  }
  put_all(m, "option.", options);
  put_all(m, "summary.", summary);
  return m;
}

Provenance Provenance::from_metadata(const MetadataMap& entries) {
  constexpr std::string_view r = "auvkit.provenance";
  Provenance out;
  out.format_version.clear();
  std::map<uint64_t, std::string> args;
  std::map<uint64_t, InputDigest> inputs;
  for (const auto& [key, value] : entries) {
    std::string_view k = key;
    if (k == "tool") {
      out.tool = value;
    } else if (k == "version") {
      out.version = value;
    } else if (k == "format_version") {
      out.format_version = value;
    } else if (k.starts_with("arg.")) {
      args[parse_u64(r, key, k.substr(4))] = value;
    } else if (k.starts_with("input.")) {
      k.remove_prefix(6);
      const auto dot = k.find('.');
      if (dot == std::string_view::npos) bad(r, "key " + key + " is not input.<i>.<field>");
      InputDigest& in = inputs[parse_u64(r, key, k.substr(0, dot))];
      const std::string_view field = k.substr(dot + 1);
      if (field == "name") {
        in.name = value;
      } else if (field == "sha256") {
        in.sha256 = value;
      } else if (field == "size_bytes") {
        in.size_bytes = parse_u64(r, key, value);
      }
    } else if (k.starts_with("option.")) {
      out.options[std::string(k.substr(7))] = value;
    } else if (k.starts_with("summary.")) {
      out.summary[std::string(k.substr(8))] = value;
    }
  }
  // Indexes give the order; gaps (a record edited by hand) are closed.
  for (auto& [i, a] : args) out.arguments.push_back(std::move(a));
  for (auto& [i, in] : inputs) out.inputs.push_back(std::move(in));
  return out;
}

std::optional<size_t> provenance_index(std::string_view record_name) {
  if (!record_name.starts_with(kProvenanceRecordPrefix)) return std::nullopt;
  record_name.remove_prefix(kProvenanceRecordPrefix.size());
  size_t n = 0;
  auto [end, ec] = std::from_chars(record_name.data(), record_name.data() + record_name.size(), n);
  if (ec != std::errc() || end != record_name.data() + record_name.size() || record_name.empty())
    return std::nullopt;
  return n;
}

void FileMetadata::add(const std::string& name, const MetadataMap& entries) {
  if (name == kMissionRecord) {
    mission = MissionMetadata::from_metadata(entries);
  } else if (name.starts_with(kMountingRecordPrefix)) {
    auto m = SensorMounting::from_metadata(name, entries);
    auto same =
        std::find_if(mountings.begin(), mountings.end(), [&](const auto& x) { return x.sensor == m.sensor; });
    if (same != mountings.end()) {
      *same = std::move(m);
    } else {
      mountings.push_back(std::move(m));
    }
  } else if (provenance_index(name)) {
    provenance.push_back(Provenance::from_metadata(entries));
  } else {
    other.emplace_back(name, entries);
  }
}

const SensorMounting* FileMetadata::mounting(std::string_view sensor) const {
  auto it =
      std::find_if(mountings.begin(), mountings.end(), [&](const auto& m) { return m.sensor == sensor; });
  return it == mountings.end() ? nullptr : &*it;
}

void FileMetadata::write(log::McapWriter& writer) const {
  if (mission) writer.write_metadata(kMissionRecord, mission->to_metadata());
  for (const auto& m : mountings) writer.write_metadata(m.record_name(), m.to_metadata());
  for (size_t i = 0; i < provenance.size(); ++i) {
    writer.write_metadata(Provenance::record_name(i), provenance[i].to_metadata());
  }
  for (const auto& [name, entries] : other) writer.write_metadata(name, entries);
}

MetadataMap GridChannelInfo::to_channel_metadata() const {
  MetadataMap m;
  if (!level.empty()) m[std::string(kGridPrefix) + "level"] = level;
  for (const auto& l : layers) {
    const std::string p = std::string(kGridLayerPrefix) + l.field + ".";
    m[p + "unit"] = l.unit;
    if (!l.description.empty()) m[p + "description"] = l.description;
    if (l.nodata) m[p + "nodata"] = format_double(*l.nodata);
  }
  return m;
}

GridChannelInfo GridChannelInfo::from_channel_metadata(const MetadataMap& metadata) {
  GridChannelInfo out;
  std::map<std::string, GridLayer, std::less<>> layers;
  for (const auto& [key, value] : metadata) {
    std::string_view k = key;
    if (k == "auvkit.grid.level") {
      out.level = value;
      continue;
    }
    if (!k.starts_with(kGridLayerPrefix)) continue;
    k.remove_prefix(kGridLayerPrefix.size());
    // The field name may itself contain dots: the attribute is what follows the last one.
    const auto dot = k.rfind('.');
    if (dot == std::string_view::npos) continue;
    const std::string field(k.substr(0, dot));
    const std::string_view attribute = k.substr(dot + 1);
    GridLayer& layer = layers[field];
    layer.field = field;
    if (attribute == "unit") {
      layer.unit = value;
    } else if (attribute == "description") {
      layer.description = value;
    } else if (attribute == "nodata") {
      layer.nodata = parse_double("channel metadata", key, value);
    }
  }
  for (auto& [field, layer] : layers) out.layers.push_back(std::move(layer));
  return out;
}

}  // namespace auvkit::msg
