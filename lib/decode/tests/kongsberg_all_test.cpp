// The kongsberg.all decoder: the real EM120 file of shared/data/real/kongsberg (SOURCES.md: model 120,
// 191 beams, 3 pings, 15 datagram types, 3 of each; some datagrams lack the end marker and checksum),
// hand-built datagrams for the beam geometry, and damaged inputs.
//
// Expected values for the real file come from walking its datagram chain here (uint32 length, then
// STX ... ETX checksum) and reading fields at the offsets of the EM datagram document (850-160692);
// where a value can also be read another way it says so (the position against the NMEA GGA text the
// 'P' datagram carries; the nadir depth against its travel time).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "core/time.h"
#include "decode/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr const char* kReal = "real/kongsberg/nbp1403-filtered-em120.all";

uint32_t le32(const std::vector<std::byte>& b, size_t at) {
  return static_cast<uint32_t>(b[at]) | static_cast<uint32_t>(b[at + 1]) << 8 |
         static_cast<uint32_t>(b[at + 2]) << 16 | static_cast<uint32_t>(b[at + 3]) << 24;
}

struct Walked {
  std::map<char, int> types;
  std::vector<size_t> offsets;
  int without_etx = 0;
  size_t end = 0;
};

// The datagram chain, walked by length alone (independent of the decoder).
Walked walk(const std::vector<std::byte>& b) {
  Walked w;
  size_t p = 0;
  while (p + 8 <= b.size()) {
    const size_t n = le32(b, p);
    if (p + 4 + n > b.size()) break;
    w.offsets.push_back(p);
    ++w.types[static_cast<char>(b[p + 5])];
    if (b[p + 4 + n - 3] != std::byte{0x03}) ++w.without_etx;
    p += 4 + n;
  }
  w.end = p;
  return w;
}

// ------------------------------------------------------------------------------ synthetic datagrams
void put16(std::string& s, uint16_t v) {
  s += static_cast<char>(v & 0xFF);
  s += static_cast<char>(v >> 8);
}
void put32(std::string& s, uint32_t v) {
  put16(s, static_cast<uint16_t>(v & 0xFFFF));
  put16(s, static_cast<uint16_t>(v >> 16));
}

// One datagram with a good ETX and checksum (or, `trailer` false, three zero bytes in their place).
std::string datagram(char type, const std::string& body, uint16_t model = 300, uint32_t ms = 3'600'000,
                     uint16_t counter = 7, bool trailer = true) {
  std::string s;
  s += '\x02';
  s += type;
  put16(s, model);
  put32(s, 20200102);
  put32(s, ms);
  put16(s, counter);
  put16(s, 123);
  s += body;
  uint32_t sum = 0;
  for (size_t i = 1; i < s.size(); ++i) sum += static_cast<unsigned char>(s[i]);
  if (trailer) {
    s += '\x03';
    put16(s, static_cast<uint16_t>(sum));
  } else {
    s += std::string(3, '\0');
  }
  std::string out;
  put32(out, static_cast<uint32_t>(s.size()));
  return out + s;
}

struct Beam {
  uint16_t z;
  int16_t y, x, depression_cdeg;
  uint16_t azimuth_cdeg, range;
  uint8_t quality;
  int8_t reflectivity;
  uint8_t number;
};

std::string depth_body(const std::vector<Beam>& beams, uint8_t max_beams) {
  std::string s;
  put16(s, 9000);   // heading 90 deg
  put16(s, 15000);  // 1500.0 m/s
  put16(s, 250);    // transducer depth 2.50 m
  s += static_cast<char>(max_beams);
  s += static_cast<char>(beams.size());
  s += static_cast<char>(10);  // z resolution 10 cm
  s += static_cast<char>(5);   // x/y resolution 5 cm
  put16(s, 1000);              // sampling rate 1000 Hz
  for (const auto& b : beams) {
    put16(s, b.z);
    put16(s, static_cast<uint16_t>(b.y));
    put16(s, static_cast<uint16_t>(b.x));
    put16(s, static_cast<uint16_t>(b.depression_cdeg));
    put16(s, b.azimuth_cdeg);
    put16(s, b.range);
    s += static_cast<char>(b.quality);
    s += static_cast<char>(20);  // detection window
    s += static_cast<char>(b.reflectivity);
    s += static_cast<char>(b.number);
  }
  s += static_cast<char>(1);  // transducer depth offset multiplier: + 655.36 m
  return s;
}

