#include "msg/samples.h"

namespace auvkit::msg {
namespace {

template <class T>
void convert(const std::string& data, double scale, double offset, std::vector<float>& out) {
  const size_t n = data.size() / sizeof(T);
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    T raw;
    std::memcpy(&raw, data.data() + i * sizeof(T), sizeof(T));  // data need not be aligned
    out[i] = static_cast<float>(offset + scale * static_cast<double>(raw));
  }
}

}  // namespace

size_t sample_size(auvkit::SampleFormat format) {
  switch (format) {
    case auvkit::SAMPLE_FORMAT_UINT8:
    case auvkit::SAMPLE_FORMAT_INT8:
      return 1;
    case auvkit::SAMPLE_FORMAT_UINT16:
    case auvkit::SAMPLE_FORMAT_INT16:
      return 2;
    case auvkit::SAMPLE_FORMAT_UINT32:
    case auvkit::SAMPLE_FORMAT_INT32:
    case auvkit::SAMPLE_FORMAT_FLOAT32:
      return 4;
    case auvkit::SAMPLE_FORMAT_FLOAT64:
      return 8;
    default:
      return 0;
  }
}

size_t sample_count(const auvkit::SampleArray& array) {
  const size_t size = sample_size(array.format());
  return size == 0 ? 0 : array.data().size() / size;
}

bool sample_values(const auvkit::SampleArray& array, std::vector<float>& out) {
  out.clear();
  const size_t size = sample_size(array.format());
  if (size == 0 || array.data().size() % size != 0) return false;
  const double scale = array.has_scale() ? array.scale() : 1.0;
  const double offset = array.offset();
  const std::string& d = array.data();
  switch (array.format()) {
    case auvkit::SAMPLE_FORMAT_UINT8:
      convert<uint8_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_INT8:
      convert<int8_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_UINT16:
      convert<uint16_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_INT16:
      convert<int16_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_UINT32:
      convert<uint32_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_INT32:
      convert<int32_t>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_FLOAT32:
      convert<float>(d, scale, offset, out);
      break;
    case auvkit::SAMPLE_FORMAT_FLOAT64:
      convert<double>(d, scale, offset, out);
      break;
    default:
      return false;
  }
  return true;
}

}  // namespace auvkit::msg
