// nav.dvl-a50 on the real Water Linked DVL A50 log in shared/data/real/nav (nschang/mr-dvl). Expected values
// from the file, with Python's json module:
//   342 lines (`wc -l`); 22 lines equal to the line before (sum(a == b for a, b in zip(lines, lines[1:])))
//   -> 320 reports; 8 of them with "velocity_valid": false
//   sum of round(time * 1e6) over reports 2..320 = 47763684685 ns (the first report's delta is not applied)
//   first line: vx 0.024685276672244072, vy -0.017715472728013992, vz -0.018469765782356262,
//     fom 0.00018023418670054525, altitude 1.74836266040802, transducer 0 distance 1.864400029182434,
//     rssi 33.67348098754883, nsd 20.222335815429688; second report's time 121.2351303100586 ms
//   last line: vx 0.01882975734770298, altitude 1.4512892961502075, transducer 3 distance 1.534000039100647
#include <gtest/gtest.h>

#include "auvkit/nav.pb.h"
#include "core/time.h"
#include "decode/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

constexpr const char* kFile = "real/nav/dvl-a50_out20210528_straight+turn360.jsonl";

TEST(DvlA50, RealLogGivesOneVelocityPerReportWithBeamsAndDropsRepeatedLines) {
  AUVKIT_REQUIRE_SHARED(path, kFile);
  auto d = test::decode("nav.dvl-a50", test::file_bytes(path),
                        {.sets = {"nav.dvl-a50.start_time=2021-05-28T12:00:00Z"}});
  EXPECT_EQ(d->stats.skipped, 0u);
  ASSERT_EQ(d->count("/nav/dvl"), 320u);
  EXPECT_EQ(d->stats.types.at("velocity"), 320u);
  EXPECT_EQ(d->stats.types.at("duplicate"), 22u);
  EXPECT_EQ(d->stats.ignored, 22u);
  EXPECT_TRUE(d->warnings.empty());

  const uint64_t start = core::parse_time_ns("2021-05-28T12:00:00Z");
  const auto* first = d->messages().front().as<DvlVelocity>();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->stamp_ns(), start);
  EXPECT_DOUBLE_EQ(first->velocity_mps().x(), 0.024685276672244072);
  EXPECT_DOUBLE_EQ(first->velocity_mps().y(), -0.017715472728013992);
  EXPECT_DOUBLE_EQ(first->velocity_mps().z(), -0.018469765782356262);
  EXPECT_DOUBLE_EQ(first->figure_of_merit_mps(), 0.00018023418670054525);
  ASSERT_TRUE(first->has_altitude_m());
  EXPECT_DOUBLE_EQ(first->altitude_m(), 1.74836266040802);
  EXPECT_TRUE(first->velocity_valid());
  EXPECT_EQ(first->lock(), DvlVelocity::LOCK_BOTTOM);
  ASSERT_EQ(first->beams_size(), 4);
  EXPECT_EQ(first->beams(0).id(), 0u);
  EXPECT_DOUBLE_EQ(first->beams(0).velocity_mps(), -0.02904018759727478);
  EXPECT_DOUBLE_EQ(first->beams(0).range_m(), 1.864400029182434);
  EXPECT_DOUBLE_EQ(first->beams(0).rssi_db(), 33.67348098754883);
  EXPECT_DOUBLE_EQ(first->beams(0).nsd_db(), 20.222335815429688);
  EXPECT_TRUE(first->beams(0).valid());
  EXPECT_EQ(first->beams(3).id(), 3u);
  EXPECT_EQ(first->sensor(), "dvl");

  // Report 2 follows report 1 by its own `time`: 121.2351303100586 ms.
  EXPECT_EQ(d->messages()[1].log_time_ns - start, 121235130u);

  const auto* last = d->messages().back().as<DvlVelocity>();
  EXPECT_EQ(last->stamp_ns(), start + 47763684685ull);
  EXPECT_DOUBLE_EQ(last->velocity_mps().x(), 0.01882975734770298);
  EXPECT_DOUBLE_EQ(last->altitude_m(), 1.4512892961502075);
  EXPECT_DOUBLE_EQ(last->beams(3).range_m(), 1.534000039100647);

  int invalid = 0;
  for (const auto& m : d->messages()) {
    const auto* v = m.as<DvlVelocity>();
    if (!v->velocity_valid()) {
      ++invalid;
      EXPECT_EQ(v->lock(), DvlVelocity::LOCK_NONE);
    }
  }
  EXPECT_EQ(invalid, 8);
  ASSERT_EQ(d->sensors.size(), 1u);
  EXPECT_EQ(d->sensors[0].sensor, "dvl");
}