std::string position_body(int32_t lat_e7x2, int32_t lon_e7) {
  std::string s;
  put32(s, static_cast<uint32_t>(lat_e7x2));
  put32(s, static_cast<uint32_t>(lon_e7));
  put16(s, 100);
  put16(s, 150);
  put16(s, 4500);
  put16(s, 4500);
  s += static_cast<char>(1);
  s += static_cast<char>(0);  // no NMEA copy
  return s;
}

// ------------------------------------------------------------------------------ the real file
TEST(KongsbergAll, RealEm120FileChainAndCounts) {
  AUVKIT_REQUIRE_SHARED(path, kReal);
  const auto b = test::file_bytes(path);
  const auto w = walk(b);
  EXPECT_EQ(w.end, b.size());                   // the lengths chain to the end of the file
  EXPECT_EQ(w.types.size(), 15u);               // SOURCES.md: 15 datagram types
  for (const auto& [t, n] : w.types) EXPECT_EQ(n, 3) << t;  // SOURCES.md: 3 of each
  EXPECT_EQ(w.without_etx, 2);                  // SOURCES.md: "some ... lack the end marker"

  EXPECT_EQ(registry().find("kongsberg.all")->probe(b), Confidence::kHigh);
  const auto d = test::decode("kongsberg.all", b);
  EXPECT_EQ(d->stats.skipped, 0u);
  EXPECT_EQ(d->stats.records, w.offsets.size());
  EXPECT_EQ(d->stats.types.at("depth"), 3u);
  EXPECT_EQ(d->stats.types.at("position"), 3u);
  EXPECT_EQ(d->stats.types.at("runtime"), 3u);  // two of them without the end marker, still kept
  EXPECT_EQ(d->count("/sonar/mbes/em120"), 3u);  // SOURCES.md: 3 pings; the model names the sensor
  EXPECT_EQ(d->count("/nav/fix"), 3u);
  // Each 'A' holds 100 entries: (length 1222 - 16 header - 2 count - 1 descriptor - 3 trailer) / 12.
  EXPECT_EQ(d->count("/nav/attitude"), 300u);
  // 3 'U' profiles + 3 'G' of (422 - 16 - 2 - 1 - 3) / 4 = 100 entries.
  EXPECT_EQ(d->count("/env/sound_speed"), 303u);
  ASSERT_FALSE(d->warnings.empty());
  EXPECT_NE(d->warnings.back().find("2 datagram(s) without end marker"), std::string::npos) << d->warnings.back();
  EXPECT_NE(d->warnings.back().find("offset 714"), std::string::npos);  // the first 'R' of the walk
}

