#include "msg/samples.h"

#include <gtest/gtest.h>

namespace auvkit::msg {
namespace {

TEST(Samples, PacksAtTheSensorWidthAndScalesOnRead) {
  auvkit::SampleArray a;
  const std::vector<uint16_t> raw = {0, 1, 40000, 65535};
  set_samples<uint16_t>(a, raw);
  EXPECT_EQ(a.format(), auvkit::SAMPLE_FORMAT_UINT16);
  EXPECT_EQ(a.data().size(), 8u);
  EXPECT_EQ(sample_count(a), 4u);
  std::vector<float> v;
  ASSERT_TRUE(sample_values(a, v));
  EXPECT_EQ(v, (std::vector<float>{0, 1, 40000, 65535}));  // absent scale = 1
  a.set_scale(0.5);
  a.set_offset(-10);
  ASSERT_TRUE(sample_values(a, v));
  EXPECT_EQ(v, (std::vector<float>{-10, -9.5f, 19990, 32757.5f}));
}

TEST(Samples, ReadsSignedAndFloatFormats) {
  auvkit::SampleArray a;
  const std::vector<int8_t> s8 = {-128, -1, 127};
  set_samples<int8_t>(a, s8);
  std::vector<float> v;
  ASSERT_TRUE(sample_values(a, v));
  EXPECT_EQ(v, (std::vector<float>{-128, -1, 127}));
  const std::vector<double> f64 = {1e-3, -2.5};
  set_samples<double>(a, f64);
  ASSERT_TRUE(sample_values(a, v));
  EXPECT_EQ(v, (std::vector<float>{1e-3f, -2.5f}));
  for (auto f : {auvkit::SAMPLE_FORMAT_UINT8, auvkit::SAMPLE_FORMAT_INT16, auvkit::SAMPLE_FORMAT_UINT32,
                 auvkit::SAMPLE_FORMAT_FLOAT32, auvkit::SAMPLE_FORMAT_FLOAT64}) {
    EXPECT_GT(sample_size(f), 0u) << f;
  }
}

TEST(Samples, RefusesTornDataAndUnknownFormats) {
  auvkit::SampleArray a;
  a.set_format(auvkit::SAMPLE_FORMAT_UINT32);
  a.set_data(std::string(6, '\0'));
  std::vector<float> v = {1};
  EXPECT_FALSE(sample_values(a, v));
  EXPECT_TRUE(v.empty());
  a.set_format(auvkit::SAMPLE_FORMAT_UNKNOWN);
  EXPECT_EQ(sample_count(a), 0u);
  EXPECT_FALSE(sample_values(a, v));
}

}  // namespace
}  // namespace auvkit::msg
