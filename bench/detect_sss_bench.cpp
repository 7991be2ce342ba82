// Speed of the side-scan thresholding detector and the registration features (docs/detect/sidescan.md).
//   BM_SssDetect/<pings>: both sides (2 x 4096 samples) of a <pings>-ping waterfall window through the
//     whole detector (median filter included); items = pings, so items_per_second = pings per second
//     when every ping is processed once (goal >= 100).
//   BM_SssMedian3, BM_SssMedian5: the 3 x 3 and 5 x 5 medians alone on the same window, and beside them
//     OpenCV's cv::medianBlur called directly (BM_OpenCvMedianBlur/3, /5) on the same pixels.
//   BM_Features: the HAUV feature extractor on a 256-beam x 700-range polar frame.
// Run: build/bench/detect_sss_bench --benchmark_min_time=0.5s
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "detect/image_ops.h"
#include "detect/sonar_features.h"
#include "detect/sss_threshold.h"

namespace {

using namespace auvkit::detect;

constexpr int kSamples = 4096;

// One side: 0.0125 m samples (51 m), 8 m altitude, Rayleigh-like speckle on a seabed falling off with
// range, and a few objects with their shadows.
Image make_side(int pings, unsigned seed) {
  Image im;
  im.resize(pings, kSamples);
  std::mt19937 rng(seed);
  std::exponential_distribution<float> intensity(1.0f);
  for (int r = 0; r < pings; ++r)
    for (int c = 0; c < kSamples; ++c) {
      const float bg = c < 640 ? 0.002f : 0.3f * std::exp(-c / 3000.0f);
      im.at(r, c) = std::min(1.0f, bg * std::sqrt(intensity(rng)));
    }
  for (int k = 0; k < 4; ++k) {
    const int r0 = 20 + k * (pings / 5), c0 = 1200 + 600 * k;
    for (int r = r0; r < std::min(r0 + 10, pings); ++r) {
      for (int c = c0; c < c0 + 30; ++c) im.at(r, c) = std::min(1.0f, im.at(r, c) * 4.0f);
      for (int c = c0 + 30; c < c0 + 200; ++c) im.at(r, c) *= 0.1f;
    }
  }
  return im;
}

void BM_SssDetect(benchmark::State& state) {
  const int pings = static_cast<int>(state.range(0));
  const Image port = make_side(pings, 1), starboard = make_side(pings, 2);
  SidescanGeometry g;
  g.sample_spacing_m = 0.0125;
  g.altitude_m = 8.0;
  g.ping_spacing_m = 0.15;
  SssThresholdDetector det;
  std::vector<SssObject> out;
  size_t found = 0;
  for (auto _ : state) {
    det.detect(port.view(), g, out);
    found = out.size();
    det.detect(starboard.view(), g, out);
    found += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * pings);
  state.counters["objects"] = static_cast<double>(found);
}
BENCHMARK(BM_SssDetect)->Arg(100)->Arg(400)->Unit(benchmark::kMillisecond);

void BM_SssMedian3(benchmark::State& state) {
  const int pings = 400;
  const Image side = make_side(pings, 1);
  Image out;
  std::vector<float> scratch;
  for (auto _ : state) {
    median_filter(side.view(), 3, out, scratch);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * pings);
}
BENCHMARK(BM_SssMedian3)->Unit(benchmark::kMillisecond);

// The 5 x 5 median (the detector's default) alone.
void BM_SssMedian5(benchmark::State& state) {
  const Image side = make_side(400, 1);
  Image out;
  std::vector<float> scratch;
  for (auto _ : state) {
    median_filter(side.view(), 5, out, scratch);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * 400);
}
BENCHMARK(BM_SssMedian5)->Unit(benchmark::kMillisecond);

// OpenCV's cv::medianBlur called directly on the same float image (CV_32F supports windows 3 and 5):
// median_filter() runs it for those windows, so this shows what the wrapping costs. Before it did, the
// same run measured auvkit's own network and per-pixel selection (docs/benchmarks.md).
void BM_OpenCvMedianBlur(benchmark::State& state) {
  const int window = static_cast<int>(state.range(0));
  const Image side = make_side(400, 1);
  const cv::Mat in(side.rows, side.cols, CV_32FC1, const_cast<float*>(side.pixels.data()));
  cv::Mat out;
  for (auto _ : state) {
    cv::medianBlur(in, out, window);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetItemsProcessed(state.iterations() * 400);
}
BENCHMARK(BM_OpenCvMedianBlur)->Arg(3)->Arg(5)->Unit(benchmark::kMillisecond);

void BM_Features(benchmark::State& state) {
  // 700 ranges (rows) x 256 beams (columns), kColumns.
  Image frame;
  frame.resize(700, 256);
  std::mt19937 rng(3);
  std::exponential_distribution<float> intensity(1.0f);
  for (int r = 0; r < 700; ++r)
    for (int c = 0; c < 256; ++c) frame.at(r, c) = std::min(1.0f, 0.05f * std::sqrt(intensity(rng)));
  for (int r = 300; r < 340; ++r)
    for (int c = 80; c < 160; ++c) frame.at(r, c) = 0.7f;
  SonarFeatureExtractor fx;
  std::vector<FeaturePoint> out;
  for (auto _ : state) {
    fx.extract(frame.view(), BeamAxis::kColumns, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points"] = static_cast<double>(out.size());
}
BENCHMARK(BM_Features)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
