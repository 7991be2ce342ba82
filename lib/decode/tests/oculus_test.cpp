// The Oculus decoder: hand-built SimplePingResult messages (v1 and v2, 8/16-bit, with and without per-row
// gains), damage (truncation, a bad magic, an image that does not fit), and the real message of
// shared/data/real/oculus (SOURCES.md). The synthetic messages are written here byte by byte from the
// Oculus SDK's Oculus.h field list (packed, little-endian); the real file's expected values are noted
// where they were established: SOURCES.md, or reading the file with Python's struct module at the
// Oculus.h offsets (`struct.unpack_from('<IIddddIBdHHIII', d, 53)` etc.) and `xxd`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "decode/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kTopic = "/sonar/fls/oculus";

template <class T>
void put(std::vector<std::byte>& b, size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

struct Spec {
  uint16_t version = 0;       // 0/1: OculusSimplePingResult, 2: OculusSimplePingResult2
  uint8_t data_size = 0;      // 0 = 8-bit, 1 = 16-bit, 3 = 32-bit
  bool gain = false;          // flags bit 2
  uint16_t beams = 4, ranges = 3;
  uint32_t ping_id = 7;
  double ping_start_s = 100.0;  // v2 only
};

// One SimplePingResult message: bearings -20, -10, 10, 20 ... degrees (beam b at (b - beams/2) * 10
// degrees, skipping 0), samples (r * 16 + b) & 0xFF, row gain 1 + r.
std::vector<std::byte> message(const Spec& s) {
  const bool v2 = s.version == 2;
  const size_t fixed = v2 ? 202 : 122;
  const size_t width = s.data_size == 0 ? 1 : s.data_size == 1 ? 2 : 4;
  const size_t row = (s.gain ? 4 : 0) + width * s.beams;
  const size_t image_offset = fixed + 2 * s.beams;
  const size_t total = image_offset + row * s.ranges;
  std::vector<std::byte> b(total);
  put<uint16_t>(b, 0, 0x4F53);
  put<uint16_t>(b, 2, 7892);
  put<uint16_t>(b, 6, 0x23);
  put<uint16_t>(b, 8, s.version);
  put<uint32_t>(b, 10, static_cast<uint32_t>(total - 16));
  b[20] = std::byte(0x01 | 0x08 | (s.gain ? 0x04 : 0));  // range in metres, simple return, gain
  put<double>(b, 21, 3.0);                                  // range demand, m
  put<double>(b, 29, 40.0);                                 // gain percent
  put<double>(b, 37, 1500.0);                               // speed of sound demanded
  const size_t p = v2 ? 89 : 53;
  put<uint32_t>(b, p, s.ping_id);
  put<double>(b, p + 8, 1.2e6);  // frequency
  if (v2) {
    put<double>(b, 121, 90.0);   // heading
    put<double>(b, 129, -5.0);   // pitch
    put<double>(b, 137, 2.5);    // roll
    put<double>(b, 145, 1480.0);
    put<double>(b, 153, s.ping_start_s);
    b[161] = std::byte{s.data_size};
    put<double>(b, 162, 0.01);
    put<uint16_t>(b, 170, s.ranges);
    put<uint16_t>(b, 172, s.beams);
    put<uint32_t>(b, 190, static_cast<uint32_t>(image_offset));
    put<uint32_t>(b, 194, static_cast<uint32_t>(row * s.ranges));
    put<uint32_t>(b, 198, static_cast<uint32_t>(total));
  } else {
    put<double>(b, 85, 1480.0);
    b[97] = std::byte{s.data_size};
    put<double>(b, 98, 0.01);
    put<uint16_t>(b, 106, s.ranges);
    put<uint16_t>(b, 108, s.beams);
    put<uint32_t>(b, 110, static_cast<uint32_t>(image_offset));
    put<uint32_t>(b, 114, static_cast<uint32_t>(row * s.ranges));
    put<uint32_t>(b, 118, static_cast<uint32_t>(total));
  }
  for (int i = 0; i < s.beams; ++i) {
    const int k = i - s.beams / 2;
    put<int16_t>(b, fixed + 2 * i, static_cast<int16_t>((k >= 0 ? k + 1 : k) * 1000));
  }
  for (size_t r = 0; r < s.ranges; ++r) {
    size_t at = image_offset + r * row;
    if (s.gain) {
      put<float>(b, at, 1.0f + static_cast<float>(r));
      at += 4;
    }
    for (size_t i = 0; i < s.beams; ++i) {
      const uint32_t v = (r * 16 + i) & 0xFF;
      std::memcpy(b.data() + at + i * width, &v, width);
    }
  }
  return b;
}

std::vector<std::byte> concat(const std::vector<std::vector<std::byte>>& parts) {
  std::vector<std::byte> all;
  for (const auto& p : parts) all.insert(all.end(), p.begin(), p.end());
  return all;
}

std::vector<const ImagingPing*> pings(const test::Decoded& d) {
  std::vector<const ImagingPing*> out;
  for (const auto& m : d.messages())
    if (m.topic == kTopic && m.as<ImagingPing>()) out.push_back(m.as<ImagingPing>());
  return out;
}

TEST(Oculus, V1EightBitPingMapsEveryField) {
  const auto d = test::decode("oculus", message({}), {.sets = {"oculus.start_time=2024-01-02T03:04:05Z"}});
  const auto p = pings(*d);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0]->stamp_ns(), 1704164645ull * 1'000'000'000);  // date -d 2024-01-02T03:04:05Z +%s
  EXPECT_EQ(p[0]->ping_number(), 7u);
  EXPECT_EQ(p[0]->beam_count(), 4u);
  EXPECT_EQ(p[0]->range_count(), 3u);
  EXPECT_DOUBLE_EQ(p[0]->frequency_hz(), 1.2e6);
  EXPECT_DOUBLE_EQ(p[0]->sound_speed_mps(), 1480.0);  // speedOfSoundUsed, not the demand
  EXPECT_DOUBLE_EQ(p[0]->range_resolution_m(), 0.01);
  EXPECT_EQ(p[0]->start_range_m(), 0.0);
  ASSERT_EQ(p[0]->beam_angles_rad_size(), 4);
  EXPECT_NEAR(p[0]->beam_angles_rad(0), -20 * kDeg, 1e-12);  // -2000 / 100 degrees
  EXPECT_NEAR(p[0]->beam_angles_rad(3), 20 * kDeg, 1e-12);
  EXPECT_EQ(p[0]->samples().format(), SAMPLE_FORMAT_UINT8);
  ASSERT_EQ(p[0]->samples().data().size(), 12u);
  EXPECT_EQ(static_cast<uint8_t>(p[0]->samples().data()[2 * 4 + 3]), 2 * 16 + 3);  // row 2, beam 3
  EXPECT_EQ(p[0]->row_gains_size(), 0);
  EXPECT_EQ(d->count("/nav/attitude"), 0u);  // v1 has no attitude
  EXPECT_TRUE(d->warnings.empty());
  EXPECT_EQ(d->stats.types.at("ping v1"), 1u);
}

