// Keypoints and descriptors of one grey image: CLAHE (contrast-limited adaptive histogram equalisation,
// which evens out the strong vignetting and backscatter of underwater light) then SIFT (OpenCV).
// Keypoints stay in distorted pixel coordinates; the camera model undistorts them (undistorting points
// is exact and cheaper than resampling the image).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace auvkit::vision {

// A view of an 8-bit grey image that someone else owns (a foxglove.RawImage mono8: width, height, step,
// bytes). Row r starts at data + r * stride_bytes.
struct GreyImageView {
  int width = 0;
  int height = 0;
  std::size_t stride_bytes = 0;
  const std::uint8_t* data = nullptr;
};

struct FeatureOptions {
  double clahe_clip_limit = 2.0;  // CLAHE contrast limit (OpenCV clipLimit), dimensionless; default 2.0
  int clahe_tiles = 8;            // CLAHE tile grid, tiles per side; default 8
  int sift_max_features = 1500;   // keep the strongest N keypoints (0 = all); default 1500
  double sift_contrast_threshold = 0.02;  // SIFT DoG contrast threshold (OpenCV's default 0.04 is tuned
                                          // for bright, contrasty scenes; underwater images are flat);
                                          // default 0.02
  double sift_edge_threshold = 10.0;      // SIFT edge-response threshold; default 10
  int sift_octave_layers = 3;             // SIFT layers per octave; default 3

  std::optional<std::string> check() const;
};

struct Features {
  std::vector<Eigen::Vector2d> pixels;  // keypoint positions, distorted pixels
  std::vector<float> scales_px;         // keypoint sizes, pixels
  // One row per keypoint, 128 floats (SIFT).
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> descriptors;
  std::size_t size() const { return pixels.size(); }
};

// CLAHE then SIFT. Throws core::UsageError for an invalid view (non-positive size, stride < width, null
// data) or invalid options.
Features extract_features(const GreyImageView& image, const FeatureOptions& options);

}  // namespace auvkit::vision
