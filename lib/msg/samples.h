// Packing and unpacking auvkit.SampleArray: echo samples stored at the sensor's own width.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

#include "auvkit/common.pb.h"

namespace auvkit::msg {

static_assert(std::endian::native == std::endian::little,
              "SampleArray data is little-endian; add byte swapping");

// Bytes per element; 0 for SAMPLE_FORMAT_UNKNOWN or a value this build does not know.
size_t sample_size(auvkit::SampleFormat format);

// The SampleFormat of a C++ element type.
template <class T>
constexpr auvkit::SampleFormat sample_format_of() {
  if constexpr (std::is_same_v<T, uint8_t>)
    return auvkit::SAMPLE_FORMAT_UINT8;
  else if constexpr (std::is_same_v<T, uint16_t>)
    return auvkit::SAMPLE_FORMAT_UINT16;
  else if constexpr (std::is_same_v<T, uint32_t>)
    return auvkit::SAMPLE_FORMAT_UINT32;
  else if constexpr (std::is_same_v<T, int8_t>)
    return auvkit::SAMPLE_FORMAT_INT8;
  else if constexpr (std::is_same_v<T, int16_t>)
    return auvkit::SAMPLE_FORMAT_INT16;
  else if constexpr (std::is_same_v<T, int32_t>)
    return auvkit::SAMPLE_FORMAT_INT32;
  else if constexpr (std::is_same_v<T, float>)
    return auvkit::SAMPLE_FORMAT_FLOAT32;
  else if constexpr (std::is_same_v<T, double>)
    return auvkit::SAMPLE_FORMAT_FLOAT64;
  else
    static_assert(sizeof(T) == 0, "no SampleFormat for this type");
}

// Sets format and data from `samples`; scale, offset and unit are left as they are.
template <class T>
void set_samples(auvkit::SampleArray& array, std::span<const T> samples) {
  array.set_format(sample_format_of<T>());
  array.mutable_data()->assign(reinterpret_cast<const char*>(samples.data()), samples.size_bytes());
}

// Number of elements; 0 when the format is unknown.
size_t sample_count(const auvkit::SampleArray& array);

// Physical values offset + scale * raw into `out` (resized). Returns false, leaving `out` empty, when the
// format is unknown or the data is not a whole number of elements.
bool sample_values(const auvkit::SampleArray& array, std::vector<float>& out);

}  // namespace auvkit::msg
