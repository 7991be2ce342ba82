// The line reader and field parsers every text decoder uses.
#include "decode/text.h"

#include <gtest/gtest.h>

#include "decode/tests/test_util.h"

namespace auvkit::decode {
namespace {

std::vector<Line> all_lines(std::string_view text, size_t max_line, size_t max_read,
                            std::vector<std::string>& texts) {
  const auto b = test::bytes(text);
  test::ShortReadSource src(b, max_read);
  LineReader reader(src, max_line);
  std::vector<Line> out;
  Line l;
  texts.clear();
  while (reader.next(l)) {
    out.push_back(l);
    texts.emplace_back(l.text);
  }
  return out;
}

TEST(LineReader, SplitsLinesWithOffsetsNumbersAndCrLfAcrossShortReads) {
  std::vector<std::string> t;
  const auto lines = all_lines("ab\r\n\ncd\nlast", 64, 3, t);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(t, (std::vector<std::string>{"ab", "", "cd", "last"}));
  EXPECT_EQ(lines[0].offset, 0u);
  EXPECT_EQ(lines[1].offset, 4u);
  EXPECT_EQ(lines[2].offset, 5u);
  EXPECT_EQ(lines[3].offset, 8u);
  EXPECT_EQ(lines[3].number, 4u);
  EXPECT_TRUE(lines[2].terminated);
  EXPECT_FALSE(lines[3].terminated);
}

TEST(LineReader, ALineOverTheLimitComesBackAsOneTooLongLineWithBoundedMemory) {
  std::string text = "short\n" + std::string(100000, 'x') + "\nafter\n" + std::string(5000, 'y');
  std::vector<std::string> t;
  const auto lines = all_lines(text, 1024, 4096, t);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(t[0], "short");
  EXPECT_TRUE(lines[1].too_long);
  EXPECT_EQ(lines[1].offset, 6u);
  EXPECT_EQ(t[2], "after");
  EXPECT_EQ(lines[2].offset, 6u + 100001u);
  EXPECT_EQ(lines[2].number, 3u);
  EXPECT_TRUE(lines[3].too_long);
  EXPECT_FALSE(lines[3].terminated);
}

TEST(LineReader, EmptyInputHasNoLines) {
  std::vector<std::string> t;
  EXPECT_TRUE(all_lines("", 64, 8, t).empty());
}

TEST(TextFields, NumbersAreParsedStrictly) {
  double d;
  EXPECT_TRUE(parse_double(" +0.31 ", d));
  EXPECT_DOUBLE_EQ(d, 0.31);
  EXPECT_TRUE(parse_double("-68.5146746670", d));
  EXPECT_DOUBLE_EQ(d, -68.5146746670);
  EXPECT_FALSE(parse_double("", d));
  EXPECT_FALSE(parse_double("4.8m", d));
  EXPECT_FALSE(parse_double("nan", d));
  EXPECT_FALSE(parse_double("+-1", d));
  int64_t i;
  EXPECT_TRUE(parse_int("-1", i));
  EXPECT_EQ(i, -1);
  EXPECT_FALSE(parse_int("2.0", i));
  std::vector<std::string_view> f;
  split("a;;b", ';', f);
  EXPECT_EQ(f.size(), 3u);
}

TEST(TextFields, UtcTimestampsOfTheLogs) {
  // 2022-05-30T20:13:58Z = 1653941638 s (date -u -d '2022-05-30 20:13:58' +%s).
  EXPECT_EQ(parse_utc_timestamp("2022-05-30 20:13:58.000000"), 1653941638000000000ull);
  EXPECT_EQ(parse_utc_timestamp("2022-05-30T20:13:58.952522Z"), 1653941638952522000ull);
  EXPECT_EQ(parse_utc_timestamp("2022-05-30 20:13:58.1234567891"), 1653941638123456789ull);
  EXPECT_EQ(parse_utc_timestamp("2022-05-30 20:13:58+00:00"), 1653941638000000000ull);
  EXPECT_FALSE(parse_utc_timestamp("2022-05-30 20:13"));
  EXPECT_FALSE(parse_utc_timestamp("2022-02-30 20:13:58"));
  EXPECT_FALSE(parse_utc_timestamp("2022-05-30 20:13:58-04:00"));  // local times are not guessed
  EXPECT_FALSE(parse_utc_timestamp("2022-05-30 20:13:58."));
}

}  // namespace
}  // namespace auvkit::decode
