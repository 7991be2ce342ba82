// Reading text logs a line at a time with bounded memory, and parsing their fields without allocating:
// what every line-based decoder (Hydroblock, DVL JSON, NMEA, CSV) shares.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/io.h"

namespace auvkit::decode {

// One line of a text input, without its "\n" or "\r\n".
struct Line {
  std::string_view text;   // valid until the next LineReader::next()
  uint64_t offset = 0;     // byte offset of the line's first byte in the input
  uint64_t number = 0;     // 1-based line number
  bool terminated = true;  // false for a last line without a newline (a cut-off file, or just no final "\n")
  bool too_long = false;   // longer than the reader's limit: text is empty, the line was skipped whole
};

// Splits a ByteSource into lines. Memory is bounded by max_line_bytes plus one read block, whatever the
// input's length; a longer line comes back as one `too_long` line, so the caller can count it as skipped.
class LineReader {
 public:
  explicit LineReader(core::ByteSource& source, size_t max_line_bytes = size_t{1} << 20);
  // The next line; false at the end of the input.
  bool next(Line& line);
  // Bytes consumed from the source so far.
  uint64_t position() const { return source_.position(); }

 private:
  bool fill();  // reads more; false at end of input
  core::ByteSource& source_;
  size_t max_line_;
  std::vector<char> buffer_;
  size_t begin_ = 0;     // first unreturned byte
  size_t end_ = 0;       // end of valid bytes
  size_t scanned_ = 0;   // bytes after begin_ already searched for '\n'
  uint64_t offset_ = 0;  // input offset of buffer_[begin_]
  uint64_t number_ = 0;
  bool eof_ = false;
};

// Strips a UTF-8 byte order mark.
std::string_view strip_bom(std::string_view s);
std::string_view trim(std::string_view s);
bool is_blank(std::string_view s);

// Splits `s` at every `delimiter` into `fields` (cleared first). "a;;b" gives three fields.
void split(std::string_view s, char delimiter, std::vector<std::string_view>& fields);

// Strict number parsing of a whole field (surrounding spaces and a leading '+' allowed; nothing else).
// NaN and infinities are rejected: no log field means them.
bool parse_double(std::string_view s, double& out);
bool parse_int(std::string_view s, int64_t& out);

// "YYYY-MM-DD hh:mm:ss[.f...]" or with 'T', an optional trailing 'Z' or "+00:00"; UTC. Up to nine
// fractional digits (more are truncated). nullopt when malformed or out of range.
std::optional<uint64_t> parse_utc_timestamp(std::string_view s);

constexpr double kPi = 3.14159265358979323846;
constexpr double deg_to_rad(double deg) { return deg * (kPi / 180.0); }

}  // namespace auvkit::decode