TEST(DvlA50, WithoutStartTimeStampsCountFromTheEpochWithAWarning) {
  AUVKIT_REQUIRE_SHARED(path, kFile);
  auto d = test::decode("nav.dvl-a50", test::file_bytes(path));
  ASSERT_EQ(d->count("/nav/dvl"), 320u);
  EXPECT_EQ(d->messages().front().log_time_ns, 0u);
  EXPECT_EQ(d->messages().back().log_time_ns, 47763684685ull);
  ASSERT_EQ(d->warnings.size(), 1u);
  EXPECT_NE(d->warnings[0].find("nav.dvl-a50.start_time"), std::string::npos) << d->warnings[0];
}

TEST(DvlA50, KeepingDuplicatesWritesEveryLine) {
  AUVKIT_REQUIRE_SHARED(path, kFile);
  auto d =
      test::decode("nav.dvl-a50", test::file_bytes(path), {.sets = {"nav.dvl-a50.drop_duplicates=false"}});
  EXPECT_EQ(d->count("/nav/dvl"), 342u);  // wc -l
}

TEST(DvlA50, TimeOfValidityGivesAbsoluteStampsAndOtherReportTypesAreIgnored) {
  // json_v3 shape (Water Linked TCP API): time_of_validity in microseconds since the Unix epoch.
  const std::string input =
      R"({"time":100.5,"vx":0.1,"vy":0.2,"vz":0.3,"fom":0.002,"altitude":3.5,"covariance":[[1e-6,0,0],[0,2e-6,0],[0,0,3e-6]],)"
      R"("transducers":[{"id":0,"velocity":0.1,"distance":3.7,"rssi":-30.1,"nsd":-90.2,"beam_valid":true}],)"
      R"("velocity_valid":true,"status":0,"time_of_validity":1622203200123456,"format":"json_v3","type":"velocity"})"
      "\n"
      R"({"ts":49.4,"x":12.1,"y":-3.2,"z":1.5,"std":0.4,"roll":0.1,"pitch":0.2,"yaw":91.0,"type":"position_local","status":0,"format":"json_v3"})"
      "\n";
  auto d = test::decode("nav.dvl-a50", input);
  ASSERT_EQ(d->count("/nav/dvl"), 1u);
  EXPECT_EQ(d->messages().front().log_time_ns, 1622203200123456000ull);
  const auto* v = d->messages().front().as<DvlVelocity>();
  ASSERT_EQ(v->velocity_covariance_size(), 9);
  EXPECT_DOUBLE_EQ(v->velocity_covariance(4), 2e-6);
  EXPECT_EQ(d->stats.types.at("position_local"), 1u);
  EXPECT_EQ(d->stats.skipped, 0u);
  EXPECT_TRUE(d->warnings.empty());
}

TEST(DvlA50, BrokenReportsAreSkippedWithTheirLineAndTheRestKept) {
  AUVKIT_REQUIRE_SHARED(path, kFile);
  std::string text = test::text(test::file_bytes(path));
  // Line 3 loses its closing brace; line 5 gets a string where vx should be a number.
  std::vector<size_t> starts{0};
  for (size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\n') starts.push_back(i + 1);
  const size_t brace = text.rfind('}', starts[3] - 1);
  text.erase(brace, 1);
  const size_t vx = text.find("\"vx\":", starts[4] - 1);
  text.insert(vx + 5, "\"x\",\"vx0\":");
  auto d = test::decode("nav.dvl-a50", text);
  EXPECT_EQ(d->stats.skipped, 2u);
  ASSERT_EQ(d->summary.issues().size(), 2u);
  EXPECT_NE(d->summary.issues()[0].what.find("line 3: not valid JSON"), std::string::npos)
      << d->summary.issues()[0].what;
  EXPECT_EQ(d->summary.issues()[0].offset, starts[2]);
  EXPECT_NE(d->summary.issues()[1].what.find("line 5"), std::string::npos) << d->summary.issues()[1].what;
  // Lines 1 and 2 are one report logged twice; line 3 and 5 are gone: 320 - 2 reports remain.
  EXPECT_EQ(d->count("/nav/dvl"), 318u);
}

TEST(DvlA50, BadStartTimeIsAUsageError) {
  EXPECT_THROW(test::decode("nav.dvl-a50", "{}\n", {.sets = {"nav.dvl-a50.start_time=yesterday"}}),
               core::UsageError);
}

}  // namespace
}  // namespace auvkit::decode
