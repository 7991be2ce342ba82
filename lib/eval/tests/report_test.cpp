#include "eval/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace auvkit::eval {
namespace {

TEST(ErrorStats, SummarisesAnEvenCountByHand) {
  const std::vector<double> e = {4, 1, 3, 2};
  const ErrorStats s = ErrorStats::of(e);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);                // 10 / 4
  EXPECT_DOUBLE_EQ(s.median, 2.5);              // (2 + 3) / 2
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));     // (16 + 1 + 9 + 4) / 4 = 7.5
  EXPECT_DOUBLE_EQ(s.stddev, std::sqrt(1.25));  // (2.25 + 0.25 + 0.25 + 2.25) / 4
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(ErrorStats, TakesTheMiddleOfAnOddCountAndIsNaNWhenEmpty) {
  const std::vector<double> e = {3, -1, 2};
  EXPECT_DOUBLE_EQ(ErrorStats::of(e).median, 2.0);
  EXPECT_DOUBLE_EQ(ErrorStats::of(e).mean, 4.0 / 3.0);
  const ErrorStats none = ErrorStats::of({});
  EXPECT_EQ(none.count, 0u);
  EXPECT_TRUE(std::isnan(none.rmse));
  EXPECT_TRUE(none.to_json()["rmse"].is_null());
}

TEST(Report, AlignsRowsAndPrintsUndefinedValuesAsNotAvailable) {
  const std::string text = format_rows({row("a.rmse", 0.125, "m"), row("long.metric", std::nan(""))});
  EXPECT_EQ(text, "a.rmse       0.125 m\nlong.metric    n/a\n");
  EXPECT_EQ(format_count(1234567), "1234567");
  EXPECT_TRUE(json_number(std::nan("")).is_null());
  EXPECT_DOUBLE_EQ(ratio(1, 4), 0.25);
  EXPECT_TRUE(std::isnan(ratio(0, 0)));
}

}  // namespace
}  // namespace auvkit::eval