TEST(Oculus, V2SixteenBitWithGainsSplitsRowGainsAndWritesAttitude) {
  const auto msgs = concat({message({.version = 2, .data_size = 1, .gain = true, .ping_id = 1, .ping_start_s = 10.0}),
                            message({.version = 2, .data_size = 1, .gain = true, .ping_id = 2, .ping_start_s = 10.25})});
  const auto d = test::decode("oculus", msgs);
  const auto p = pings(*d);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0]->samples().format(), SAMPLE_FORMAT_UINT16);
  ASSERT_EQ(p[0]->samples().data().size(), 3u * 4 * 2);  // gains removed from the rows
  uint16_t v;
  std::memcpy(&v, p[0]->samples().data().data() + 2 * (1 * 4 + 2), 2);
  EXPECT_EQ(v, 16 + 2);  // row 1, beam 2
  ASSERT_EQ(p[0]->row_gains_size(), 3);
  EXPECT_EQ(p[0]->row_gains(0), 1.0);
  EXPECT_EQ(p[0]->row_gains(2), 3.0);
  // No start time: 1970 with a warning; v2 stamps follow pingStartTime (0.25 s apart).
  EXPECT_EQ(p[0]->stamp_ns(), 0u);
  EXPECT_EQ(p[1]->stamp_ns(), 250'000'000u);
  ASSERT_EQ(d->warnings.size(), 1u);
  ASSERT_EQ(d->count("/nav/attitude"), 2u);
  const auto* a = d->messages()[1].as<Attitude>();
  ASSERT_NE(a, nullptr);
  EXPECT_NEAR(a->heading_rad(), 90 * kDeg, 1e-12);
  EXPECT_NEAR(a->pitch_rad(), -5 * kDeg, 1e-12);
  EXPECT_NEAR(a->roll_rad(), 2.5 * kDeg, 1e-12);
}

