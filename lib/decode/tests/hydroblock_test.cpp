// nav.hydroblock on the real CIDCO Hydroblock 2.0 session in shared/data/real/nav (MBES-lib test data).
// Expected values come from the files themselves:
//   line counts:      `wc -l` (3602 GNSS lines = header + 3601 fixes; 3595 sonar lines = header + 3594
//   depths) first/last lines: `sed -n 2p FILE`, `tail -1 FILE` status values:    `cut -d';' -f5,6 FILE | sort
//   | uniq -c` -> 3601 x "2;1" depth range:      `cut -d';' -f2 FILE | sort | uniq -c` -> 2.100 .. 4.900
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/time.h"
#include "decode/tests/test_util.h"
#include "decode/text.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

uint64_t utc(const char* iso) { return core::parse_time_ns(iso); }

TEST(Hydroblock, GnssFileGivesEveryFixWithItsTimePositionHeightAndStatus) {
  AUVKIT_REQUIRE_SHARED(path, "real/nav/hydroblock_2022.05.30_201358_gnss.txt");
  auto d = test::decode("nav.hydroblock", test::file_bytes(path));
  EXPECT_EQ(d->stats.records, 3601u);  // wc -l = 3602, minus the header
  EXPECT_EQ(d->stats.skipped, 0u);
  EXPECT_EQ(d->summary.skipped_count(), 0u);
  ASSERT_EQ(d->count("/nav/fix"), 3601u);
  ASSERT_EQ(d->messages().size(), 3601u);

  // Line 2: 2022-05-30 20:13:58.000000;-68.5146746670;48.4788570000;20.900;2;1
  const auto* first = d->messages().front().as<PositionFix>();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->stamp_ns(), utc("2022-05-30T20:13:58Z"));
  EXPECT_EQ(d->messages().front().log_time_ns, first->stamp_ns());
  EXPECT_DOUBLE_EQ(first->longitude_deg(), -68.5146746670);
  EXPECT_DOUBLE_EQ(first->latitude_deg(), 48.4788570000);
  ASSERT_TRUE(first->has_height_m());
  EXPECT_DOUBLE_EQ(first->height_m(), 20.900);
  EXPECT_EQ(first->fix_type(), PositionFix::FIX_DGNSS);  // Status 2 = NavSatStatus STATUS_GBAS_FIX
  EXPECT_EQ(first->source(), PositionFix::SOURCE_GNSS);
  EXPECT_EQ(first->sensor(), "gnss");
  EXPECT_EQ(first->frame_id(), "gnss");

  // Last line: 2022-05-30 21:13:58.000000;-68.5146701670;48.4788485000;21.300;2;1
  const auto* last = d->messages().back().as<PositionFix>();
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->stamp_ns(), utc("2022-05-30T21:13:58Z"));
  EXPECT_DOUBLE_EQ(last->longitude_deg(), -68.5146701670);
  EXPECT_DOUBLE_EQ(last->latitude_deg(), 48.4788485000);
  EXPECT_DOUBLE_EQ(last->height_m(), 21.300);

  // 1 Hz for exactly one hour: every fix one second after the one before.
  for (size_t i = 1; i < d->messages().size(); ++i) {
    ASSERT_EQ(d->messages()[i].log_time_ns - d->messages()[i - 1].log_time_ns, 1000000000u) << "fix " << i;
  }
  EXPECT_EQ(*d->stats.first_ns, utc("2022-05-30T20:13:58Z"));
  EXPECT_EQ(*d->stats.last_ns, utc("2022-05-30T21:13:58Z"));
  EXPECT_EQ(d->stats.types.at("gnss"), 3601u);
  ASSERT_EQ(d->sensors.size(), 1u);
  EXPECT_EQ(d->sensors[0].sensor, "gnss");
  EXPECT_EQ(d->sensors[0].extra.at("lever_arm"), "unknown");
}

