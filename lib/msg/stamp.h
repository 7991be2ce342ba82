// auvkit stamps (uint64 ns since the Unix epoch, UTC) to and from the google.protobuf.Timestamp of the
// Foxglove schemas.
#pragma once

#include <google/protobuf/timestamp.pb.h>

#include <cstdint>

namespace auvkit::msg {

inline void set_timestamp(google::protobuf::Timestamp& t, uint64_t stamp_ns) {
  t.set_seconds(static_cast<int64_t>(stamp_ns / 1'000'000'000));
  t.set_nanos(static_cast<int32_t>(stamp_ns % 1'000'000'000));
}

inline google::protobuf::Timestamp to_timestamp(uint64_t stamp_ns) {
  google::protobuf::Timestamp t;
  set_timestamp(t, stamp_ns);
  return t;
}

// Times before the epoch (negative seconds) clamp to 0: auvkit stamps are unsigned.
inline uint64_t to_stamp_ns(const google::protobuf::Timestamp& t) {
  const int64_t ns = t.seconds() * 1'000'000'000 + t.nanos();
  return ns < 0 ? 0 : static_cast<uint64_t>(ns);
}

}  // namespace auvkit::msg
