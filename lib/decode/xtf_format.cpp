// Byte offsets of the XTF records (xtf_format.h), in the order of the specification's structs.
#include "decode/xtf_format.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstring>

namespace auvkit::decode::xtf {
namespace {

template <class T>
T load(std::span<const std::byte> b, size_t offset) {
  assert(offset + sizeof(T) <= b.size());
  std::array<std::byte, sizeof(T)> raw;
  std::memcpy(raw.data(), b.data() + offset, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  T v;
  std::memcpy(&v, raw.data(), sizeof(T));
  return v;
}

template <class T>
void store(std::span<std::byte> b, size_t offset, T v) {
  assert(offset + sizeof(T) <= b.size());
  std::array<std::byte, sizeof(T)> raw;
  std::memcpy(raw.data(), &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  std::memcpy(b.data() + offset, raw.data(), sizeof(T));
}

uint8_t u8(std::span<const std::byte> b, size_t offset) { return static_cast<uint8_t>(b[offset]); }
void put_u8(std::span<std::byte> b, size_t offset, uint8_t v) { b[offset] = static_cast<std::byte>(v); }

// Offset of CHANINFO i in the file header.
size_t chan_info_offset(size_t i) {
  return i < kChanInfoInFirstBlock ? 256 + kChanInfoBytes * i
                                   : kFileHeaderBytes + kChanInfoBytes * (i - kChanInfoInFirstBlock);
}

}  // namespace

uint16_t load_u16(std::span<const std::byte> b, size_t o) { return load<uint16_t>(b, o); }
uint32_t load_u32(std::span<const std::byte> b, size_t o) { return load<uint32_t>(b, o); }
int16_t load_i16(std::span<const std::byte> b, size_t o) { return load<int16_t>(b, o); }
int32_t load_i32(std::span<const std::byte> b, size_t o) { return load<int32_t>(b, o); }
float load_f32(std::span<const std::byte> b, size_t o) { return load<float>(b, o); }
double load_f64(std::span<const std::byte> b, size_t o) { return load<double>(b, o); }
void store_u16(std::span<std::byte> b, size_t o, uint16_t v) { store(b, o, v); }
void store_u32(std::span<std::byte> b, size_t o, uint32_t v) { store(b, o, v); }
void store_i16(std::span<std::byte> b, size_t o, int16_t v) { store(b, o, v); }
void store_f32(std::span<std::byte> b, size_t o, float v) { store(b, o, v); }
void store_f64(std::span<std::byte> b, size_t o, double v) { store(b, o, v); }

std::string load_chars(std::span<const std::byte> b, size_t offset, size_t size) {
  const char* p = reinterpret_cast<const char*>(b.data() + offset);
  return std::string(p, strnlen(p, size));
}

void store_chars(std::span<std::byte> b, size_t offset, size_t size, const std::string& s) {
  // Leave room for a NUL so that C readers see a terminated string.
  const size_t n = std::min(s.size(), size - 1);
  std::memset(b.data() + offset, 0, size);
  std::memcpy(b.data() + offset, s.data(), n);
}

// ------------------------------------------------------------------------------------------ CHANINFO
ChanInfo ChanInfo::decode(std::span<const std::byte> b) {
  ChanInfo c;
  c.type_of_channel = u8(b, 0);
  c.sub_channel_number = u8(b, 1);
  c.correction_flags = load_u16(b, 2);
  c.uni_polar = load_u16(b, 4);
  c.bytes_per_sample = load_u16(b, 6);
  c.samples_per_channel = load_u32(b, 8);
  c.channel_name = load_chars(b, 12, 16);
  c.volt_scale = load_f32(b, 28);
  c.frequency_khz = load_f32(b, 32);
  c.horiz_beam_angle_deg = load_f32(b, 36);
  c.tilt_angle_deg = load_f32(b, 40);
  c.beam_width_deg = load_f32(b, 44);
  c.offset_x_m = load_f32(b, 48);
  c.offset_y_m = load_f32(b, 52);
  c.offset_z_m = load_f32(b, 56);
  c.offset_yaw_deg = load_f32(b, 60);
  c.offset_pitch_deg = load_f32(b, 64);
  c.offset_roll_deg = load_f32(b, 68);
  c.beams_per_array = load_u16(b, 72);
  c.sample_format = u8(b, 74);  // then ReservedArea2[53] to 128
  return c;
}

void ChanInfo::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kChanInfoBytes, std::byte{0});
  put_u8(b, 0, type_of_channel);
  put_u8(b, 1, sub_channel_number);
  store_u16(b, 2, correction_flags);
  store_u16(b, 4, uni_polar);
  store_u16(b, 6, bytes_per_sample);
  store_u32(b, 8, samples_per_channel);
  store_chars(b, 12, 16, channel_name);
  store_f32(b, 28, volt_scale);
  store_f32(b, 32, frequency_khz);
  store_f32(b, 36, horiz_beam_angle_deg);
  store_f32(b, 40, tilt_angle_deg);
  store_f32(b, 44, beam_width_deg);
  store_f32(b, 48, offset_x_m);
  store_f32(b, 52, offset_y_m);
  store_f32(b, 56, offset_z_m);
  store_f32(b, 60, offset_yaw_deg);
  store_f32(b, 64, offset_pitch_deg);
  store_f32(b, 68, offset_roll_deg);
  store_u16(b, 72, beams_per_array);
  put_u8(b, 74, sample_format);
}

SampleFormat ChanInfo::sample_array_format() const {
  const bool is_unsigned = uni_polar != 0;
  switch (bytes_per_sample) {
    case 1:
      return is_unsigned ? SAMPLE_FORMAT_UINT8 : SAMPLE_FORMAT_INT8;
    case 2:
      return is_unsigned ? SAMPLE_FORMAT_UINT16 : SAMPLE_FORMAT_INT16;
    case 4:
      if (sample_format == kSampleFormatIeeeFloat) return SAMPLE_FORMAT_FLOAT32;
      return is_unsigned ? SAMPLE_FORMAT_UINT32 : SAMPLE_FORMAT_INT32;
    default:
      return SAMPLE_FORMAT_UNKNOWN;
  }
}

bool ChanInfo::set_sample_array_format(SampleFormat f) {
  sample_format = kSampleFormatLegacy;
  switch (f) {
    case SAMPLE_FORMAT_UINT8:
    case SAMPLE_FORMAT_INT8:
      bytes_per_sample = 1;
      break;
    case SAMPLE_FORMAT_UINT16:
    case SAMPLE_FORMAT_INT16:
      bytes_per_sample = 2;
      break;
    case SAMPLE_FORMAT_UINT32:
    case SAMPLE_FORMAT_INT32:
      bytes_per_sample = 4;
      break;
    case SAMPLE_FORMAT_FLOAT32:
      bytes_per_sample = 4;
      sample_format = kSampleFormatIeeeFloat;
      break;
    default:
      return false;
  }
  uni_polar = (f == SAMPLE_FORMAT_UINT8 || f == SAMPLE_FORMAT_UINT16 || f == SAMPLE_FORMAT_UINT32) ? 1 : 0;
  return true;
}

// ------------------------------------------------------------------------------------- file header
size_t FileHeader::size_for(size_t channel_count) {
  if (channel_count <= kChanInfoInFirstBlock) return kFileHeaderBytes;
  const size_t extra = channel_count - kChanInfoInFirstBlock;
  return kFileHeaderBytes * (1 + (extra + kChanInfoPerExtraBlock - 1) / kChanInfoPerExtraBlock);
}

FileHeader FileHeader::decode_fixed(std::span<const std::byte> b) {
  FileHeader h;
  h.file_format = u8(b, 0);
  h.system_type = u8(b, 1);
  h.recording_program_name = load_chars(b, 2, 8);
  h.recording_program_version = load_chars(b, 10, 8);
  h.sonar_name = load_chars(b, 18, 16);
  h.sonar_type = load_u16(b, 34);
  h.note_string = load_chars(b, 36, 64);
  h.this_file_name = load_chars(b, 100, 64);
  h.nav_units = load_u16(b, 164);
  h.number_of_sonar_channels = load_u16(b, 166);
  h.number_of_bathymetry_channels = load_u16(b, 168);
  // 170 snippet (u8), 171 forward-look (u8), 172 echo strength (u16), 174 interferometry (u8),
  // 175..177 reserved, 178 ReferencePointHeight (f32), 182 ProjectionType[12], 194 SpheriodType[10]
  h.navigation_latency_ms = load_i32(b, 204);
  // 208..255: OriginY/X, NavOffsetY/X/Z/Yaw, MRUOffsetY/X/Z/Yaw/Pitch/Roll (f32 each)
  return h;
}

void FileHeader::decode_channels(std::span<const std::byte> b) {
  channels.clear();
  for (size_t i = 0; i < channel_count(); ++i)
    channels.push_back(ChanInfo::decode(b.subspan(chan_info_offset(i))));
}

std::vector<std::byte> FileHeader::encode() const {
  std::vector<std::byte> out(size_for(channels.size()), std::byte{0});
  std::span<std::byte> b(out);
  put_u8(b, 0, file_format);
  put_u8(b, 1, system_type);
  store_chars(b, 2, 8, recording_program_name);
  store_chars(b, 10, 8, recording_program_version);
  store_chars(b, 18, 16, sonar_name);
  store_u16(b, 34, sonar_type);
  store_chars(b, 36, 64, note_string);
  store_chars(b, 100, 64, this_file_name);
  store_u16(b, 164, nav_units);
  store_u16(b, 166, static_cast<uint16_t>(channels.size()));
  store_u16(b, 168, 0);
  store(b, 204, navigation_latency_ms);
  for (size_t i = 0; i < channels.size(); ++i) channels[i].encode(b.subspan(chan_info_offset(i)));
  return out;
}

// ---------------------------------------------------------------------------------- packet header
PacketHeader PacketHeader::decode(std::span<const std::byte> b) {
  PacketHeader p;
  p.magic_number = load_u16(b, 0);
  p.header_type = u8(b, 2);
  p.sub_channel_number = u8(b, 3);
  p.num_chans_to_follow = load_u16(b, 4);
  // 6..9: Reserved1[2]
  p.num_bytes_this_record = load_u32(b, 10);
  return p;
}

void PacketHeader::encode(std::span<std::byte> b) const {
  store_u16(b, 0, magic_number);
  put_u8(b, 2, header_type);
  put_u8(b, 3, sub_channel_number);
  store_u16(b, 4, num_chans_to_follow);
  store_u16(b, 6, 0);
  store_u16(b, 8, 0);
  store_u32(b, 10, num_bytes_this_record);
}

// ------------------------------------------------------------------------------------ ping header
PingHeader PingHeader::decode(std::span<const std::byte> b) {
  PingHeader h;
  h.packet = PacketHeader::decode(b);
  h.year = load_u16(b, 14);
  h.month = u8(b, 16);
  h.day = u8(b, 17);
  h.hour = u8(b, 18);
  h.minute = u8(b, 19);
  h.second = u8(b, 20);
  h.hseconds = u8(b, 21);
  h.julian_day = load_u16(b, 22);
  h.current_line_id = load_u16(b, 24);
  h.event_number = load_u16(b, 26);
  h.ping_number = load_u32(b, 28);
  h.sound_velocity = load_f32(b, 32);
  h.ocean_tide = load_f32(b, 36);
  // 40 Reserved2, 44..59 ConductivityFreq, TemperatureFreq, PressureFreq, PressureTemp
  h.conductivity = load_f32(b, 60);
  h.water_temperature_degc = load_f32(b, 64);
  h.pressure_psia = load_f32(b, 68);
  h.computed_sound_velocity = load_f32(b, 72);
  // 76..119: MagX/Y/Z, AuxVal1..6, SpeedLog, Turbidity
  h.ship_speed_kn = load_f32(b, 120);
  h.ship_gyro_deg = load_f32(b, 124);
  h.ship_y = load_f64(b, 128);
  h.ship_x = load_f64(b, 136);
  // 144 ShipAltitude (u16 dm), 146 ShipDepth (u16 dm)
  h.fix_time_hour = u8(b, 148);
  h.fix_time_minute = u8(b, 149);
  h.fix_time_second = u8(b, 150);
  h.fix_time_hsecond = u8(b, 151);
  h.sensor_speed_kn = load_f32(b, 152);
  h.kp = load_f32(b, 156);
  h.sensor_y = load_f64(b, 160);
  h.sensor_x = load_f64(b, 168);
  h.sonar_status = load_u16(b, 176);
  // 178 RangeToFish, 180 BearingToFish, 182 CableOut (u16 each)
  h.layback_m = load_f32(b, 184);
  h.cable_tension = load_f32(b, 188);
  h.sensor_depth_m = load_f32(b, 192);
  h.sensor_primary_altitude_m = load_f32(b, 196);
  h.sensor_aux_altitude_m = load_f32(b, 200);
  h.sensor_pitch_deg = load_f32(b, 204);
  h.sensor_roll_deg = load_f32(b, 208);
  h.sensor_heading_deg = load_f32(b, 212);
  h.heave_m = load_f32(b, 216);
  h.yaw_deg = load_f32(b, 220);
  h.attitude_time_tag_ms = load_u32(b, 224);
  h.dot = load_f32(b, 228);
  h.nav_fix_milliseconds = load_u32(b, 232);
  // 236..239 ComputerClock h/m/s/hs, 240 FishPositionDeltaX, 242 ...DeltaY (i16), 244 ErrorCode,
  // 245 OptionalOffset (u32), 249 CableOutHundredths, 250..255 reserved
  return h;
}

void PingHeader::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kPingHeaderBytes, std::byte{0});
  packet.encode(b);
  store_u16(b, 14, year);
  put_u8(b, 16, month);
  put_u8(b, 17, day);
  put_u8(b, 18, hour);
  put_u8(b, 19, minute);
  put_u8(b, 20, second);
  put_u8(b, 21, hseconds);
  store_u16(b, 22, julian_day);
  store_u16(b, 24, current_line_id);
  store_u16(b, 26, event_number);
  store_u32(b, 28, ping_number);
  store_f32(b, 32, sound_velocity);
  store_f32(b, 36, ocean_tide);
  store_f32(b, 60, conductivity);
  store_f32(b, 64, water_temperature_degc);
  store_f32(b, 68, pressure_psia);
  store_f32(b, 72, computed_sound_velocity);
  store_f32(b, 120, ship_speed_kn);
  store_f32(b, 124, ship_gyro_deg);
  store_f64(b, 128, ship_y);
  store_f64(b, 136, ship_x);
  put_u8(b, 148, fix_time_hour);
  put_u8(b, 149, fix_time_minute);
  put_u8(b, 150, fix_time_second);
  put_u8(b, 151, fix_time_hsecond);
  store_f32(b, 152, sensor_speed_kn);
  store_f32(b, 156, kp);
  store_f64(b, 160, sensor_y);
  store_f64(b, 168, sensor_x);
  store_u16(b, 176, sonar_status);
  store_f32(b, 184, layback_m);
  store_f32(b, 188, cable_tension);
  store_f32(b, 192, sensor_depth_m);
  store_f32(b, 196, sensor_primary_altitude_m);
  store_f32(b, 200, sensor_aux_altitude_m);
  store_f32(b, 204, sensor_pitch_deg);
  store_f32(b, 208, sensor_roll_deg);
  store_f32(b, 212, sensor_heading_deg);
  store_f32(b, 216, heave_m);
  store_f32(b, 220, yaw_deg);
  store_u32(b, 224, attitude_time_tag_ms);
  store_f32(b, 228, dot);
  store_u32(b, 232, nav_fix_milliseconds);
}

