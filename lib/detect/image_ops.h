// Image operations the detectors share: median filter, binary erosion and dilation with a rectangle,
// connected components with their statistics. All write into caller-kept outputs and scratch
// (Image / Mask / ComponentLabeler members reused between calls), so that once they have grown to the
// largest image seen they never allocate.
//
// Masks are uint8 images (0 = off, 1 = on), row-major without padding, the same shape as the image they
// were made from.
#pragma once

#include <cstdint>
#include <vector>

#include "detect/image.h"

namespace auvkit::detect {

struct Mask {
  std::vector<uint8_t> pixels;
  int rows = 0;
  int cols = 0;

  // Keeps the allocation when the size shrinks or stays; contents are unspecified after a resize.
  void resize(int r, int c) {
    rows = r;
    cols = c;
    pixels.resize(static_cast<size_t>(r) * static_cast<size_t>(c));
  }
  uint8_t* row(int r) { return pixels.data() + static_cast<size_t>(r) * cols; }
  const uint8_t* row(int r) const { return pixels.data() + static_cast<size_t>(r) * cols; }
  uint8_t at(int r, int c) const { return pixels[static_cast<size_t>(r) * cols + c]; }
  uint8_t& at(int r, int c) { return pixels[static_cast<size_t>(r) * cols + c]; }
};

// Median over a window x window square (window odd, 1..9; 1 copies). Borders replicate the edge pixels.
// 3 x 3 and 5 x 5 run OpenCV's cv::medianBlur (vectorised sorting networks; docs/benchmarks.md). Images
// smaller than the window, and 3 x 3 there, use the exact network of column-sorted triples (median of: max
// of the minima, median of the medians, min of the maxima); 7 x 7 and 9 x 9 select per pixel (slow: for
// small images). `out` is resized to the input's shape and must not alias it; `scratch` is reused.
void median_filter(const ImageView& in, int window, Image& out, std::vector<float>& scratch);

// Scratch for erode() / dilate().
struct MorphScratch {
  Mask tmp;
  std::vector<int32_t> counts;
};

// Binary erosion / dilation with a (2 * radius_rows + 1) x (2 * radius_cols + 1) rectangle, done as two
// separable running-count passes (cost independent of the radius). Pixels outside the image count as on
// for erosion (it does not eat the image edge) and as off for dilation. `out` may not alias `in`.
void erode(const Mask& in, int radius_rows, int radius_cols, Mask& out, MorphScratch& scratch);
void dilate(const Mask& in, int radius_rows, int radius_cols, Mask& out, MorphScratch& scratch);

// One connected component's statistics. Rows and columns are pixel indices of the labelled mask.
struct Component {
  int label = 0;  // 1-based, as in ComponentLabeler::labels()
  int pixels = 0;
  int row_min = 0, row_max = 0, col_min = 0, col_max = 0;  // inclusive box
  double row_sum = 0, col_sum = 0;                         // for the centroid
  double value_sum = 0;                                    // of the `values` image, if given

  double row_centroid() const { return pixels > 0 ? row_sum / pixels : 0; }
  double col_centroid() const { return pixels > 0 ? col_sum / pixels : 0; }
  double mean_value() const { return pixels > 0 ? value_sum / pixels : 0; }
};

// Labels the on-pixels of a mask: two pixels are connected when they are within `radius` pixels of each
// other in both row and column (radius 1 = 8-connectivity; larger radii join nearby blobs, as a
// clustering of sparse points). Union-find over the raster, then one pass for the statistics.
class ComponentLabeler {
 public:
  // Labels `mask` and fills components() (in order of first pixel in raster order). When `values` is
  // non-empty (same shape as the mask) each component also sums it over its pixels.
  void label(const Mask& mask, int radius = 1, const ImageView& values = {});

  const std::vector<Component>& components() const { return components_; }
  // Per pixel: the index into components() + 1, or 0 for off-pixels. Same shape as the mask.
  const std::vector<int32_t>& labels() const { return labels_; }
  int label_at(int r, int c) const { return labels_[static_cast<size_t>(r) * cols_ + c]; }

 private:
  int32_t find(int32_t a);
  void unite(int32_t a, int32_t b);

  int cols_ = 0;
  std::vector<int32_t> labels_;
  std::vector<int32_t> parent_;
  std::vector<int32_t> remap_;
  std::vector<Component> components_;
};

}  // namespace auvkit::detect