TEST(Oculus, V1StampsStepByThePingIntervalAndOtherMessagesAreIgnored) {
  auto other = message({});
  put<uint16_t>(other, 6, 0x80);  // messageLogs: passed over by payloadSize
  const auto msgs = concat({message({.data_size = 3, .ping_id = 1}), other, message({.ping_id = 2}),
                            message({.ping_id = 3})});
  const auto d = test::decode("oculus", msgs, {.sets = {"oculus.ping_interval=0.5", "oculus.start_time=1000"}});
  const auto p = pings(*d);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0]->samples().format(), SAMPLE_FORMAT_UINT32);
  EXPECT_EQ(p[0]->samples().data().size(), 3u * 4 * 4);
  EXPECT_EQ(p[0]->stamp_ns(), 1000u);
  EXPECT_EQ(p[1]->stamp_ns(), 1000u + 500'000'000);
  EXPECT_EQ(p[2]->stamp_ns(), 1000u + 1'000'000'000);
  EXPECT_EQ(d->stats.ignored, 1u);
  EXPECT_EQ(d->stats.skipped, 0u);
}

TEST(Oculus, ShortReadsGiveTheSameMessages) {
  const auto msgs = concat({message({.gain = true}), message({.version = 2}), message({.ping_id = 9})});
  const auto a = test::decode("oculus", msgs);
  const auto b = test::decode("oculus", msgs, {.sets = {}, .max_read = 7});
  std::string why;
  EXPECT_TRUE(test::same_messages(a->messages(), b->messages(), &why)) << why;
  EXPECT_EQ(pings(*a).size(), 3u);
}

TEST(Oculus, TruncationKeepsEveryCompleteMessageAndNamesTheCutOne) {
  const auto m = message({});
  const auto msgs = concat({m, m, m});
  for (const size_t cut : {size_t{5}, size_t{16}, size_t{130}, m.size() - 1}) {
    const std::vector<std::byte> cut_bytes(msgs.begin(), msgs.begin() + static_cast<std::ptrdiff_t>(2 * m.size() + cut));
    const auto d = test::decode("oculus", cut_bytes);
    EXPECT_EQ(pings(*d).size(), 2u) << "cut " << cut;
    ASSERT_EQ(d->summary.issues().size(), 1u) << "cut " << cut;
    EXPECT_EQ(d->summary.issues()[0].offset, 2 * m.size()) << "cut " << cut;
  }
}

TEST(Oculus, BadMagicIsOneSkippedRegionAndTheOtherMessagesAreKept) {
  const auto m = message({});
  auto msgs = concat({m, m, m});
  msgs[m.size()] = std::byte{0};  // the second message's "SO" becomes "\0O"
  const auto d = test::decode("oculus", msgs);
  EXPECT_EQ(pings(*d).size(), 2u);
  ASSERT_EQ(d->summary.issues().size(), 1u);
  EXPECT_EQ(d->summary.issues()[0].offset, m.size());
  EXPECT_NE(d->summary.issues()[0].what.find("0x4F00"), std::string::npos) << d->summary.issues()[0].what;
}

TEST(Oculus, PayloadSizePastTheEndIsOneSkippedRegionAndTheNextMessageIsFound) {
  const auto m = message({});
  auto msgs = concat({m, m, m});
  put<uint32_t>(msgs, m.size() + 10, 1u << 20);  // the second message claims 1 MiB
  const auto d = test::decode("oculus", msgs);
  EXPECT_EQ(pings(*d).size(), 2u);  // the first and the third
  ASSERT_EQ(d->summary.issues().size(), 1u);
  EXPECT_EQ(d->summary.issues()[0].offset, m.size());
  EXPECT_NE(d->summary.issues()[0].what.find("cut off"), std::string::npos) << d->summary.issues()[0].what;
}

TEST(Oculus, ImageThatDoesNotFitItsMessageDropsThatPingOnly) {
  const auto m = message({});
  auto bad = message({.ping_id = 8});
  put<uint32_t>(bad, 114, 1000);  // imageSize past the message
  const auto d = test::decode("oculus", concat({m, bad, m}));
  EXPECT_EQ(pings(*d).size(), 2u);
  ASSERT_EQ(d->summary.issues().size(), 1u);
  EXPECT_EQ(d->summary.issues()[0].offset, m.size());
  EXPECT_NE(d->summary.issues()[0].what.find("imageSize 1000"), std::string::npos);
}

TEST(Oculus, NotOculusAtAllIsAnInputErrorAndEmptyIsNothing) {
  EXPECT_THROW(test::decode("oculus", std::string(100, 'x')), core::InputError);
  const auto d = test::decode("oculus", std::string());
  EXPECT_EQ(d->messages().size(), 0u);
}