// ---------------------------------------------------------------------------- ping channel header
PingChanHeader PingChanHeader::decode(std::span<const std::byte> b) {
  PingChanHeader c;
  c.channel_number = load_u16(b, 0);
  c.downsample_method = load_u16(b, 2);
  c.slant_range_m = load_f32(b, 4);
  c.ground_range_m = load_f32(b, 8);
  c.time_delay_s = load_f32(b, 12);
  c.time_duration_s = load_f32(b, 16);
  c.seconds_per_ping = load_f32(b, 20);
  c.processing_flags = load_u16(b, 24);
  c.frequency_khz = load_u16(b, 26);
  c.initial_gain_code = load_u16(b, 28);
  c.gain_code = load_u16(b, 30);
  c.band_width = load_u16(b, 32);
  // 34 ContactNumber (u32), 38 ContactClassification (u16), 40 ContactSubNumber, 41 ContactType
  c.num_samples = load_u32(b, 42);
  c.millivolt_scale = load_u16(b, 46);
  // 48 ContactTimeOffTrack (f32), 52 ContactCloseNumber, 53 Reserved2
  c.fixed_vsop = load_f32(b, 54);
  c.weight = load_i16(b, 58);
  // 60..63 ReservedSpace
  return c;
}

void PingChanHeader::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kPingChanHeaderBytes, std::byte{0});
  store_u16(b, 0, channel_number);
  store_u16(b, 2, downsample_method);
  store_f32(b, 4, slant_range_m);
  store_f32(b, 8, ground_range_m);
  store_f32(b, 12, time_delay_s);
  store_f32(b, 16, time_duration_s);
  store_f32(b, 20, seconds_per_ping);
  store_u16(b, 24, processing_flags);
  store_u16(b, 26, frequency_khz);
  store_u16(b, 28, initial_gain_code);
  store_u16(b, 30, gain_code);
  store_u16(b, 32, band_width);
  store_u32(b, 42, num_samples);
  store_u16(b, 46, millivolt_scale);
  store_f32(b, 54, fixed_vsop);
  store_i16(b, 58, weight);
}

