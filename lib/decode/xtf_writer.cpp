#include "decode/xtf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "decode/xtf_format.h"

namespace auvkit::decode {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kKnotMps = 1852.0 / 3600.0;
constexpr size_t kMaxChannels = 512;

[[noreturn]] void fail(const std::string& what) { throw core::UsageError("xtf writer: " + what); }

uint8_t channel_type(SidescanChannel::Side side) {
  switch (side) {
    case SidescanChannel::SIDE_PORT:
      return xtf::kPort;
    case SidescanChannel::SIDE_STARBOARD:
      return xtf::kStarboard;
    case SidescanChannel::SIDE_SUB_BOTTOM:
      return xtf::kSubBottom;
    default:
      fail("a channel's side must be port, starboard or sub-bottom");
  }
}

size_t bytes_of(SampleFormat f) {
  xtf::ChanInfo c;
  return c.set_sample_array_format(f) ? c.bytes_per_sample : 0;
}

// Civil UTC date of a day count since 1970-01-01 (the proleptic Gregorian calendar, in 400-year eras of
// 146097 days that start on March 1st so that the leap day ends the year).
void civil_from_days(int64_t days, int& year, int& month, int& day) {
  days += 719468;  // days from 0000-03-01 to 1970-01-01
  const int64_t era = (days >= 0 ? days : days - 146096) / 146097;
  const int64_t doe = days - era * 146097;                                    // day of era, [0, 146096]
  const int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;  // year of era, [0, 399]
  const int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);                // day of March-year
  const int64_t mp = (5 * doy + 2) / 153;                                     // March = 0
  day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  year = static_cast<int>(yoe + era * 400 + (month <= 2 ? 1 : 0));
}

bool is_leap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

int day_of_year0(int year, int month, int day) {
  static constexpr int kBefore[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
  return kBefore[month - 1] + day - 1 + (month > 2 && is_leap(year) ? 1 : 0);
}

float to_f32(double v, const char* what) {
  if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max())
    fail(std::string(what) + " is not finite");
  return static_cast<float>(v);
}

}  // namespace

XtfFileSetup xtf_setup_for(const SidescanPing& ping, std::string sonar_name) {
  XtfFileSetup s;
  s.sonar_name = sonar_name.empty() ? ping.sensor() : std::move(sonar_name);
  for (const auto& ch : ping.channels()) {
    XtfChannelSetup c;
    c.side = ch.side();
    c.name = ch.side() == SidescanChannel::SIDE_PORT        ? "PORT"
             : ch.side() == SidescanChannel::SIDE_STARBOARD ? "STARBOARD"
                                                            : "SUBBOTTOM";
    c.sample_format = ch.samples().format();
    c.frequency_hz = ch.frequency_hz();
    c.beam_width_horizontal_rad = ch.beam_width_horizontal_rad();
    c.beam_width_vertical_rad = ch.beam_width_vertical_rad();
    c.depression_angle_rad = ch.depression_angle_rad();
    s.channels.push_back(c);
  }
  return s;
}

XtfWriter::XtfWriter(core::ByteSink& sink, XtfFileSetup setup) : sink_(sink), setup_(std::move(setup)) {
  if (setup_.channels.empty()) fail("the setup has no channel");
  if (setup_.channels.size() > kMaxChannels)
    fail(std::to_string(setup_.channels.size()) + " channels, at most 512");
  xtf::FileHeader h;
  h.recording_program_name = setup_.recording_program_name;
  h.recording_program_version = setup_.recording_program_version;
  h.sonar_name = setup_.sonar_name;
  h.sonar_type = setup_.sonar_type;
  h.note_string = setup_.note;
  h.this_file_name = setup_.file_name;
  h.nav_units = xtf::kNavDegrees;
  for (size_t i = 0; i < setup_.channels.size(); ++i) {
    const auto& c = setup_.channels[i];
    xtf::ChanInfo info;
    info.type_of_channel = channel_type(c.side);
    info.sub_channel_number = static_cast<uint8_t>(i);
    if (!info.set_sample_array_format(c.sample_format))
      fail("channel " + std::to_string(i) + ": sample format " + SampleFormat_Name(c.sample_format) +
           " has no XTF equivalent");
    info.channel_name = c.name;
    info.frequency_khz = to_f32(c.frequency_hz / 1e3, "frequency_hz");
    info.horiz_beam_angle_deg = to_f32(c.beam_width_horizontal_rad * kRadToDeg, "beam_width_horizontal_rad");
    info.beam_width_deg = to_f32(c.beam_width_vertical_rad * kRadToDeg, "beam_width_vertical_rad");
    info.tilt_angle_deg = to_f32(c.depression_angle_rad * kRadToDeg, "depression_angle_rad");
    h.channels.push_back(info);
  }
  sink_.write(h.encode());
}

