// OpenCV (imgproc CLAHE, features2d SIFT) is this file's only heavy dependency.
#include "vision/features.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"

namespace auvkit::vision {

std::optional<std::string> FeatureOptions::check() const {
  std::ostringstream s;
  if (!(clahe_clip_limit > 0.0)) {
    s << "features.clahe_clip_limit = " << clahe_clip_limit << ", must be > 0";
  } else if (clahe_tiles < 1) {
    s << "features.clahe_tiles = " << clahe_tiles << ", must be >= 1";
  } else if (sift_max_features < 0) {
    s << "features.sift_max_features = " << sift_max_features << ", must be >= 0";
  } else if (!(sift_contrast_threshold > 0.0)) {
    s << "features.sift_contrast_threshold = " << sift_contrast_threshold << ", must be > 0";
  } else if (!(sift_edge_threshold > 1.0)) {
    s << "features.sift_edge_threshold = " << sift_edge_threshold << ", must be > 1";
  } else if (sift_octave_layers < 1) {
    s << "features.sift_octave_layers = " << sift_octave_layers << ", must be >= 1";
  } else {
    return std::nullopt;
  }
  return s.str();
}

Features extract_features(const GreyImageView& image, const FeatureOptions& options) {
  if (auto problem = options.check()) throw core::UsageError("vision: " + *problem);
  if (image.width <= 0 || image.height <= 0 || image.data == nullptr ||
      image.stride_bytes < static_cast<std::size_t>(image.width)) {
    std::ostringstream s;
    s << "vision: grey image " << image.width << "x" << image.height << " with stride " << image.stride_bytes
      << (image.data == nullptr ? " and no data" : "") << " is not a valid 8-bit image view";
    throw core::UsageError(s.str());
  }
  // OpenCV only reads the view; the const_cast is the price of cv::Mat's non-const constructor.
  const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data),
                     image.stride_bytes);
  cv::Mat equalised;
  cv::createCLAHE(options.clahe_clip_limit, cv::Size(options.clahe_tiles, options.clahe_tiles))
      ->apply(grey, equalised);

  auto sift = cv::SIFT::create(options.sift_max_features, options.sift_octave_layers,
                               options.sift_contrast_threshold, options.sift_edge_threshold);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift->detectAndCompute(equalised, cv::noArray(), keypoints, descriptors);

  Features out;
  out.pixels.reserve(keypoints.size());
  out.scales_px.reserve(keypoints.size());
  for (const cv::KeyPoint& k : keypoints) {
    out.pixels.emplace_back(k.pt.x, k.pt.y);
    out.scales_px.push_back(k.size);
  }
  out.descriptors.resize(static_cast<Eigen::Index>(keypoints.size()), descriptors.cols);
  for (int r = 0; r < descriptors.rows; ++r) {
    for (int c = 0; c < descriptors.cols; ++c) out.descriptors(r, c) = descriptors.at<float>(r, c);
  }
  return out;
}

}  // namespace auvkit::vision