// ---------------------------------------------------------------------------------------- attitude
AttitudeData AttitudeData::decode(std::span<const std::byte> b) {
  AttitudeData a;
  a.packet = PacketHeader::decode(b);
  // 14..21 Reserved2[2]
  a.epoch_microseconds = load_u32(b, 22);
  a.source_epoch = load_u32(b, 26);
  a.pitch_deg = load_f32(b, 30);
  a.roll_deg = load_f32(b, 34);
  a.heave_m = load_f32(b, 38);
  a.yaw_deg = load_f32(b, 42);
  a.time_tag_ms = load_u32(b, 46);
  a.heading_deg = load_f32(b, 50);
  a.year = load_u16(b, 54);
  a.month = u8(b, 56);
  a.day = u8(b, 57);
  a.hour = u8(b, 58);
  a.minutes = u8(b, 59);
  a.seconds = u8(b, 60);
  a.milliseconds = load_u16(b, 61);
  // 63 Reserved3
  return a;
}

void AttitudeData::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kAttitudeBytes, std::byte{0});
  packet.encode(b);
  store_u32(b, 22, epoch_microseconds);
  store_u32(b, 26, source_epoch);
  store_f32(b, 30, pitch_deg);
  store_f32(b, 34, roll_deg);
  store_f32(b, 38, heave_m);
  store_f32(b, 42, yaw_deg);
  store_u32(b, 46, time_tag_ms);
  store_f32(b, 50, heading_deg);
  store_u16(b, 54, year);
  put_u8(b, 56, month);
  put_u8(b, 57, day);
  put_u8(b, 58, hour);
  put_u8(b, 59, minutes);
  put_u8(b, 60, seconds);
  store_u16(b, 61, milliseconds);
}

