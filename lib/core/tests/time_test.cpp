#include <gtest/gtest.h>

#include "core/error.h"
#include "core/time.h"

namespace auvkit::core {
namespace {

TEST(Time, FormatsAndParsesIso8601Utc) {
  // 2022-05-30 20:13:58 UTC = 1653941638 s (date -u -d @1653941638).
  const uint64_t t = 1653941638ull * 1000000000ull + 123456789ull;
  EXPECT_EQ(format_time_ns(t), "2022-05-30T20:13:58.123456789Z");
  EXPECT_EQ(parse_time_ns("2022-05-30T20:13:58.123456789Z"), t);
  EXPECT_EQ(parse_time_ns("2022-05-30 20:13:58.123456789"), t);
  EXPECT_EQ(parse_time_ns("2022-05-30"), 1653868800ull * 1000000000ull);
  EXPECT_EQ(parse_time_ns("1653941638123456789"), t);
  EXPECT_EQ(format_time_ns(0), "1970-01-01T00:00:00.000000000Z");
  // A leap day.
  EXPECT_EQ(parse_time_ns("2024-02-29T00:00:00Z"), 1709164800ull * 1000000000ull);
}

TEST(Time, RelativeTimesNeedAReference) {
  EXPECT_EQ(parse_time_ns("+1.5s", 1000), 1000 + 1500000000ull);
  EXPECT_EQ(parse_time_ns("+2m", 0), 120000000000ull);
  EXPECT_THROW(parse_time_ns("+1s"), UsageError);
}

TEST(Time, RejectsMalformedText) {
  EXPECT_THROW(parse_time_ns("2022-13-01"), UsageError);
  EXPECT_THROW(parse_time_ns("2023-02-29"), UsageError);
  EXPECT_THROW(parse_time_ns("yesterday"), UsageError);
  EXPECT_THROW(parse_time_ns("2022-05-30T20:13"), UsageError);
  EXPECT_THROW(parse_duration_ns("5 parsecs"), UsageError);
  EXPECT_THROW(parse_duration_ns("-3s"), UsageError);
  EXPECT_EQ(parse_duration_ns("500ms"), 500000000ull);
  EXPECT_EQ(parse_duration_ns("1h"), 3600000000000ull);
}

}  // namespace
}  // namespace auvkit::core
