#include "decode/text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include "core/time.h"

namespace auvkit::decode {
namespace {

constexpr size_t kReadBlock = size_t{64} << 10;

bool digits(std::string_view s, size_t pos, size_t n, int& out) {
  if (pos + n > s.size()) return false;
  int v = 0;
  for (size_t i = pos; i < pos + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  out = v;
  return true;
}

}  // namespace

LineReader::LineReader(core::ByteSource& source, size_t max_line_bytes)
    : source_(source), max_line_(std::max<size_t>(max_line_bytes, 16)) {
  buffer_.resize(std::min(kReadBlock, max_line_ + kReadBlock + 1));
}

bool LineReader::fill() {
  if (eof_) return false;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buffer_.size()) {
    buffer_.resize(std::min(buffer_.size() * 2, max_line_ + kReadBlock + 1));
    if (end_ == buffer_.size()) return false;  // cannot happen: a full buffer is longer than max_line_
  }
  const size_t n = source_.read(buffer_.data() + end_, buffer_.size() - end_);
  if (n == 0) {
    eof_ = true;
    return false;
  }
  end_ += n;
  return true;
}

bool LineReader::next(Line& line) {
  bool skipping = false;  // inside a line longer than max_line_: its bytes are dropped as they come
  uint64_t skip_offset = 0;
  for (;;) {
    const char* start = buffer_.data() + begin_;
    const size_t avail = end_ - begin_;
    if (!skipping) {
      const void* nl = std::memchr(start + scanned_, '\n', avail - scanned_);
      if (nl) {
        const size_t len = static_cast<size_t>(static_cast<const char*>(nl) - start);
        size_t text_len = len;
        if (text_len > 0 && start[text_len - 1] == '\r') --text_len;
        line = Line{std::string_view(start, text_len), offset_, ++number_, true, false};
        begin_ += len + 1;
        offset_ += len + 1;
        scanned_ = 0;
        return true;
      }
      scanned_ = avail;
      if (avail > max_line_) {
        skipping = true;
        skip_offset = offset_;
        offset_ += avail;
        begin_ = end_ = 0;
        scanned_ = 0;
        continue;
      }
    } else {
      const void* nl = std::memchr(start, '\n', avail);
      if (nl) {
        const size_t len = static_cast<size_t>(static_cast<const char*>(nl) - start);
        begin_ += len + 1;
        offset_ += len + 1;
        line = Line{{}, skip_offset, ++number_, true, true};
        return true;
      }
      offset_ += avail;
      begin_ = end_ = 0;
    }
    if (!fill()) {
      if (skipping) {
        line = Line{{}, skip_offset, ++number_, false, true};
        return true;
      }
      if (end_ > begin_) {
        size_t text_len = end_ - begin_;
        const char* s = buffer_.data() + begin_;
        if (s[text_len - 1] == '\r') --text_len;
        line = Line{std::string_view(s, text_len), offset_, ++number_, false, false};
        offset_ += end_ - begin_;
        begin_ = end_;
        scanned_ = 0;
        return true;
      }
      return false;
    }
  }
}

std::string_view strip_bom(std::string_view s) {
  if (s.size() >= 3 && static_cast<unsigned char>(s[0]) == 0xEF && static_cast<unsigned char>(s[1]) == 0xBB &&
      static_cast<unsigned char>(s[2]) == 0xBF) {
    s.remove_prefix(3);
  }
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool is_blank(std::string_view s) { return trim(s).empty(); }

void split(std::string_view s, char delimiter, std::vector<std::string_view>& fields) {
  fields.clear();
  size_t start = 0;
  for (;;) {
    const size_t pos = s.find(delimiter, start);
    if (pos == std::string_view::npos) {
      fields.push_back(s.substr(start));
      return;
    }
    fields.push_back(s.substr(start, pos - start));
    start = pos + 1;
  }
}

bool parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return false;
  }
  if (s.empty()) return false;
  double v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_int(std::string_view s, int64_t& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return false;
  }
  if (s.empty()) return false;
  int64_t v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return false;
  out = v;
  return true;
}

std::optional<uint64_t> parse_utc_timestamp(std::string_view s) {
  s = trim(s);
  // YYYY-MM-DD?hh:mm:ss
  int year, month, day, hour, minute, second;
  if (s.size() < 19 || !digits(s, 0, 4, year) || s[4] != '-' || !digits(s, 5, 2, month) || s[7] != '-' ||
      !digits(s, 8, 2, day) || (s[10] != ' ' && s[10] != 'T') || !digits(s, 11, 2, hour) || s[13] != ':' ||
      !digits(s, 14, 2, minute) || s[16] != ':' || !digits(s, 17, 2, second)) {
    return std::nullopt;
  }
  size_t pos = 19;
  uint32_t nanos = 0;
  if (pos < s.size() && s[pos] == '.') {
    ++pos;
    const size_t first = pos;
    uint32_t scale = 100000000;
    while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
      nanos += static_cast<uint32_t>(s[pos] - '0') * scale;
      scale /= 10;
      ++pos;
    }
    if (pos == first) return std::nullopt;
  }
  const std::string_view zone = s.substr(pos);
  if (!zone.empty() && zone != "Z" && zone != "+00:00" && zone != "+0000" && zone != "UTC" &&
      zone != " UTC") {
    return std::nullopt;
  }
  return core::utc_to_ns(year, month, day, hour, minute, second, nanos);
}

}  // namespace auvkit::decode
