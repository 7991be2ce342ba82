// The .auv file's own MCAP metadata records: the mission (origin, vehicle, format version), one
// mounting per sensor, and the provenance of every tool that wrote to the file. Values are text; numbers
// use the shortest form that reads back to the same double. docs/format.md lists every key.
//
//   "auvkit.mission"             MissionMetadata
//   "auvkit.mounting.<sensor>"   SensorMounting
//   "auvkit.provenance.<n>"      Provenance, n = 0, 1, ... in the order the tools ran
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "log/writer.h"

namespace auvkit::msg {

using MetadataMap = std::map<std::string, std::string>;

// The format version this build writes. Within a major version schemas and records only gain fields;
// a reader refuses files of a newer major version.
inline constexpr std::string_view kFormatVersion = "1.0";
inline constexpr int kFormatMajorVersion = 1;

inline constexpr std::string_view kMissionRecord = "auvkit.mission";
inline constexpr std::string_view kMountingRecordPrefix = "auvkit.mounting.";
inline constexpr std::string_view kProvenanceRecordPrefix = "auvkit.provenance.";

// Where the world frame is and what the file is. The world frame is the local NED tangent plane at the
// origin; conventions the file follows (SI units, ns since the Unix epoch UTC, NED world, FRD body) are
// written with it as fixed keys, so a reader of any language finds them in the file itself.
struct MissionMetadata {
  double origin_lat_deg = 0.0;
  double origin_lon_deg = 0.0;
  // Above the WGS84 ellipsoid.
  double origin_height_m = 0.0;
  std::string vehicle;
  std::string mission;
  std::string format_version{kFormatVersion};
  // Keys of no field above, kept through a round trip.
  MetadataMap extra;

  MetadataMap to_metadata() const;
  // Throws core::InputError naming the record and key: a missing or unreadable origin, an origin off the
  // globe, or a format of a newer major version than kFormatMajorVersion.
  static MissionMetadata from_metadata(const MetadataMap& entries);
  bool operator==(const MissionMetadata&) const = default;
};

// A sensor's mounting on the vehicle body (forward-starboard-down):
//   p_body = R_body_sensor * p_sensor + (x_m, y_m, z_m),  R_body_sensor = Rz(yaw) * Ry(pitch) * Rx(roll)
struct SensorMounting {
  // The sensor name of its messages and topics; the record is "auvkit.mounting.<sensor>".
  std::string sensor;
  // The frame_id its messages use; empty = the sensor name.
  std::string frame_id;
  std::string parent_frame_id = "body";
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  // Sensor-specific keys ("model", "serial", "layback_m"), kept through a round trip.
  MetadataMap extra;

  std::string record_name() const { return std::string(kMountingRecordPrefix) + sensor; }
  MetadataMap to_metadata() const;
  // `record_name` gives the sensor when the entries lack it. Throws core::InputError for unreadable numbers.
  static SensorMounting from_metadata(std::string_view record_name, const MetadataMap& entries);
  bool operator==(const SensorMounting&) const = default;
};

struct InputDigest {
  // The input as named on the command line ("-" for standard input).
  std::string name;
  // Lower-case hex SHA-256 of the bytes read.
  std::string sha256;
  uint64_t size_bytes = 0;
  bool operator==(const InputDigest&) const = default;
};

// What one tool run did to the file. Keys: tool, version, format_version, arg.<i>, input.<i>.name,
// input.<i>.sha256, input.<i>.size_bytes, option.<name>, summary.<name>.
struct Provenance {
  std::string tool;
  std::string version;
  // The command line after the program name.
  std::vector<std::string> arguments;
  std::vector<InputDigest> inputs;
  // Every option's effective value (defaults, config file and --set alike).
  MetadataMap options;
  // The run's summary figures: records decoded and skipped, messages written, ...
  MetadataMap summary;
  std::string format_version{kFormatVersion};

  static std::string record_name(size_t index) {
    return std::string(kProvenanceRecordPrefix) + std::to_string(index);
  }
  MetadataMap to_metadata() const;
  // Throws core::InputError for unreadable indexes or sizes.
  static Provenance from_metadata(const MetadataMap& entries);
  bool operator==(const Provenance&) const = default;
};

// The index n of "auvkit.provenance.<n>", or nullopt for other names.
std::optional<size_t> provenance_index(std::string_view record_name);

// All metadata records of a file, as a tool carries them from its inputs to its output: add() every
// input record, append this run's Provenance, write() to the output.
struct FileMetadata {
  std::optional<MissionMetadata> mission;
  // One per sensor; a later record for the same sensor replaces an earlier one.
  std::vector<SensorMounting> mountings;
  // In the order the tools ran.
  std::vector<Provenance> provenance;
  // Records of other names, passed through unchanged.
  std::vector<std::pair<std::string, MetadataMap>> other;

  // Throws core::InputError for a malformed auvkit record.
  void add(const std::string& name, const MetadataMap& entries);
  const SensorMounting* mounting(std::string_view sensor) const;
  // Mission, mountings, provenance renumbered 0..n-1, then the other records.
  void write(log::McapWriter& writer) const;
};

// Channel metadata of a map grid (foxglove.Grid on /map/<name>): what its packed fields mean. Keys:
// auvkit.grid.level, auvkit.grid.layer.<field>.unit, .nodata, .description.
struct GridLayer {
  std::string field;
  std::string unit;
  std::string description;
  std::optional<double> nodata;
  bool operator==(const GridLayer&) const = default;
};

struct GridChannelInfo {
  // The MAUV resolution level: "mission", "vehicle", "emove", or empty.
  std::string level;
  // Sorted by field name after a round trip.
  std::vector<GridLayer> layers;

  MetadataMap to_channel_metadata() const;
  static GridChannelInfo from_channel_metadata(const MetadataMap& metadata);
  bool operator==(const GridChannelInfo&) const = default;
};

}  // namespace auvkit::msg
