// Test helper: fills every field of any message with non-default values through reflection, so a test
// over all schemas exercises every field number and wire type.
#pragma once

#include <google/protobuf/message.h>

#include <cstdint>

namespace auvkit::msg::testing {

// Every singular field set, every repeated field given two elements, every sub-message filled in
// turn (Timestamp and Duration within their valid ranges). Values depend on `seed`.
void fill_all_fields(google::protobuf::Message& msg, uint32_t seed);

}  // namespace auvkit::msg::testing
