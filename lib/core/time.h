// Times at the user's edge: auvkit stamps are uint64 nanoseconds since the Unix epoch, UTC.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace auvkit::core {

// "2022-05-30T20:13:58.123456789Z".
std::string format_time_ns(uint64_t stamp_ns);

// A duration: "10", "10s", "2.5s", "500ms", "5m", "1h", "100us", "100ns". Throws UsageError.
uint64_t parse_duration_ns(std::string_view text);

// A time given by a user, one of:
//   1653941638000000000            nanoseconds since the epoch
//   2022-05-30T20:13:58[.fff][Z]   ISO 8601 UTC ('T' or ' ' between date and time)
//   +90s, +1.5m                    relative to `relative_to` (the first message of the input)
// Throws UsageError naming the text. A relative time without a reference is an error too.
uint64_t parse_time_ns(std::string_view text, std::optional<uint64_t> relative_to = std::nullopt);
bool is_relative_time(std::string_view text);

// Civil UTC date and time to ns since the epoch; nullopt when the fields are out of range.
std::optional<uint64_t> utc_to_ns(int year, int month, int day, int hour, int minute, int second,
                                  uint32_t nanos);

}  // namespace auvkit::core
