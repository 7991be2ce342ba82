#include "core/time.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"

namespace auvkit::core {
namespace {

// Days from 1970-01-01 to y-m-d in the proleptic Gregorian calendar (Howard Hinnant's days_from_civil).
int64_t days_from_civil(int64_t y, unsigned m, unsigned d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<int64_t>(doe) - 719468;
}

void civil_from_days(int64_t z, int& y, unsigned& m, unsigned& d) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const int64_t yy = static_cast<int64_t>(yoe) + era * 400;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  d = doy - (153 * mp + 2) / 5 + 1;
  m = mp < 10 ? mp + 3 : mp - 9;
  y = static_cast<int>(yy + (m <= 2));
}

bool is_leap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

}  // namespace

std::optional<uint64_t> utc_to_ns(int year, int month, int day, int hour, int minute, int second,
                                  uint32_t nanos) {
  static const int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (year < 1970 || month < 1 || month > 12 || day < 1) return std::nullopt;
  int dim = kDays[month - 1] + (month == 2 && is_leap(year));
  if (day > dim || hour < 0 || hour > 23 || minute < 0 || minute > 59 || second < 0 || second > 60 ||
      nanos >= 1000000000u) {
    return std::nullopt;
  }
  int64_t days = days_from_civil(year, static_cast<unsigned>(month), static_cast<unsigned>(day));
  int64_t secs = days * 86400 + hour * 3600 + minute * 60 + second;
  return static_cast<uint64_t>(secs) * 1000000000ull + nanos;
}

std::string format_time_ns(uint64_t stamp_ns) {
  const int64_t secs = static_cast<int64_t>(stamp_ns / 1000000000ull);
  const uint32_t nanos = static_cast<uint32_t>(stamp_ns % 1000000000ull);
  int64_t days = secs / 86400;
  int64_t rem = secs % 86400;
  int y;
  unsigned m, d;
  civil_from_days(days, y, m, d);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02d.%09uZ", y, m, d, static_cast<int>(rem / 3600),
                static_cast<int>(rem / 60 % 60), static_cast<int>(rem % 60), nanos);
  return buf;
}

uint64_t parse_duration_ns(std::string_view text) {
  std::string s(text);
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  std::string unit = end ? std::string(end) : std::string();
  double scale = 0;
  if (unit.empty() || unit == "s") scale = 1e9;
  else if (unit == "ms") scale = 1e6;
  else if (unit == "us") scale = 1e3;
  else if (unit == "ns") scale = 1;
  else if (unit == "m" || unit == "min") scale = 60e9;
  else if (unit == "h") scale = 3600e9;
  if (s.empty() || end == s.c_str() || scale == 0 || !std::isfinite(v) || v < 0) {
    throw UsageError("'" + s + "' is not a duration (examples: 10s, 500ms, 5m, 1h)");
  }
  return static_cast<uint64_t>(std::llround(v * scale));
}

bool is_relative_time(std::string_view text) { return !text.empty() && text[0] == '+'; }

uint64_t parse_time_ns(std::string_view text, std::optional<uint64_t> relative_to) {
  std::string s(text);
  if (is_relative_time(text)) {
    if (!relative_to) throw UsageError("relative time '" + s + "' needs an input with messages");
    return *relative_to + parse_duration_ns(text.substr(1));
  }
  bool all_digits = !s.empty();
  for (char c : s) all_digits &= (c >= '0' && c <= '9');
  if (all_digits) return std::strtoull(s.c_str(), nullptr, 10);
  int y, mo, d, h = 0, mi = 0, sec = 0, consumed = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2d%n", &y, &mo, &d, &consumed) == 3) {
    size_t pos = static_cast<size_t>(consumed);
    uint32_t nanos = 0;
    if (pos < s.size() && (s[pos] == 'T' || s[pos] == ' ')) {
      int n2 = 0;
      if (std::sscanf(s.c_str() + pos + 1, "%2d:%2d:%2d%n", &h, &mi, &sec, &n2) != 3) goto bad;
      pos += 1 + static_cast<size_t>(n2);
      if (pos < s.size() && s[pos] == '.') {
        ++pos;
        uint32_t scale = 100000000;
        while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
          nanos += static_cast<uint32_t>(s[pos] - '0') * scale;
          scale /= 10;
          ++pos;
        }
      }
    }
    if (pos < s.size() && s[pos] == 'Z') ++pos;
    if (pos != s.size()) goto bad;
    if (auto ns = utc_to_ns(y, mo, d, h, mi, sec, nanos)) return *ns;
  }
bad:
  throw UsageError("'" + s +
                   "' is not a time (examples: 1653941638000000000, 2022-05-30T20:13:58.5Z, +90s from the start)");
}

}  // namespace auvkit::core
