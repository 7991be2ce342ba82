#include "detect/image_ops.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cstddef>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace auvkit::detect {
namespace {

inline void sort2(float& a, float& b) {
  const float lo = std::min(a, b);
  b = std::max(a, b);
  a = lo;
}

inline float med3(float a, float b, float c) { return std::max(std::min(a, b), std::min(std::max(a, b), c)); }

// 3 x 3 median. Per output row, each column's three vertical neighbours are sorted once into lo/mid/hi;
// the median of the nine is then med3(max(lo), med3(mid), min(hi)) over the three columns (the classic
// exact reduction: the max of the minima, the median of the medians and the min of the maxima bracket
// the 5th value).
void median3(const ImageView& in, Image& out, std::vector<float>& scratch) {
  const int rows = in.rows, cols = in.cols;
  // Columns padded by one on each side (edge replicated).
  const size_t w = static_cast<size_t>(cols) + 2;
  scratch.resize(3 * w);
  float* lo = scratch.data();
  float* mid = lo + w;
  float* hi = mid + w;
  for (int r = 0; r < rows; ++r) {
    const float* a = in.row(std::max(r - 1, 0));
    const float* b = in.row(r);
    const float* c = in.row(std::min(r + 1, rows - 1));
    for (int j = 0; j < cols; ++j) {
      float x = a[j], y = b[j], z = c[j];
      sort2(x, y);
      sort2(y, z);
      sort2(x, y);
      lo[j + 1] = x;
      mid[j + 1] = y;
      hi[j + 1] = z;
    }
    lo[0] = lo[1], mid[0] = mid[1], hi[0] = hi[1];
    lo[cols + 1] = lo[cols], mid[cols + 1] = mid[cols], hi[cols + 1] = hi[cols];
    float* o = out.row(r);
    for (int j = 0; j < cols; ++j) {
      const float max_lo = std::max(std::max(lo[j], lo[j + 1]), lo[j + 2]);
      const float min_hi = std::min(std::min(hi[j], hi[j + 1]), hi[j + 2]);
      const float med_mid = med3(mid[j], mid[j + 1], mid[j + 2]);
      o[j] = med3(max_lo, med_mid, min_hi);
    }
  }
}

void median_generic(const ImageView& in, int window, Image& out) {
  const int h = window / 2;
  std::array<float, 81> v{};
  for (int r = 0; r < in.rows; ++r) {
    float* o = out.row(r);
    for (int c = 0; c < in.cols; ++c) {
      int n = 0;
      for (int dr = -h; dr <= h; ++dr) {
        const float* src = in.row(std::clamp(r + dr, 0, in.rows - 1));
        for (int dc = -h; dc <= h; ++dc) v[n++] = src[std::clamp(c + dc, 0, in.cols - 1)];
      }
      std::nth_element(v.begin(), v.begin() + n / 2, v.begin() + n);
      o[c] = v[n / 2];
    }
  }
}

// Horizontal pass: out(r, c) = whether all (erode) or any (dilate) of in(r, c - k .. c + k) are on,
// outside the image counting as on for `all` and off for `any`.
void horizontal(const Mask& in, int k, bool all, Mask& out) {
  const int cols = in.cols;
  for (int r = 0; r < in.rows; ++r) {
    const uint8_t* s = in.row(r);
    uint8_t* o = out.row(r);
    if (k == 0) {
      std::copy_n(s, cols, o);
      continue;
    }
    // count = on-pixels of the clipped window [c - k, c + k]; for erosion compare with the clipped width.
    int count = 0;
    for (int j = 0; j <= std::min(k, cols - 1); ++j) count += s[j] != 0;
    for (int c = 0; c < cols; ++c) {
      const int lo = std::max(c - k, 0), hi = std::min(c + k, cols - 1);
      o[c] = all ? static_cast<uint8_t>(count == hi - lo + 1) : static_cast<uint8_t>(count > 0);
      if (c + k + 1 < cols) count += s[c + k + 1] != 0;
      if (c - k >= 0) count -= s[c - k] != 0;
    }
  }
}

void vertical(const Mask& in, int k, bool all, Mask& out, std::vector<int32_t>& counts) {
  const int rows = in.rows, cols = in.cols;
  if (k == 0) {
    std::copy(in.pixels.begin(), in.pixels.begin() + static_cast<ptrdiff_t>(rows) * cols, out.pixels.begin());
    return;
  }
  counts.assign(static_cast<size_t>(cols), 0);
  int32_t* cnt = counts.data();
  for (int r = 0; r <= std::min(k, rows - 1); ++r) {
    const uint8_t* s = in.row(r);
    for (int c = 0; c < cols; ++c) cnt[c] += s[c] != 0;
  }
  for (int r = 0; r < rows; ++r) {
    const int lo = std::max(r - k, 0), hi = std::min(r + k, rows - 1);
    const int32_t full = hi - lo + 1;
    uint8_t* o = out.row(r);
    if (all)
      for (int c = 0; c < cols; ++c) o[c] = static_cast<uint8_t>(cnt[c] == full);
    else
      for (int c = 0; c < cols; ++c) o[c] = static_cast<uint8_t>(cnt[c] > 0);
    if (r + k + 1 < rows) {
      const uint8_t* s = in.row(r + k + 1);
      for (int c = 0; c < cols; ++c) cnt[c] += s[c] != 0;
    }
    if (r - k >= 0) {
      const uint8_t* s = in.row(r - k);
      for (int c = 0; c < cols; ++c) cnt[c] -= s[c] != 0;
    }
  }
}

void morph(const Mask& in, int radius_rows, int radius_cols, bool all, Mask& out, MorphScratch& s) {
  assert(&in != &out);
  assert(radius_rows >= 0 && radius_cols >= 0);
  out.resize(in.rows, in.cols);
  s.tmp.resize(in.rows, in.cols);
  if (in.rows == 0 || in.cols == 0) return;
  horizontal(in, radius_cols, all, s.tmp);
  vertical(s.tmp, radius_rows, all, out, s.counts);
}

}  // namespace

