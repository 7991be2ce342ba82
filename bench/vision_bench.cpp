// Two-view camera registration (docs/slam/camera.md) beside OpenCV's own two-view pipeline, on the
// rendered textured plane of lib/vision/tests/rendered_plane.h: 8 pairs of a downward camera 3 m above
// the plane, baselines 0.3-0.7 m, yaw up to 20 deg, roll and pitch up to 3 deg (a seabed or a hull
// patch seen twice). Each benchmark registers all 8 pairs per iteration and reports, besides the time,
// its accuracy against the known poses in the body frame:
//   rot_err_deg / rot_err_max_deg  angle of R_est^T R_true, mean and max over the registered pairs
//   dir_err_deg / dir_err_max_deg  angle between the estimated and true baseline directions
//   failed                         pairs without an answer (rejected, or OpenCV found no pose)
// auvkit: register_views() (CLAHE, SIFT, pose-constrained matching, GRIC homography/essential, two-view
// bundle adjustment), with the navigation prior and without it (image-only matching, no prior check).
// OpenCV: SIFT on the raw image, brute-force 2-NN with the 0.8 ratio test, cv::undistortPoints,
// cv::findEssentialMat (RANSAC, or USAC MAGSAC++) at a 1 px threshold, cv::recoverPose: the pipeline of
// OpenCV's documentation; and its planar route, cv::findHomography + cv::decomposeHomographyMat.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <random>
#include <vector>

#include "rendered_plane.h"

namespace {

using namespace auvkit;
using namespace auvkit::vision::testscene;

struct Pair {
  geo::Pose3 from, to;
  Image a, b;
};

const std::vector<Pair>& pairs() {
  static const std::vector<Pair> p = [] {
    std::vector<Pair> out;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 8; ++i) {
      const double heading = std::numbers::pi * u(rng), length = 0.5 + 0.2 * u(rng);
      Pair q;
      q.from = body_pose(0, 0, 0, 3 * u(rng), 3 * u(rng), 20 * u(rng));
      q.to = body_pose(length * std::cos(heading), length * std::sin(heading), 0.1 * u(rng), 3 * u(rng),
                       3 * u(rng), 20 * u(rng));
      q.a = render(q.from, 0.0, 100 + 2 * i);
      q.b = render(q.to, 0.0, 101 + 2 * i);
      out.push_back(std::move(q));
    }
    return out;
  }();
  return p;
}

struct Answer {
  bool ok = false;
  Eigen::Quaterniond q_from_to;
  Eigen::Vector3d direction;  // unit baseline in the `from` body frame
};

struct Accuracy {
  std::vector<double> rot_deg, dir_deg;
  int failed = 0;
  void add(const Answer& a, const Pair& p) {
    if (!a.ok) {
      ++failed;
      return;
    }
    const geo::Pose3 truth = geo::relative(p.from, p.to);
    rot_deg.push_back(Eigen::AngleAxisd(a.q_from_to.conjugate() * truth.q).angle() / kDeg);
    const double c = std::clamp(a.direction.normalized().dot(truth.p_m.normalized()), -1.0, 1.0);
    dir_deg.push_back(std::acos(c) / kDeg);
  }
  void report(benchmark::State& state) const {
    auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x;
      return v.empty() ? NAN : s / static_cast<double>(v.size());
    };
    auto max = [](const std::vector<double>& v) {
      return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
    };
    state.counters["rot_err_deg"] = mean(rot_deg);
    state.counters["rot_err_max_deg"] = max(rot_deg);
    state.counters["dir_err_deg"] = mean(dir_deg);
    state.counters["dir_err_max_deg"] = max(dir_deg);
    state.counters["failed"] = failed;
  }
};

Answer auvkit_register(const Pair& p, bool with_prior) {
  vision::RegistrationOptions o;
  if (!with_prior) {
    o.use_prior_matching = false;  // image-only matching
    o.max_prior_chi2 = 0.0;        // and no agreement check against the prior
  }
  const auto r =
      vision::register_views(p.a.view(), p.b.view(), camera(), down_camera(), prior_near(p.from, p.to), o);
  Answer a;
  if (!r.accepted()) return a;
  a.ok = true;
  a.q_from_to = r.factor->q_from_to;
  const double az = r.factor->azimuth_rad, el = r.factor->elevation_rad;
  a.direction = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), -std::sin(el));
  return a;
}

