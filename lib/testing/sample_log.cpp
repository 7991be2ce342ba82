#include "testing/sample_log.h"

#include <cmath>
#include <random>
#include <vector>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "msg/samples.h"

namespace auvkit::testing {

SampleLogCounts write_sample_log(core::ByteSink& sink, const SampleLogOptions& o) {
  log::McapWriter mcap(sink, o.writer);
  msg::ProtoWriter out(mcap);
  msg::MissionMetadata mission;
  mission.origin_lat_deg = 48.4788570;
  mission.origin_lon_deg = -68.5146747;
  mission.origin_height_m = 20.9;
  mission.vehicle = "sample-auv";
  mission.mission = "sample lawnmower";
  mcap.write_metadata(msg::kMissionRecord, mission.to_metadata());
  msg::SensorMounting sss;
  sss.sensor = "port_stbd";
  sss.x_m = 0.4;
  sss.z_m = 0.1;
  mcap.write_metadata(sss.record_name(), sss.to_metadata());

  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(1e-9, 1.0);
  SampleLogCounts counts;
  const uint64_t end_ns = o.start_ns + static_cast<uint64_t>(o.duration_s * 1e9);
  const uint64_t ping_dt = static_cast<uint64_t>(1e9 / o.ping_rate_hz);
  const uint64_t depth_dt = static_cast<uint64_t>(1e9 / o.depth_rate_hz);
  const uint64_t fix_dt = static_cast<uint64_t>(1e9 / o.fix_rate_hz);
  uint64_t next_ping = o.start_ns, next_depth = o.start_ns, next_fix = o.start_ns;

  auvkit::SidescanPing ping;
  ping.set_sensor("port_stbd");
  ping.set_frame_id("port_stbd");
  ping.set_sound_speed_mps(1500.0);
  for (int side = 0; side < 2; ++side) {
    auto* ch = ping.add_channels();
    ch->set_side(side == 0 ? auvkit::SidescanChannel::SIDE_PORT : auvkit::SidescanChannel::SIDE_STARBOARD);
    ch->set_channel_index(static_cast<uint32_t>(side));
    ch->set_frequency_hz(600e3);
    ch->set_slant_range_m(50.0);
    ch->set_sample_rate_hz(o.samples_per_channel * 1500.0 / (2 * 50.0));
  }
  std::vector<uint16_t> samples(o.samples_per_channel);
  auvkit::Depth depth;
  depth.set_sensor("paro");
  auvkit::PositionFix fix;
  fix.set_sensor("gnss");
  fix.set_source(auvkit::PositionFix::SOURCE_GNSS);
  fix.set_fix_type(auvkit::PositionFix::FIX_DGNSS);

  for (;;) {
    uint64_t t = std::min({next_ping, next_depth, next_fix});
    if (t >= end_ns) break;
    const double secs = static_cast<double>(t - o.start_ns) * 1e-9;
    const double altitude = 10.0 + 2.0 * std::sin(secs / 20.0);
    if (t == next_ping) {
      ping.set_stamp_ns(t);
      ping.set_ping_number(counts.pings);
      ping.set_altitude_m(altitude);
      for (int side = 0; side < 2; ++side) {
        const double range_per_sample = 50.0 / o.samples_per_channel;
        for (uint32_t i = 0; i < o.samples_per_channel; ++i) {
          const double r = (i + 0.5) * range_per_sample;
          // Water column before the first bottom return, then a seabed return falling off with range;
          // speckle is Rayleigh-distributed amplitude. 12 bits used of 16, as most side-scans deliver.
          const double mean = r < altitude ? 40.0 : 2500.0 * std::exp(-(r - altitude) / 30.0) + 200.0;
          const double amp = mean * std::sqrt(-2.0 * std::log(unit(rng))) / 1.2533;
          samples[i] = static_cast<uint16_t>(std::min(4095.0, amp));
        }
        msg::set_samples<uint16_t>(*ping.mutable_channels(side)->mutable_samples(), samples);
      }
      out.write("/sonar/sss/port_stbd", t, ping);
      ++counts.pings;
      next_ping += ping_dt;
    }
    if (t == next_depth) {
      depth.set_stamp_ns(t);
      depth.set_depth_m(30.0 - altitude + 0.01 * std::sqrt(-2.0 * std::log(unit(rng))));
      depth.set_depth_stddev_m(0.02);
      out.write("/nav/depth", t, depth);
      ++counts.depths;
      next_depth += depth_dt;
    }
    if (t == next_fix) {
      fix.set_stamp_ns(t);
      fix.set_latitude_deg(48.4788570 + secs * 1.5 / 111111.0);
      fix.set_longitude_deg(-68.5146747);
      out.write("/nav/fix", t, fix);
      ++counts.fixes;
      next_fix += fix_dt;
    }
  }
  mcap.close();
  return counts;
}

}  // namespace auvkit::testing