TEST(Hydroblock, SonarFileGivesOneSingleBeamPingPerDepth) {
  AUVKIT_REQUIRE_SHARED(path, "real/nav/hydroblock_2022.05.30_201358_sonar.txt");
  auto d = test::decode("nav.hydroblock", test::file_bytes(path));
  EXPECT_EQ(d->stats.records, 3594u);  // wc -l = 3595, minus the header
  EXPECT_EQ(d->stats.skipped, 0u);
  ASSERT_EQ(d->count("/sonar/profile/sbes"), 3594u);

  // Line 2: 2022-05-30 20:14:00.952522;4.800
  const auto* first = d->messages().front().as<ProfilePing>();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->stamp_ns(), utc("2022-05-30T20:14:00.952522Z"));
  ASSERT_EQ(first->ranges_m_size(), 1);
  ASSERT_EQ(first->angles_rad_size(), 1);
  EXPECT_FLOAT_EQ(first->ranges_m(0), 4.8f);
  EXPECT_EQ(first->angles_rad(0), 0.0f);
  EXPECT_EQ(first->ping_number(), 0u);
  EXPECT_EQ(first->sensor(), "sbes");

  // Last line: 2022-05-30 21:13:59.384450;4.400
  const auto* last = d->messages().back().as<ProfilePing>();
  EXPECT_EQ(last->stamp_ns(), utc("2022-05-30T21:13:59.384450Z"));
  EXPECT_FLOAT_EQ(last->ranges_m(0), 4.4f);
  EXPECT_EQ(last->ping_number(), 3593u);

  float lo = 1e9f, hi = -1e9f;
  for (const auto& m : d->messages()) {
    const float r = m.as<ProfilePing>()->ranges_m(0);
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  EXPECT_FLOAT_EQ(lo, 2.1f);  // sort | uniq -c: smallest 2.100
  EXPECT_FLOAT_EQ(hi, 4.9f);  // largest 4.900

  // The echosounder looks down: R_body_sonar = Ry(-90 deg).
  ASSERT_EQ(d->sensors.size(), 1u);
  EXPECT_EQ(d->sensors[0].sensor, "sbes");
  EXPECT_DOUBLE_EQ(d->sensors[0].pitch_rad, -kPi / 2);
}

TEST(Hydroblock, SensorNamesComeFromTheOptions) {
  auto d = test::decode("nav.hydroblock", "Timestamp;Depth\n2022-05-30 20:14:00.952522;4.800\n",
                        {.sets = {"nav.hydroblock.sonar_sensor=echo"}});
  ASSERT_EQ(d->count("/sonar/profile/echo"), 1u);
  EXPECT_EQ(d->messages().front().as<ProfilePing>()->frame_id(), "echo");
}

TEST(Hydroblock, AnotherSeparatorIsReadFromTheHeader) {
  // The Poseidon logger's separator is configurable; the header says which one was used.
  auto d = test::decode("nav.hydroblock",
                        "Timestamp,Longitude,Latitude,EllipsoidalHeight,Status,Service\n"
                        "2022-05-30 20:13:58.000000,-68.5146746670,48.4788570000,20.900,0,1\n");
  ASSERT_EQ(d->count("/nav/fix"), 1u);
  EXPECT_EQ(d->messages().front().as<PositionFix>()->fix_type(), PositionFix::FIX_SINGLE);  // status 0
  EXPECT_EQ(d->stats.skipped, 0u);
}

TEST(Hydroblock, HeaderlessExcerptIsRecognisedByItsFields) {
  const auto head = test::bytes(
      "2022-05-30 20:13:58.000000;-68.5146746670;48.4788570000;20.900;2;1\n"
      "2022-05-30 20:13:59.000000;-68.5146746670;48.4788570000;20.900;2;1\n");
  auto matches = registry().probe(head);
  ASSERT_FALSE(matches.empty());
  EXPECT_EQ(matches.front().decoder->id, "nav.hydroblock");
  EXPECT_EQ(matches.front().confidence, Confidence::kMedium);
  auto d = test::decode("nav.hydroblock", head);
  EXPECT_EQ(d->count("/nav/fix"), 2u);
}