// OpenCV's SIFT and ratio-test matches of a pair, undistorted to normalized coordinates.
struct OpenCvMatches {
  std::vector<cv::Point2d> a, b;
};
OpenCvMatches opencv_matches(const Pair& p) {
  static const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  auto mat = [](const Image& img) {
    return cv::Mat(kHeight, kWidth, CV_8UC1, const_cast<std::uint8_t*>(img.bytes.data()), Image::kStride);
  };
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  sift->detectAndCompute(mat(p.a), cv::noArray(), ka, da);
  sift->detectAndCompute(mat(p.b), cv::noArray(), kb, db);
  OpenCvMatches out;
  if (ka.size() < 5 || kb.size() < 5) return out;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(da, db, knn, 2);
  std::vector<cv::Point2d> pa, pb;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.8f * m[1].distance) {
      pa.push_back(ka[static_cast<std::size_t>(m[0].queryIdx)].pt);
      pb.push_back(kb[static_cast<std::size_t>(m[0].trainIdx)].pt);
    }
  }
  if (pa.size() < 5) return out;
  const cv::Matx33d K(kK[0], 0, kK[2], 0, kK[4], kK[5], 0, 0, 1);
  const std::vector<double> D(kD, kD + 5);
  cv::undistortPoints(pa, out.a, K, D);
  cv::undistortPoints(pb, out.b, K, D);
  return out;
}

// OpenCV's (R, t) with x_c2 = R x_c1 + t, as the body-frame answer: camera 2 in camera 1 is R^T with
// position along -R^T t; the camera sits at the body origin.
Answer body_answer(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Matrix3d R21;
  Eigen::Vector3d t21;
  for (int r = 0; r < 3; ++r) {
    t21[r] = t.at<double>(r);
    for (int c = 0; c < 3; ++c) R21(r, c) = R.at<double>(r, c);
  }
  const Eigen::Quaterniond q_bc = down_camera().q_body_sensor;
  const Eigen::Quaterniond q_c1_c2(R21.transpose());
  Answer a;
  a.ok = t21.norm() > 0;
  a.q_from_to = (q_bc * q_c1_c2 * q_bc.conjugate()).normalized();
  a.direction = q_bc * (-(R21.transpose() * t21));
  return a;
}

Answer opencv_essential(const Pair& p, int method) {
  const OpenCvMatches m = opencv_matches(p);
  if (m.a.size() < 5) return {};
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(m.a, m.b, 1.0, cv::Point2d(0, 0), method, 0.999, 1.0 / kK[0], mask);
  if (E.rows != 3 || E.cols != 3) return {};  // several solutions stacked, or none
  cv::Mat R, t;
  if (cv::recoverPose(E, m.a, m.b, R, t, 1.0, cv::Point2d(0, 0), mask) < 5) return {};
  return body_answer(R, t);
}

// OpenCV's planar route, given what OpenCV alone cannot know: that the camera looks at the plane. The
// homography's decompositions that keep the points in front (cv::filterHomographyDecompByVisibleRefpoints)
// are two; the one whose plane normal is nearest the optical axis is kept.
Answer opencv_homography(const Pair& p) {
  const OpenCvMatches m = opencv_matches(p);
  if (m.a.size() < 4) return {};
  cv::Mat mask;
  const cv::Mat H = cv::findHomography(m.a, m.b, cv::RANSAC, 1.0 / kK[0], mask);
  if (H.empty()) return {};
  std::vector<cv::Mat> Rs, ts, ns;
  cv::decomposeHomographyMat(H, cv::Matx33d::eye(), Rs, ts, ns);
  std::vector<cv::Point2f> fa(m.a.begin(), m.a.end()), fb(m.b.begin(), m.b.end());  // it wants floats
  std::vector<int> keep;
  cv::filterHomographyDecompByVisibleRefpoints(Rs, ns, fa, fb, keep, mask);
  int best = -1;
  double best_z = -2;
  for (int i : keep) {
    if (ns[static_cast<std::size_t>(i)].at<double>(2) > best_z) {
      best_z = ns[static_cast<std::size_t>(i)].at<double>(2);
      best = i;
    }
  }
  if (best < 0) return {};
  return body_answer(Rs[static_cast<std::size_t>(best)], ts[static_cast<std::size_t>(best)]);
}

template <typename Register>
void run(benchmark::State& state, Register&& reg) {
  const auto& ps = pairs();
  Accuracy acc;
  bool first = true;
  for (auto _ : state) {
    for (const Pair& p : ps) {
      const Answer a = reg(p);
      if (first) acc.add(a, p);
      benchmark::DoNotOptimize(a);
    }
    first = false;
  }
  acc.report(state);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(ps.size()));
}

void BM_Auvkit_RegisterWithPrior(benchmark::State& state) {
  run(state, [](const Pair& p) { return auvkit_register(p, true); });
}
void BM_Auvkit_RegisterImageOnly(benchmark::State& state) {
  run(state, [](const Pair& p) { return auvkit_register(p, false); });
}
void BM_OpenCv_EssentialRansac(benchmark::State& state) {
  run(state, [](const Pair& p) { return opencv_essential(p, cv::RANSAC); });
}
void BM_OpenCv_EssentialMagsac(benchmark::State& state) {
  run(state, [](const Pair& p) { return opencv_essential(p, cv::USAC_MAGSAC); });
}
void BM_OpenCv_HomographyDecomposition(benchmark::State& state) {
  run(state, [](const Pair& p) { return opencv_homography(p); });
}

BENCHMARK(BM_Auvkit_RegisterWithPrior)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Auvkit_RegisterImageOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCv_EssentialRansac)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCv_EssentialMagsac)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCv_HomographyDecomposition)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
