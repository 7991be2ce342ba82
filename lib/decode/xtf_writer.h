// Writes side-scan pings as a Triton XTF file (layouts in decode/xtf_format.h), readable by the `xtf`
// decoder and by other XTF readers (SonarWiz, SeaView, MB-System, pyxtf).
//
//   auto setup = decode::xtf_setup_for(first_ping, "auv-sim");   // channels from the first ping
//   decode::XtfWriter xtf(sink, setup);                           // writes the 1024-byte file header
//   xtf.write_ping(ping, nav);                                    // one sonar packet per ping
//   sink.commit();
//
// What is written, per ping (XTFPINGHEADER): the time (UTC, to the hundredth of a second: XTF's
// resolution), PingNumber, SoundVelocity = c / 2 (the specification's "round trip" convention, which the
// decoder reads back as c) and ComputedSoundVelocity = c, sensor and ship position (latitude, longitude;
// NavUnits = 3), SensorDepth, SensorPrimaryAltitude, SensorRoll/Pitch/Heading (degrees, heading in
// [0, 360)), Heave (positive up), SensorSpeed and ShipSpeed (knots), ShipGyro = heading. Per channel
// (XTFPINGCHANHEADER): ChannelNumber = the channel's position in the setup, SlantRange, GroundRange,
// TimeDelay = 2 start_range / c, TimeDuration = N / sample_rate, SecondsPerPing (since the previous ping),
// Frequency (kHz), NumSamples, then the samples' bytes as they are. Packets are zero-padded to a multiple
// of 64 bytes, as Isis writes them.
//
// Errors: a setup XTF cannot hold, or a ping that does not match the setup, throws core::UsageError
// ("xtf writer: ..."); sink failures propagate as core::OutputError.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "auvkit/sonar.pb.h"
#include "core/io.h"

namespace auvkit::decode {

// One channel of the file header (CHANINFO).
struct XtfChannelSetup {
  // PORT, STARBOARD or SUB_BOTTOM (XTF has no "unknown" side).
  SidescanChannel::Side side = SidescanChannel::SIDE_PORT;
  std::string name;  // ChannelName, at most 15 characters are kept
  // UINT8, INT8, UINT16, INT16, UINT32, INT32 or FLOAT32; every ping's samples must have it.
  SampleFormat sample_format = SAMPLE_FORMAT_UINT16;
  double frequency_hz = 0;
  double beam_width_horizontal_rad = 0;
  double beam_width_vertical_rad = 0;
  double depression_angle_rad = 0;  // TiltAngle
};

// The file header.
struct XtfFileSetup {
  std::string recording_program_name = "auvkit";  // at most 7 characters are kept
  std::string recording_program_version;          // at most 7
  std::string sonar_name;                         // at most 15
  uint16_t sonar_type = 0;                        // 0 = none/generic
  std::string note;                               // at most 63
  std::string file_name;                          // ThisFileName, at most 63
  std::vector<XtfChannelSetup> channels;          // 1 to 512 sonar channels, in ping order
};

// The channels of `ping` (side, sample format, frequency, beam geometry), for its whole file.
XtfFileSetup xtf_setup_for(const SidescanPing& ping, std::string sonar_name = {});

// Where the sonar was at the ping: geodetic position, depth, attitude. From a world-frame pose T_world_body
// (NED at a geo::LocalFrame origin): latitude/longitude = frame.to_geodetic(p_world_sonar), depth = the
// sonar's z below the surface, roll/pitch/heading = geo::to_roll_pitch_yaw(R_world_body) (ZYX).
struct XtfNavigation {
  double latitude_deg = 0;
  double longitude_deg = 0;
  double depth_m = 0;                // below the sea surface, positive down
  std::optional<double> altitude_m;  // above the seabed; absent: the ping's own altitude_m, else 0
  double roll_rad = 0;               // starboard down positive
  double pitch_rad = 0;              // nose up positive
  double heading_rad = 0;            // clockwise from north
  double heave_m = 0;                // positive down (auvkit); written positive up, as XTF stores it
  double speed_mps = 0;              // speed over ground
};

class XtfWriter {
 public:
  // Writes the file header to `sink` (which must outlive the writer). Throws UsageError for an empty
  // channel list, more than 512 channels, a side of SIDE_UNKNOWN or a sample format XTF cannot hold.
  XtfWriter(core::ByteSink& sink, XtfFileSetup setup);

  // Writes one sonar packet. Throws UsageError when the ping's channel count or a channel's sample
  // format differs from the setup, its sample bytes are not whole samples, its sound speed is not
  // positive, its time lies before 1970 or past 2105, or a value does not fit its XTF field.
  void write_ping(const SidescanPing& ping, const XtfNavigation& nav);

  uint64_t pings_written() const { return pings_; }
  const XtfFileSetup& setup() const { return setup_; }

 private:
  core::ByteSink& sink_;
  XtfFileSetup setup_;
  std::vector<std::byte> packet_;
  uint64_t pings_ = 0;
  std::optional<uint64_t> previous_stamp_ns_;
};

}  // namespace auvkit::decode