void XtfWriter::write_ping(const SidescanPing& ping, const XtfNavigation& nav) {
  const std::string which = "ping " + std::to_string(ping.ping_number());
  if (static_cast<size_t>(ping.channels_size()) != setup_.channels.size()) {
    fail(which + " has " + std::to_string(ping.channels_size()) + " channels, the file header " +
         std::to_string(setup_.channels.size()));
  }
  const double c = ping.sound_speed_mps();
  if (!(c > 0) || !std::isfinite(c)) fail(which + ": sound_speed_mps must be positive");
  if (ping.ping_number() > std::numeric_limits<uint32_t>::max()) fail(which + ": ping number past 2^32 - 1");

  // Time to the nearest hundredth of a second.
  const uint64_t cs = (ping.stamp_ns() + 5'000'000) / 10'000'000;
  const uint64_t secs = cs / 100;
  int year, month, day;
  civil_from_days(static_cast<int64_t>(secs / 86400), year, month, day);
  if (year > 2105) fail(which + ": time past 2105");
  const uint64_t sod = secs % 86400;

  size_t total = xtf::kPingHeaderBytes;
  for (int k = 0; k < ping.channels_size(); ++k) {
    const auto& ch = ping.channels(k);
    const auto& want = setup_.channels[static_cast<size_t>(k)];
    if (ch.samples().format() != want.sample_format) {
      fail(which + " channel " + std::to_string(k) + ": sample format " +
           SampleFormat_Name(ch.samples().format()) + ", the file header says " +
           SampleFormat_Name(want.sample_format));
    }
    const size_t bytes = ch.samples().data().size();
    if (bytes % bytes_of(want.sample_format) != 0)
      fail(which + " channel " + std::to_string(k) + ": " + std::to_string(bytes) +
           " bytes are not whole samples");
    total += xtf::kPingChanHeaderBytes + bytes;
  }
  const size_t padded = (total + xtf::kPacketAlignment - 1) / xtf::kPacketAlignment * xtf::kPacketAlignment;
  if (padded > std::numeric_limits<uint32_t>::max()) fail(which + ": packet larger than 4 GiB");
  packet_.assign(padded, std::byte{0});
  std::span<std::byte> b(packet_);

  const double altitude_m =
      nav.altitude_m ? *nav.altitude_m : (ping.has_altitude_m() ? ping.altitude_m() : 0.0);
  double heading_deg = std::fmod(nav.heading_rad * kRadToDeg, 360.0);
  if (heading_deg < 0) heading_deg += 360.0;

  xtf::PingHeader h;
  h.packet.header_type = xtf::kHeaderSonar;
  h.packet.num_chans_to_follow = static_cast<uint16_t>(ping.channels_size());
  h.packet.num_bytes_this_record = static_cast<uint32_t>(padded);
  h.year = static_cast<uint16_t>(year);
  h.month = static_cast<uint8_t>(month);
  h.day = static_cast<uint8_t>(day);
  h.hour = static_cast<uint8_t>(sod / 3600);
  h.minute = static_cast<uint8_t>(sod / 60 % 60);
  h.second = static_cast<uint8_t>(sod % 60);
  h.hseconds = static_cast<uint8_t>(cs % 100);
  h.julian_day = static_cast<uint16_t>(day_of_year0(year, month, day));
  h.ping_number = static_cast<uint32_t>(ping.ping_number());
  h.sound_velocity = to_f32(c / 2.0, "sound_speed_mps");  // "round trip": half the speed
  h.computed_sound_velocity = to_f32(c, "sound_speed_mps");
  h.ship_speed_kn = h.sensor_speed_kn = to_f32(nav.speed_mps / kKnotMps, "speed_mps");
  h.ship_gyro_deg = h.sensor_heading_deg = static_cast<float>(heading_deg);
  if (!std::isfinite(nav.latitude_deg) || std::abs(nav.latitude_deg) > 90 ||
      !std::isfinite(nav.longitude_deg) || std::abs(nav.longitude_deg) > 360) {
    fail(which + ": latitude or longitude out of range");
  }
  h.ship_y = h.sensor_y = nav.latitude_deg;
  h.ship_x = h.sensor_x = nav.longitude_deg;
  h.fix_time_hour = h.hour;
  h.fix_time_minute = h.minute;
  h.fix_time_second = h.second;
  h.fix_time_hsecond = h.hseconds;
  h.sensor_depth_m = to_f32(nav.depth_m, "depth_m");
  h.sensor_primary_altitude_m = to_f32(altitude_m, "altitude_m");
  h.sensor_roll_deg = to_f32(nav.roll_rad * kRadToDeg, "roll_rad");
  h.sensor_pitch_deg = to_f32(nav.pitch_rad * kRadToDeg, "pitch_rad");
  h.heave_m = to_f32(-nav.heave_m, "heave_m");  // XTF: positive up
  h.encode(b);

  const float seconds_per_ping =
      previous_stamp_ns_ && ping.stamp_ns() > *previous_stamp_ns_
          ? static_cast<float>(static_cast<double>(ping.stamp_ns() - *previous_stamp_ns_) * 1e-9)
          : 0.0f;
  size_t pos = xtf::kPingHeaderBytes;
  for (int k = 0; k < ping.channels_size(); ++k) {
    const auto& ch = ping.channels(k);
    const std::string& data = ch.samples().data();
    const size_t n = data.size() / bytes_of(ch.samples().format());
    if (n > std::numeric_limits<uint32_t>::max()) fail(which + ": too many samples");
    const double fs = ch.sample_rate_hz();
    // The data's slant range: the given one, else N samples at fs from the start range.
    double range_m = ch.slant_range_m();
    if (!(range_m > 0) && fs > 0) range_m = ch.start_range_m() + static_cast<double>(n) * c / (2.0 * fs);
    xtf::PingChanHeader hc;
    hc.channel_number = static_cast<uint16_t>(k);
    hc.slant_range_m = to_f32(range_m, "slant_range_m");
    hc.ground_range_m = altitude_m > 0 && altitude_m < range_m
                            ? static_cast<float>(std::sqrt(range_m * range_m - altitude_m * altitude_m))
                            : 0.0f;
    hc.time_delay_s = to_f32(2.0 * ch.start_range_m() / c, "start_range_m");
    hc.time_duration_s = fs > 0 ? static_cast<float>(static_cast<double>(n) / fs)
                                : static_cast<float>(2.0 * (range_m - ch.start_range_m()) / c);
    hc.seconds_per_ping = seconds_per_ping;
    hc.frequency_khz = static_cast<uint16_t>(std::clamp(std::lround(ch.frequency_hz() / 1e3), 0L, 65535L));
    hc.num_samples = static_cast<uint32_t>(n);
    hc.encode(b.subspan(pos));
    pos += xtf::kPingChanHeaderBytes;
    std::memcpy(b.data() + pos, data.data(), data.size());
    pos += data.size();
  }
  sink_.write(packet_.data(), packet_.size());
  previous_stamp_ns_ = ping.stamp_ns();
  ++pings_;
}

}  // namespace auvkit::decode