TEST(KongsbergAll, RealEm120FirstValues) {
  AUVKIT_REQUIRE_SHARED(path, kReal);
  const auto d = test::decode("kongsberg.all", test::file_bytes(path));
  const MultibeamPing* ping = nullptr;
  const PositionFix* fix = nullptr;
  const Attitude* att = nullptr;
  const SoundSpeedProfile* svp = nullptr;
  for (const auto& m : d->messages()) {
    if (!ping) ping = m.as<MultibeamPing>();
    if (!fix) fix = m.as<PositionFix>();
    if (!att) att = m.as<Attitude>();
    if (!svp) svp = m.as<SoundSpeedProfile>();
  }
  ASSERT_TRUE(ping && fix && att && svp);
  // First 'D' at offset 2726: 2014-04-06, 36205683 ms; counter 42613; c 14574 dm/s; td 744 cm; 191 beams
  // of 191; z res 8 cm, xy res 16 cm; 668 Hz. Beam 1: z 37802, y -23390, x -1579, depression 3978,
  // azimuth 26630, range 8723, quality 128.
  EXPECT_EQ(ping->stamp_ns(), *core::utc_to_ns(2014, 4, 6, 0, 0, 0, 0) + uint64_t{36205683} * 1'000'000);
  EXPECT_EQ(ping->ping_number(), 42613u);
  EXPECT_EQ(ping->beam_count(), 191u);  // SOURCES.md
  EXPECT_NEAR(ping->sound_speed_mps(), 1457.4, 1e-9);
  EXPECT_NEAR(ping->transducer_depth_m(), 7.44, 1e-9);
  EXPECT_NEAR(ping->depth_m(0), 37802 * 0.08, 1e-3);
  EXPECT_NEAR(ping->across_track_m(0), -23390 * 0.16, 1e-3);
  EXPECT_NEAR(ping->along_track_m(0), -1579 * 0.16, 1e-3);
  // Port (azimuth 266.30 deg), 90 - 39.78 deg from nadir; the geometry atan(3742.4 / 3024.2) = 51.0 deg.
  EXPECT_NEAR(ping->beam_angle_rad(0) / kDeg, -50.14, 0.1);
  EXPECT_NEAR(ping->two_way_travel_time_s(0), 8723 / (2.0 * 668), 1e-5);
  EXPECT_EQ(ping->flags(0), static_cast<uint32_t>(MultibeamPing::BEAM_PHASE_DETECTION));
  // Beam 96 (index 95): z 35962 -> 2877 m; range 5212 -> 3.90 s two-way; at ~1457 m/s that is 2842 m
  // one-way, the same depth within the ray bending: the travel-time scaling checks out.
  EXPECT_NEAR(ping->two_way_travel_time_s(95) * 1457.4 / 2.0, ping->depth_m(95), 50.0);
  EXPECT_EQ(ping->flags(95), 0u);  // quality 23: amplitude detection
  // First 'P' at 2246: lat -1160001984 / 2e7, lon -1500001362 / 1e7; its GGA copy says 5800.005955 S,
  // 15000.008177 W.
  EXPECT_NEAR(fix->latitude_deg(), -(58 + 0.005955 / 60), 1e-6);
  EXPECT_NEAR(fix->longitude_deg(), -(150 + 0.008177 / 60), 1e-6);
  // First 'A' at 13138, entry 0: roll -178, pitch 215, heave -74 (cm, + up), heading 26093.
  EXPECT_NEAR(att->roll_rad(), -1.78 * kDeg, 1e-9);
  EXPECT_NEAR(att->pitch_rad(), 2.15 * kDeg, 1e-9);
  EXPECT_NEAR(att->heave_m(), 0.74, 1e-9);
  EXPECT_NEAR(att->heading_rad(), 260.93 * kDeg, 1e-9);
  // First 'U' at 826: profile of 2014-04-02 47703 s, 162 entries at 1 cm resolution; entry 1 = 1000 cm,
  // 14508 dm/s; the last 1200000 cm, 16675 dm/s.
  EXPECT_EQ(svp->stamp_ns(), *core::utc_to_ns(2014, 4, 2, 0, 0, 0, 0) + uint64_t{47703} * 1'000'000'000);
  ASSERT_EQ(svp->depth_m_size(), 162);
  EXPECT_NEAR(svp->depth_m(1), 10.0, 1e-9);
  EXPECT_NEAR(svp->sound_speed_mps(1), 1450.8, 1e-9);
  EXPECT_NEAR(svp->depth_m(161), 12000.0, 1e-9);
  EXPECT_NEAR(svp->sound_speed_mps(161), 1667.5, 1e-9);
  // The first 'I' text: "...S1Z=-0.06,S1X=-10.28,S1Y=4.84,S1H=359.98,S1R=0.00,S1P=0.00,...".
  ASSERT_EQ(d->sensors.size(), 1u);
  const auto& m = d->sensors[0];
  EXPECT_EQ(m.sensor, "em120");
  EXPECT_NEAR(m.x_m, -10.28, 1e-12);
  EXPECT_NEAR(m.y_m, 4.84, 1e-12);
  EXPECT_NEAR(m.z_m, -0.06, 1e-12);
  EXPECT_NEAR(m.yaw_rad, -0.02 * kDeg, 1e-9);
  EXPECT_EQ(m.extra.at("installation.WLZ"), "-7.20");
  EXPECT_EQ(m.extra.at("runtime.max_depth_m"), "3000");  // the 'R' at 2398: max depth 3000 m
}

TEST(KongsbergAll, RealFileDamage) {
  AUVKIT_REQUIRE_SHARED(path, kReal);
  const auto b = test::file_bytes(path);
  const auto whole = test::decode("kongsberg.all", b);
  // Cut inside the first 'D' (2726 + 3092): everything before kept, the cut one counted.
  for (size_t cut : {size_t{2726 + 100}, size_t{2726 + 3091}, size_t{2246 + 50}}) {
    std::vector<std::byte> part(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(cut));
    const auto d = test::decode("kongsberg.all", part);
    EXPECT_EQ(d->stats.skipped, 1u) << cut;
    ASSERT_EQ(d->summary.skipped_count(), 1u);
    EXPECT_EQ(d->count("/sonar/mbes/em120"), 0u);
    EXPECT_EQ(d->count("/nav/fix"), cut > 2726 ? 3u : 0u) << cut;
  }
  // A flipped byte inside the second 'P' (at 2454): its checksum fails; it alone is dropped.
  auto bad = b;
  bad[2454 + 30] ^= std::byte{0x40};
  const auto d = test::decode("kongsberg.all", bad);
  EXPECT_EQ(d->stats.skipped, 1u);
  EXPECT_EQ(d->count("/nav/fix"), 2u);
  EXPECT_EQ(d->count("/sonar/mbes/em120"), 3u);
  EXPECT_EQ(d->count("/nav/attitude"), 300u);
  EXPECT_NE(d->summary.to_json().dump().find("2454"), std::string::npos) << d->summary.to_json().dump();
  // A length field destroyed (the first 'D' at 2726): resynchronised on the next datagram ('f' at 5818).
  auto cut_len = b;
  cut_len[2726 + 2] = std::byte{0x7F};
  const auto r = test::decode("kongsberg.all", cut_len);
  EXPECT_EQ(r->stats.skipped, 1u);
  EXPECT_EQ(r->count("/sonar/mbes/em120"), 2u);
  EXPECT_EQ(r->count("/nav/attitude"), 300u);
  EXPECT_EQ(r->stats.records, whole->stats.records - 1);
  const auto json = r->summary.to_json().dump();
  EXPECT_NE(json.find("2726"), std::string::npos) << json;
  EXPECT_NE(json.find("3092 bytes"), std::string::npos) << json;
  // Short reads from a pipe give the same messages.
  const auto shortr = test::decode("kongsberg.all", b, {.sets = {}, .max_read = 97});
  std::string why;
  EXPECT_TRUE(test::same_messages(whole->messages(), shortr->messages(), &why)) << why;
}

// ------------------------------------------------------------------------------ synthetic
TEST(KongsbergAll, SyntheticDepthGeometryAndMissingBeams) {
  // Model 300 (unsigned depth), 5 beams possible, 2 in the datagram (numbers 2 and 5).
  // Beam 2: depression 45 deg, azimuth 90 (starboard) -> 45 deg across, 0 along.
  // Beam 5: depression 60 deg, azimuth 0 (forward) -> 0 across, 30 deg along.
  const std::vector<Beam> beams = {{40000, 200, -20, 4500, 9000, 3000, 0x85, -20, 2},
                                   {0, 0, 100, 6000, 0, 500, 10, 4, 5}};
  const std::string in = datagram('D', depth_body(beams, 5)) +
                         datagram('P', position_body(2 * 450000000, -1234567890)) +
                         datagram('Z', "xyz");  // a type the decoder does not map
  const auto d = test::decode("kongsberg.all", test::bytes(in));
  ASSERT_EQ(d->count("/sonar/mbes/em300"), 1u);
  EXPECT_EQ(d->stats.skipped, 0u);
  EXPECT_EQ(d->stats.ignored, 1u);
  const auto* p = d->messages().front().as<MultibeamPing>();
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->beam_count(), 5u);
  EXPECT_NEAR(p->transducer_depth_m(), 2.5 + 655.36, 1e-9);  // td 250 cm + 1 * 65536 cm
  EXPECT_EQ(p->depth_reference(), MultibeamPing::DEPTH_REFERENCE_TRANSDUCER);
  EXPECT_NEAR(p->depth_m(1), 4000.0, 1e-3);  // 40000 unsigned * 10 cm
  EXPECT_NEAR(p->across_track_m(1), 10.0, 1e-5);
  EXPECT_NEAR(p->along_track_m(1), -1.0, 1e-5);
  EXPECT_NEAR(p->beam_angle_rad(1), 45 * kDeg, 1e-6);
  EXPECT_NEAR(p->beam_angle_along_rad(1), 0.0, 1e-6);
  EXPECT_NEAR(p->two_way_travel_time_s(1), 3000 / 2000.0, 1e-6);
  EXPECT_NEAR(p->intensity_db(1), -10.0, 1e-6);
  EXPECT_EQ(p->flags(1), static_cast<uint32_t>(MultibeamPing::BEAM_PHASE_DETECTION));  // quality bit 7
  EXPECT_NEAR(p->beam_angle_rad(4), 0.0, 1e-6);
  EXPECT_NEAR(p->beam_angle_along_rad(4), 30 * kDeg, 1e-6);
  EXPECT_EQ(p->flags(4), static_cast<uint32_t>(MultibeamPing::BEAM_NO_DETECTION));  // z = 0
  for (int i : {0, 2, 3}) {  // not in the datagram
    EXPECT_TRUE(std::isnan(p->depth_m(i))) << i;
    EXPECT_EQ(p->flags(i), static_cast<uint32_t>(MultibeamPing::BEAM_NO_DETECTION));
  }
  const auto* f = d->messages()[1].as<PositionFix>();
  ASSERT_NE(f, nullptr);
  EXPECT_NEAR(f->latitude_deg(), 45.0, 1e-12);
  EXPECT_NEAR(f->longitude_deg(), -123.456789, 1e-12);
  EXPECT_EQ(f->stamp_ns(), *core::utc_to_ns(2020, 1, 2, 1, 0, 0, 0));
}

