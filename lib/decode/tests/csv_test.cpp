// nav.csv: generic delimited logs with a column mapping. The real-data check decodes the Hydroblock GNSS
// file as plain CSV and compares with nav.hydroblock, which reads the same columns (wc -l: 3601 fixes).
#include <gtest/gtest.h>

#include <cmath>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "core/time.h"
#include "decode/tests/test_util.h"
#include "decode/text.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

uint64_t utc(const char* iso) { return core::parse_time_ns(iso); }

TEST(Csv, HydroblockGnssReadAsCsvGivesTheSameFixesAsItsOwnDecoder) {
  AUVKIT_REQUIRE_SHARED(path, "real/nav/hydroblock_2022.05.30_201358_gnss.txt");
  const auto bytes = test::file_bytes(path);
  // Header names are found automatically: Timestamp, Latitude, Longitude, EllipsoidalHeight.
  auto csv = test::decode("nav.csv", bytes);
  auto native = test::decode("nav.hydroblock", bytes, {.sets = {"nav.hydroblock.gnss_sensor=nav"}});
  ASSERT_EQ(csv->count("/nav/fix"), 3601u);
  EXPECT_EQ(csv->stats.skipped, 0u);
  ASSERT_EQ(native->count("/nav/fix"), 3601u);
  for (size_t i = 0; i < 3601; ++i) {
    const auto* a = csv->messages()[i].as<PositionFix>();
    const auto* b = native->messages()[i].as<PositionFix>();
    ASSERT_EQ(a->stamp_ns(), b->stamp_ns()) << i;
    ASSERT_EQ(a->latitude_deg(), b->latitude_deg()) << i;
    ASSERT_EQ(a->longitude_deg(), b->longitude_deg()) << i;
    ASSERT_EQ(a->height_m(), b->height_m()) << i;
  }
}

TEST(Csv, ExplicitMappingWithUnitsInTheHeaderAndUnixSeconds) {
  const std::string input =
      "# logger v2\n"
      "t_unix,Depth (m),alt [m],Heading (deg),pitch,roll,temp\n"
      "1653941638.5,12.25,3.5,90.0,1.5,-2.0,4.1\n"
      "1653941639.5,12.50,,180.0,,,4.1\n"
      "1653941640.5,,,,,,4.2\n";
  auto d = test::decode(
      "nav.csv", input,
      {.sets = {"nav.csv.skip_lines=1", "nav.csv.time_column=t_unix", "nav.csv.altitude_column=alt"}});
  EXPECT_EQ(d->stats.skipped, 0u);
  ASSERT_EQ(d->count("/nav/depth"), 2u);
  ASSERT_EQ(d->count("/nav/altitude"), 1u);
  ASSERT_EQ(d->count("/nav/attitude"), 2u);
  EXPECT_EQ(d->count("/nav/fix"), 0u);
  EXPECT_EQ(d->stats.types.at("row without values"), 1u);  // the last row maps no value
  const auto& m = d->messages();
  const auto* depth = m[0].as<Depth>();
  ASSERT_NE(depth, nullptr);
  EXPECT_EQ(depth->stamp_ns(), 1653941638500000000ull);
  EXPECT_DOUBLE_EQ(depth->depth_m(), 12.25);
  EXPECT_DOUBLE_EQ(m[1].as<Altitude>()->altitude_m(), 3.5);
  const auto* att = m[2].as<Attitude>();
  ASSERT_NE(att, nullptr);
  EXPECT_DOUBLE_EQ(att->heading_rad(), kPi / 2);
  EXPECT_DOUBLE_EQ(att->pitch_rad(), 1.5 * kPi / 180);
  EXPECT_DOUBLE_EQ(att->roll_rad(), -2.0 * kPi / 180);
  const auto* att2 = m[4].as<Attitude>();
  EXPECT_DOUBLE_EQ(att2->heading_rad(), kPi);
  EXPECT_TRUE(std::isnan(att2->roll_rad()));  // empty cell: not in this row
}

TEST(Csv, ColumnsByNumberWithoutHeaderAndIsoTimes) {
  const std::string input =
      "2022-05-30T20:13:58.250Z\t48.4788570\t-68.5146747\t20.9\n"
      "2022-05-30T20:13:59.250Z\t48.4788571\t-68.5146748\t21.0\n";
  auto d = test::decode("nav.csv", input,
                        {.sets = {"nav.csv.header=false", "nav.csv.time_column=1", "nav.csv.lat_column=2",
                                  "nav.csv.lon_column=3", "nav.csv.height_column=4"}});
  ASSERT_EQ(d->count("/nav/fix"), 2u);
  const auto* f = d->messages()[1].as<PositionFix>();
  EXPECT_EQ(f->stamp_ns(), utc("2022-05-30T20:13:59.25Z"));
  EXPECT_DOUBLE_EQ(f->latitude_deg(), 48.4788571);
  EXPECT_DOUBLE_EQ(f->longitude_deg(), -68.5146748);
  EXPECT_DOUBLE_EQ(f->height_m(), 21.0);
}

TEST(Csv, BadCellsAreSkippedAndCounted) {
  const std::string input =
      "time,lat,lon\n"
      "2022-05-30 20:13:58,48.47,-68.51\n"
      "2022-05-30 20:13:59,48.47\n"
      "2022-05-30 20:14:00,north,-68.51\n"
      "soon,48.47,-68.51\n"
      "2022-05-30 20:14:02,48.47,-68.51\n";
  auto d = test::decode("nav.csv", input);
  EXPECT_EQ(d->count("/nav/fix"), 2u);
  EXPECT_EQ(d->stats.skipped, 3u);
  ASSERT_EQ(d->summary.issues().size(), 3u);
  EXPECT_NE(d->summary.issues()[0].what.find("nav.csv: line 3: expected at least 3 fields"),
            std::string::npos)
      << d->summary.issues()[0].what;
  EXPECT_NE(d->summary.issues()[1].what.find("bad lat 'north'"), std::string::npos);
  EXPECT_NE(d->summary.issues()[2].what.find("bad time 'soon'"), std::string::npos);
}

TEST(Csv, AColumnThatIsNotThereIsAUsageErrorNamingTheHeader) {
  try {
    test::decode("nav.csv", "time,lat,lon\n2022-05-30 20:13:58,48.47,-68.51\n",
                 {.sets = {"nav.csv.depth_column=depth"}});
    FAIL() << "no error";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("its header has: time, lat, lon"), std::string::npos) << e.what();
  }
}

TEST(Csv, AFileWithNothingToMapIsBadInput) {
  EXPECT_THROW(test::decode("nav.csv", "when,what\n1,2\n"), core::InputError);
}

TEST(Csv, ProbeNeedsATimeColumnAndSomethingToWrite) {
  EXPECT_EQ(
      registry().find("nav.csv")->probe(test::bytes("time,lat,lon\n2022-05-30 20:13:58,48.47,-68.51\n")),
      Confidence::kLow);
  EXPECT_EQ(registry().find("nav.csv")->probe(test::bytes("time,temperature\n2022-05-30 20:13:58,4.1\n")),
            Confidence::kNone);
  EXPECT_EQ(registry().find("nav.csv")->probe(test::bytes("a,b,c\n1,2,3\n")), Confidence::kNone);
}

}  // namespace
}  // namespace auvkit::decode