// -------------------------------------------------------------------------------------- navigation
Navigation Navigation::decode(std::span<const std::byte> b) {
  Navigation n;
  n.packet = PacketHeader::decode(b);
  n.year = load_u16(b, 14);
  n.month = u8(b, 16);
  n.day = u8(b, 17);
  n.hour = u8(b, 18);
  n.minute = u8(b, 19);
  n.second = u8(b, 20);
  n.microseconds = load_u32(b, 21);
  n.source_epoch = load_u32(b, 25);
  n.time_tag_ms = load_u32(b, 29);
  n.raw_y = load_f64(b, 33);
  n.raw_x = load_f64(b, 41);
  n.raw_altitude_m = load_f64(b, 49);
  n.time_flag = u8(b, 57);
  // 58..63 Reserved1
  return n;
}

void Navigation::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kNavigationBytes, std::byte{0});
  packet.encode(b);
  store_u16(b, 14, year);
  put_u8(b, 16, month);
  put_u8(b, 17, day);
  put_u8(b, 18, hour);
  put_u8(b, 19, minute);
  put_u8(b, 20, second);
  store_u32(b, 21, microseconds);
  store_u32(b, 25, source_epoch);
  store_u32(b, 29, time_tag_ms);
  store_f64(b, 33, raw_y);
  store_f64(b, 41, raw_x);
  store_f64(b, 49, raw_altitude_m);
  put_u8(b, 57, time_flag);
}