void median_filter(const ImageView& in, int window, Image& out, std::vector<float>& scratch) {
  if (window < 1 || window > 9 || window % 2 == 0)
    throw std::invalid_argument("median_filter: window = " + std::to_string(window) +
                                ", must be 1, 3, 5, 7 or 9");
  out.resize(in.rows, in.cols);
  if (in.empty()) return;
  if (window == 1) {
    for (int r = 0; r < in.rows; ++r) std::copy_n(in.row(r), in.cols, out.row(r));
  } else if ((window == 3 || window == 5) && in.rows >= window && in.cols >= window) {
    // OpenCV's vectorised sorting networks: the same filter (borders replicated too; image_ops_test checks
    // it against sorting every window), 4 times faster at 3 x 3 and 85 times at 5 x 5 than ours below.
    const cv::Mat src(in.rows, in.cols, CV_32FC1, const_cast<float*>(in.data),
                      static_cast<std::size_t>(in.stride) * sizeof(float));
    cv::Mat dst(out.rows, out.cols, CV_32FC1, out.pixels.data());
    cv::medianBlur(src, dst, window);
  } else if (window == 3) {
    median3(in, out, scratch);
  } else {
    median_generic(in, window, out);
  }
}

void erode(const Mask& in, int radius_rows, int radius_cols, Mask& out, MorphScratch& scratch) {
  morph(in, radius_rows, radius_cols, true, out, scratch);
}

void dilate(const Mask& in, int radius_rows, int radius_cols, Mask& out, MorphScratch& scratch) {
  morph(in, radius_rows, radius_cols, false, out, scratch);
}

int32_t ComponentLabeler::find(int32_t a) {
  while (parent_[a] != a) {
    parent_[a] = parent_[parent_[a]];
    a = parent_[a];
  }
  return a;
}

void ComponentLabeler::unite(int32_t a, int32_t b) {
  a = find(a);
  b = find(b);
  if (a == b) return;
  // The smaller root wins, so a component's root is its first provisional label.
  if (a < b)
    parent_[b] = a;
  else
    parent_[a] = b;
}

void ComponentLabeler::label(const Mask& mask, int radius, const ImageView& values) {
  assert(radius >= 1);
  assert(values.empty() || (values.rows == mask.rows && values.cols == mask.cols));
  const int rows = mask.rows, cols = mask.cols;
  cols_ = cols;
  labels_.resize(static_cast<size_t>(rows) * static_cast<size_t>(cols));
  // At most one provisional label per pixel: reserving that keeps the steady state allocation-free.
  parent_.reserve(labels_.size() + 1);
  parent_.clear();
  parent_.push_back(0);  // label 0 = background
  components_.clear();
  components_.reserve(1024);  // grows (rarely) past this with the most components seen
  // Pass 1: provisional labels, each pixel joined to its already-visited neighbours within `radius`.
  for (int r = 0; r < rows; ++r) {
    const uint8_t* m = mask.row(r);
    int32_t* lab = labels_.data() + static_cast<size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) {
      if (!m[c]) {
        lab[c] = 0;
        continue;
      }
      int32_t l = 0;
      auto join = [&](int32_t other) {
        if (other == 0) return;
        if (l == 0)
          l = other;
        else if (other != l)
          unite(l, other);
      };
      for (int dr = -radius; dr < 0; ++dr) {
        if (r + dr < 0) continue;
        const int32_t* up = labels_.data() + static_cast<size_t>(r + dr) * cols;
        for (int cc = std::max(c - radius, 0); cc <= std::min(c + radius, cols - 1); ++cc) join(up[cc]);
      }
      for (int cc = std::max(c - radius, 0); cc < c; ++cc) join(lab[cc]);
      if (l == 0) {
        l = static_cast<int32_t>(parent_.size());
        parent_.push_back(l);
      }
      lab[c] = l;
    }
  }
  // Pass 2: final labels (index into components_ + 1) and statistics.
  remap_.reserve(labels_.size() + 1);
  remap_.assign(parent_.size(), 0);
  for (int r = 0; r < rows; ++r) {
    int32_t* lab = labels_.data() + static_cast<size_t>(r) * cols;
    const float* v = values.empty() ? nullptr : values.row(r);
    for (int c = 0; c < cols; ++c) {
      if (lab[c] == 0) continue;
      const int32_t root = find(lab[c]);
      int32_t& idx = remap_[root];
      if (idx == 0) {
        Component comp;
        comp.label = static_cast<int>(components_.size()) + 1;
        comp.row_min = comp.row_max = r;
        comp.col_min = comp.col_max = c;
        components_.push_back(comp);
        idx = comp.label;
      }
      Component& comp = components_[static_cast<size_t>(idx - 1)];
      ++comp.pixels;
      comp.row_max = r;
      comp.col_min = std::min(comp.col_min, c);
      comp.col_max = std::max(comp.col_max, c);
      comp.row_sum += r;
      comp.col_sum += c;
      if (v) comp.value_sum += v[c];
      lab[c] = idx;
    }
  }
}

}  // namespace auvkit::detect