TEST(Hydroblock, MalformedLinesAreSkippedWithLineNumberAndOffsetAndTheRestKept) {
  const std::string input =
      "Timestamp;Depth\n"                   // offset 0 (offsets: len() of the lines before)
      "2022-05-30 20:14:00.952522;4.800\n"  // offset 16
      "2022-05-30 20:14:01.9x4279;4.800\n"  // offset 49: bad timestamp
      "2022-05-30 20:14:02.952258;four\n"   // offset 82: bad depth
      "2022-05-30 20:14:03.959978;4.700\n"  // offset 114
      "2022-05-30 20:14:04";                // offset 147: cut off
  auto d = test::decode("nav.hydroblock", input);
  EXPECT_EQ(d->count("/sonar/profile/sbes"), 2u);
  EXPECT_EQ(d->stats.skipped, 3u);
  ASSERT_EQ(d->summary.issues().size(), 3u);
  EXPECT_EQ(d->summary.issues()[0].offset, 49u);
  EXPECT_NE(d->summary.issues()[0].what.find("nav.hydroblock: line 3: bad timestamp"), std::string::npos)
      << d->summary.issues()[0].what;
  EXPECT_EQ(d->summary.issues()[1].offset, 82u);
  EXPECT_NE(d->summary.issues()[1].what.find("line 4: bad depth"), std::string::npos);
  EXPECT_EQ(d->summary.issues()[2].offset, 147u);
  EXPECT_NE(d->summary.issues()[2].what.find("cut off"), std::string::npos);
  EXPECT_FLOAT_EQ(d->messages().back().as<ProfilePing>()->ranges_m(0), 4.7f);
}

TEST(Hydroblock, OutOfRangeCoordinatesAreSkipped) {
  auto d = test::decode("nav.hydroblock",
                        "Timestamp;Longitude;Latitude;EllipsoidalHeight;Status;Service\n"
                        "2022-05-30 20:13:58.000000;-68.51;98.47;20.9;2;1\n"
                        "2022-05-30 20:13:59.000000;-68.51;48.47;20.9;7;1\n"
                        "2022-05-30 20:14:00.000000;-68.51;48.47;20.9;2;1\n");
  EXPECT_EQ(d->count("/nav/fix"), 1u);
  EXPECT_EQ(d->stats.skipped, 2u);  // latitude 98.47, status 7
}

TEST(Hydroblock, NoFixAndNoBottomAreRecordsNotDamage) {
  // The logger prints ROS NaNs with printf: a fix-less NavSatFix and an echosounder without a bottom.
  auto gnss = test::decode("nav.hydroblock",
                           "Timestamp;Longitude;Latitude;EllipsoidalHeight;Status;Service\n"
                           "2022-05-30 20:13:57.000000;nan;nan;nan;-1;1\n"
                           "2022-05-30 20:13:58.000000;-68.5146746670;48.4788570000;20.900;2;1\n");
  EXPECT_EQ(gnss->stats.skipped, 0u);
  EXPECT_EQ(gnss->count("/nav/fix"), 1u);
  EXPECT_EQ(gnss->stats.types.at("gnss without fix"), 1u);
  auto sonar = test::decode("nav.hydroblock", "Timestamp;Depth\n2022-05-30 20:14:00.952522;nan\n");
  EXPECT_EQ(sonar->stats.skipped, 0u);
  ASSERT_EQ(sonar->count("/sonar/profile/sbes"), 1u);
  EXPECT_TRUE(std::isnan(sonar->messages().front().as<ProfilePing>()->ranges_m(0)));  // NaN = no return
}

}  // namespace
}  // namespace auvkit::decode