TEST(Oculus, ProbeIsCertainForAPingWhoseSizesAgree) {
  const auto& info = *registry().find("oculus");
  const auto m = message({});
  EXPECT_EQ(info.probe(m), Confidence::kCertain);
  EXPECT_EQ(info.probe(std::span(m).first(16)), Confidence::kHigh);
  EXPECT_EQ(info.probe(std::span(m).first(15)), Confidence::kNone);
  EXPECT_EQ(info.probe(test::bytes("SOME TEXT, that starts with SO\n")), Confidence::kNone);
  EXPECT_EQ(info.probe(test::bytes("time,depth\n1,2\n")), Confidence::kNone);
}

// ---------------------------------------------------------------------------------------- real file
TEST(OculusReal, OnePing8BitMatchesSourcesAndTheHeaderFields) {
  AUVKIT_REQUIRE_SHARED(path, "real/oculus/one_ping_8bit.raw");
  const auto bytes = test::file_bytes(path);
  EXPECT_EQ(registry().find("oculus")->probe(std::span(bytes).first(std::min(bytes.size(), kProbeBytes))),
            Confidence::kCertain);
  const auto d = test::decode("oculus", bytes);
  const auto p = pings(*d);
  ASSERT_EQ(p.size(), 1u);  // SOURCES.md: one message; header payloadSize 182000 + 16 = file size 182016
  EXPECT_EQ(d->stats.skipped, 0u);
  const auto& ping = *p[0];
  EXPECT_EQ(ping.beam_count(), 256u);   // SOURCES.md
  EXPECT_EQ(ping.range_count(), 703u);  // SOURCES.md
  EXPECT_EQ(ping.ping_number(), 415323u);  // struct: pingId at offset 53
  EXPECT_NEAR(ping.frequency_hz(), 2098880.597, 1e-3);  // struct: frequency at 61; SOURCES.md "~2.1 MHz"
  EXPECT_NEAR(ping.sound_speed_mps(), 1490.6586, 1e-3);  // struct: speedOfSoundUsed at 85
  // struct: rangeResolution 0.0028421889710794315 at 98; x 703 ranges ~ the 2 m range of SOURCES.md.
  EXPECT_NEAR(ping.range_resolution_m(), 0.0028421889710794315, 1e-15);
  EXPECT_NEAR(ping.range_resolution_m() * 703, 2.0, 0.01);
  ASSERT_EQ(ping.beam_angles_rad_size(), 256);
  // struct: bearings -3000, -2974 ... 2974, 3000 (1/100 deg) at 122: +-30 deg as SOURCES.md says.
  EXPECT_NEAR(ping.beam_angles_rad(0), -30 * kDeg, 1e-12);
  EXPECT_NEAR(ping.beam_angles_rad(1), -29.74 * kDeg, 1e-12);
  EXPECT_NEAR(ping.beam_angles_rad(255), 30 * kDeg, 1e-12);
  EXPECT_EQ(ping.samples().format(), SAMPLE_FORMAT_UINT8);  // SOURCES.md 8-bit; dataSize 0 at 97
  ASSERT_EQ(ping.samples().data().size(), 179968u);  // imageSize at 114 = 703 * 256
  // xxd at imageOffset 2048: 2a 2d 2f ...; last byte 0x37; python sum(d[2048:]) = 10052524.
  EXPECT_EQ(static_cast<uint8_t>(ping.samples().data()[0]), 0x2a);
  EXPECT_EQ(static_cast<uint8_t>(ping.samples().data()[1]), 0x2d);
  EXPECT_EQ(static_cast<uint8_t>(ping.samples().data().back()), 0x37);
  uint64_t sum = 0;
  for (const char c : ping.samples().data()) sum += static_cast<uint8_t>(c);
  EXPECT_EQ(sum, 10052524u);
  EXPECT_EQ(ping.row_gains_size(), 0);  // flags 0x19: bit 2 (gain) clear
  EXPECT_EQ(d->warnings.size(), 1u);  // no start time given
}

TEST(OculusReal, TruncatedRealMessageIsOneSkippedRecordAndInputErrorOnlyWhenNothingDecodes) {
  AUVKIT_REQUIRE_SHARED(path, "real/oculus/one_ping_8bit.raw");
  auto bytes = test::file_bytes(path);
  // The real ping, then a copy cut at 1000 bytes: the first is kept, the second named at its offset.
  auto two = bytes;
  two.insert(two.end(), bytes.begin(), bytes.begin() + 1000);
  const auto d = test::decode("oculus", two);
  EXPECT_EQ(pings(*d).size(), 1u);
  ASSERT_EQ(d->summary.issues().size(), 1u);
  EXPECT_EQ(d->summary.issues()[0].offset, bytes.size());
  // The cut copy alone: nothing decodes.
  bytes.resize(1000);
  EXPECT_THROW(test::decode("oculus", bytes), core::InputError);
}

}  // namespace
}  // namespace auvkit::decode