PosRawNavigation PosRawNavigation::decode(std::span<const std::byte> b) {
  PosRawNavigation n;
  n.packet = PacketHeader::decode(b);
  n.year = load_u16(b, 14);
  n.month = u8(b, 16);
  n.day = u8(b, 17);
  n.hour = u8(b, 18);
  n.minutes = u8(b, 19);
  n.seconds = u8(b, 20);
  n.tenth_milliseconds = load_u16(b, 21);
  n.raw_y = load_f64(b, 23);
  n.raw_x = load_f64(b, 31);
  n.raw_altitude_m = load_f64(b, 39);
  n.pitch_deg = load_f32(b, 47);
  n.roll_deg = load_f32(b, 51);
  n.heave_m = load_f32(b, 55);
  n.heading_deg = load_f32(b, 59);
  // 63 Reserved2
  return n;
}

void PosRawNavigation::encode(std::span<std::byte> b) const {
  std::fill(b.begin(), b.begin() + kNavigationBytes, std::byte{0});
  packet.encode(b);
  store_u16(b, 14, year);
  put_u8(b, 16, month);
  put_u8(b, 17, day);
  put_u8(b, 18, hour);
  put_u8(b, 19, minutes);
  put_u8(b, 20, seconds);
  store_u16(b, 21, tenth_milliseconds);
  store_f64(b, 23, raw_y);
  store_f64(b, 31, raw_x);
  store_f64(b, 39, raw_altitude_m);
  store_f32(b, 47, pitch_deg);
  store_f32(b, 51, roll_deg);
  store_f32(b, 55, heave_m);
  store_f32(b, 59, heading_deg);
}

}  // namespace auvkit::decode::xtf