TEST(KongsbergAll, SyntheticEndMarkerAndBeamNumberDamage) {
  const std::string pos = datagram('P', position_body(0, 0));
  // No ETX/checksum, but a datagram follows at its length: kept and counted in a warning.
  {
    const auto d = test::decode("kongsberg.all", test::bytes(datagram('P', position_body(0, 0), 300, 1, 7, false) + pos));
    EXPECT_EQ(d->stats.skipped, 0u);
    EXPECT_EQ(d->count("/nav/fix"), 2u);
    ASSERT_FALSE(d->warnings.empty());
    EXPECT_NE(d->warnings.back().find("1 datagram(s) without end marker"), std::string::npos);
  }
  // No ETX and garbage after it: one skipped region, the next good datagram kept.
  {
    const std::string in = datagram('P', position_body(0, 0), 300, 1, 7, false) + "garbage!" + pos;
    const auto d = test::decode("kongsberg.all", test::bytes(in));
    EXPECT_EQ(d->stats.skipped, 1u);
    EXPECT_EQ(d->count("/nav/fix"), 1u);
  }
  // Garbage longer than the decoder's 64 KiB read chunk, so that the next header straddles a refill:
  // one skipped region at the garbage's offset, both datagrams kept, with short reads too.
  for (size_t garbage : {size_t{65536 - 30}, size_t{65536 + 7}, size_t{70000}}) {
    const std::string in = pos + std::string(garbage, '\x55') + pos;
    for (size_t max_read : {size_t{0}, size_t{4093}}) {
      const auto d = test::decode("kongsberg.all", test::bytes(in), {.sets = {}, .max_read = max_read});
      EXPECT_EQ(d->stats.skipped, 1u) << garbage;
      EXPECT_EQ(d->count("/nav/fix"), 2u) << garbage << " " << max_read;
      ASSERT_EQ(d->summary.issues().size(), 1u);
      EXPECT_EQ(d->summary.issues()[0].offset, pos.size());
    }
  }
  // A beam number outside 1..max: that ping alone is dropped, with its offset (the second datagram).
  {
    const std::vector<Beam> beams = {{100, 0, 0, 9000, 0, 100, 0, 0, 9}};
    const std::string in = pos + datagram('D', depth_body(beams, 5)) + pos;
    const auto d = test::decode("kongsberg.all", test::bytes(in));
    EXPECT_EQ(d->stats.skipped, 1u);
    EXPECT_EQ(d->count("/nav/fix"), 2u);
    EXPECT_EQ(d->count("/sonar/mbes/em300"), 0u);
    const auto json = d->summary.to_json().dump();
    EXPECT_NE(json.find(std::to_string(pos.size())), std::string::npos) << json;
    EXPECT_NE(json.find("beam number 9"), std::string::npos) << json;
  }
}

TEST(KongsbergAll, ProbeAndGarbage) {
  const auto& info = *registry().find("kongsberg.all");
  const std::string one = datagram('P', position_body(0, 0));
  EXPECT_EQ(info.probe(test::bytes(one)), Confidence::kHigh);
  EXPECT_EQ(info.probe(test::bytes(one.substr(0, 24))), Confidence::kMedium);  // header only
  EXPECT_EQ(info.probe(test::bytes("$GPGGA,120000.00,4828.7,N,06830.8,W,1,12,0.8,2.3,M,-18.1,M,,*00\r\n")),
            Confidence::kNone);
  std::string junk(4096, '\0');
  for (size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<char>((i * 131) & 0xFF);
  EXPECT_EQ(info.probe(test::bytes(junk)), Confidence::kNone);
  EXPECT_THROW(test::decode("kongsberg.all", test::bytes(junk)), core::InputError);
  EXPECT_EQ(test::decode("kongsberg.all", test::bytes(""))->stats.messages, 0u);
}

}  // namespace
}  // namespace auvkit::decode
