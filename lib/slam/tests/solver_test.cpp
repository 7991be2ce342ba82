// The Ceres back end on graphs whose answer is known by construction: noise-free measurements of a known
// trajectory must be met exactly from a perturbed start; the cost must be r^T Omega r for full matrices;
// covariances must equal the measurement covariance where the linearisation is exact; GNC must find the
// loop closures that were made wrong on purpose.
#include "slam/solver.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <set>

#include "core/error.h"
#include "posegraph/information.h"

namespace auvkit::slam {
namespace {

using posegraph::EdgeKind;
using posegraph::Key;
using posegraph::PoseGraph;

geo::Pose3 pose3(double x, double y, double z, double roll, double pitch, double yaw) {
  geo::Pose3 T;
  T.q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  T.p_m = Eigen::Vector3d(x, y, z);
  return T;
}

// A random symmetric positive definite matrix with strong off-diagonal terms.
Eigen::MatrixXd random_information(int n, std::mt19937& rng, double scale = 100.0) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = g(rng);
  return scale * (A * A.transpose() / n + 0.2 * Eigen::MatrixXd::Identity(n, n));
}

// A square-ish loop of poses with odometry and a few loop closures, all measured without noise.
PoseGraph loop_graph(posegraph::Dimension dim, int n, std::vector<geo::Pose3>& truth, std::mt19937& rng) {
  PoseGraph g(dim);
  const bool planar = dim == posegraph::Dimension::k2;
  truth.clear();
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    truth.push_back(planar ? posegraph::planar_pose(20 * std::cos(a), 15 * std::sin(a), a + M_PI / 2)
                           : pose3(20 * std::cos(a), 15 * std::sin(a), 5 + 2 * std::sin(3 * a),
                                   0.1 * std::sin(a), 0.05 * std::cos(2 * a), a + M_PI / 2));
    g.add_pose({i, truth.back(), false, std::nullopt});
  }
  const int d = planar ? 3 : 6;
  auto add = [&](int i, int j, EdgeKind kind) {
    g.edges.push_back({i, j, geo::relative(truth[i], truth[j]), random_information(d, rng), kind, {}});
  };
  for (int i = 0; i + 1 < n; ++i) add(i, i + 1, EdgeKind::kOdometry);
  for (int i = 0; i + n / 2 < n; i += 3) add(i, i + n / 2, EdgeKind::kLoopClosure);
  add(n - 1, 0, EdgeKind::kLoopClosure);
  return g;
}

void perturb(PoseGraph& g, std::mt19937& rng, double sigma_m, double sigma_rad) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t i = 1; i < g.poses().size(); ++i) {
    auto& T = g.poses()[i].T_world_body;
    if (g.planar()) {
      T = posegraph::planar_pose(T.p_m.x() + sigma_m * n(rng), T.p_m.y() + sigma_m * n(rng),
                                 posegraph::yaw_of(T.q) + sigma_rad * n(rng));
    } else {
      T.p_m += sigma_m * Eigen::Vector3d(n(rng), n(rng), n(rng));
      T.q = (T.q * Eigen::Quaterniond(Eigen::AngleAxisd(
                       sigma_rad * std::abs(n(rng)), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())))
                .normalized();
    }
  }
}

double max_pose_error(const PoseGraph& g, const std::vector<geo::Pose3>& truth, double& max_angle) {
  double max_t = 0.0;
  max_angle = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto& T = g.poses()[i].T_world_body;
    max_t = std::max(max_t, (T.p_m - truth[i].p_m).norm());
    max_angle = std::max(max_angle, T.q.angularDistance(truth[i].q));
  }
  return max_t;
}

// r^T Omega r of a relative edge with the residual of graph.h, computed here independently of Ceres.
double edge_chi2(const PoseGraph& g, const posegraph::RelativePoseEdge& e) {
  const auto& a = g.find_pose(e.from)->T_world_body;
  const auto& b = g.find_pose(e.to)->T_world_body;
  if (g.planar()) {
    const double ta = posegraph::yaw_of(a.q), tb = posegraph::yaw_of(b.q);
    const Eigen::Rotation2Dd Ra(ta);
    Eigen::Vector3d r;
    r.head<2>() = Ra.inverse() * (b.p_m - a.p_m).head<2>() - e.T_from_to.p_m.head<2>();
    r[2] = std::remainder(tb - ta - posegraph::yaw_of(e.T_from_to.q), 2 * M_PI);
    return r.dot(e.information * r);
  }
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = a.q.conjugate() * (b.p_m - a.p_m) - e.T_from_to.p_m;
  r.tail<3>() = 2.0 * (e.T_from_to.q.conjugate() * a.q.conjugate() * b.q).vec();
  return r.dot(e.information * r);
}

class SolverOnLoops : public ::testing::TestWithParam<posegraph::Dimension> {};

TEST_P(SolverOnLoops, NoiseFreeMeasurementsAreMetExactly) {
  std::mt19937 rng(7);
  std::vector<geo::Pose3> truth;
  PoseGraph g = loop_graph(GetParam(), 60, truth, rng);
  perturb(g, rng, 0.5, 0.05);
  const SolveReport report = optimize(g);
  EXPECT_TRUE(report.converged) << report.termination;
  EXPECT_GT(report.initial_cost, 1.0);
  EXPECT_LT(report.final_cost, 1e-12);
  double angle = 0.0;
  EXPECT_LT(max_pose_error(g, truth, angle), 1e-6);
  EXPECT_LT(angle, 1e-7);
  ASSERT_EQ(report.anchored.size(), 1u);
  EXPECT_EQ(report.anchored[0], 0);
}

// The initial cost Ceres reports must be 1/2 sum r^T Omega r with the full (non-diagonal) matrices: a
// whitening by the lower Cholesky factor would give r^T L L^T r instead, which differs here.
TEST_P(SolverOnLoops, CostIsTheFullInformationQuadraticForm) {
  std::mt19937 rng(11);
  std::vector<geo::Pose3> truth;
  PoseGraph g = loop_graph(GetParam(), 30, truth, rng);
  perturb(g, rng, 0.3, 0.03);
  double chi2 = 0.0;
  double chi2_lower = 0.0;
  for (const auto& e : g.edges) {
    chi2 += edge_chi2(g, e);
    // What the lower factor would give, to show the test can tell the two apart.
    Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(e.information).matrixL();
    posegraph::RelativePoseEdge swapped = e;
    swapped.information = L.transpose() * L;  // |L r|^2
    chi2_lower += edge_chi2(g, swapped);
  }
  SolverOptions options;
  options.max_iterations = 1;
  const SolveReport report = optimize(g, options);
  EXPECT_NEAR(report.initial_cost, 0.5 * chi2, 1e-9 * chi2);
  EXPECT_GT(std::abs(chi2_lower - chi2), 1e-3 * chi2);
}

// One edge from the fixed anchor at the identity: at the optimum the residual is linear in the body-frame
// perturbation, so the marginal covariance of the second pose is exactly Omega^-1.
TEST_P(SolverOnLoops, CovarianceOfOneEdgeIsTheMeasurementCovariance) {
  std::mt19937 rng(3);
  const bool planar = GetParam() == posegraph::Dimension::k2;
  PoseGraph g(GetParam());
  const geo::Pose3 z =
      planar ? posegraph::planar_pose(3.0, -1.0, 0.4) : pose3(3.0, -1.0, 2.0, 0.1, -0.2, 0.4);
  g.add_pose({10, geo::Pose3::identity(), true, std::nullopt});
  g.add_pose({11, z, false, std::nullopt});
  const Eigen::MatrixXd information = random_information(planar ? 3 : 6, rng);
  g.edges.push_back({10, 11, z, information, EdgeKind::kOdometry, {}});
  SolverOptions options;
  options.covariances = true;
  const SolveReport report = optimize(g, options);
  ASSERT_EQ(report.pose_covariances.size(), 2u);
  EXPECT_EQ(report.pose_covariances[1].id, 11);
  const Eigen::MatrixXd expected = information.inverse();
  EXPECT_LT((report.pose_covariances[1].covariance - expected).cwiseAbs().maxCoeff(),
            1e-9 * expected.cwiseAbs().maxCoeff())
      << report.pose_covariances[1].covariance << "\nexpected\n"
      << expected;
  EXPECT_LT(report.pose_covariances[0].covariance.cwiseAbs().maxCoeff(), 1e-15);  // the anchor
}

// Loop closures made wrong on purpose (random poses) are found by GNC; the genuine ones are kept.
TEST_P(SolverOnLoops, GncRejectsTheWrongLoopClosures) {
  std::mt19937 rng(5);
  std::vector<geo::Pose3> truth;
  PoseGraph g = loop_graph(GetParam(), 90, truth, rng);
  const bool planar = g.planar();
  // Measurement noise as the information says: odometry 3 mm / 3 mrad per step, loop closures 5 cm / 0.05 rad
  // (place recognition is less precise than dead reckoning over one step).
  std::normal_distribution<double> n(0.0, 1.0);
  for (auto& e : g.edges) {
    const double sigma = e.kind == EdgeKind::kOdometry ? 0.003 : 0.05;
    e.information =
        (planar ? Eigen::MatrixXd::Identity(3, 3) : Eigen::MatrixXd::Identity(6, 6)) / (sigma * sigma);
    if (planar) {
      e.T_from_to =
          posegraph::planar_pose(e.T_from_to.p_m.x() + sigma * n(rng), e.T_from_to.p_m.y() + sigma * n(rng),
                                 posegraph::yaw_of(e.T_from_to.q) + sigma * n(rng));
    } else {
      e.T_from_to.p_m += sigma * Eigen::Vector3d(n(rng), n(rng), n(rng));
      e.T_from_to.q =
          (e.T_from_to.q * Eigen::Quaterniond(Eigen::AngleAxisd(
                               sigma * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())))
              .normalized();
    }
  }
  const Eigen::MatrixXd loop_information = g.edges.back().information;
  std::set<std::size_t> wrong;
  std::uniform_int_distribution<int> pick(0, 89);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int k = 0; k < 8; ++k) {
    int i = pick(rng), j = pick(rng);
    if (std::abs(i - j) < 2) j = (i + 45) % 90;
    const geo::Pose3 bogus = planar ? posegraph::planar_pose(u(rng), u(rng), u(rng) / 4)
                                    : pose3(u(rng), u(rng), u(rng), 0.1 * u(rng), 0.1 * u(rng), u(rng) / 4);
    wrong.insert(g.edges.size());
    g.edges.push_back({i, j, bogus, loop_information, EdgeKind::kLoopClosure, {}});
  }
  PoseGraph plain = g;
  SolverOptions options;
  options.gnc.enabled = true;
  const SolveReport report = optimize(g, options);
  const std::set<std::size_t> rejected(report.rejected_loop_closures.begin(),
                                       report.rejected_loop_closures.end());
  EXPECT_EQ(rejected, wrong);
  double angle = 0.0;
  EXPECT_LT(max_pose_error(g, truth, angle), 0.3);
  // Without GNC the wrong closures pull the trajectory far off.
  optimize(plain);
  EXPECT_GT(max_pose_error(plain, truth, angle), 1.0);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, SolverOnLoops,
                         ::testing::Values(posegraph::Dimension::k2, posegraph::Dimension::k3),
                         [](const auto& info) {
                           return info.param == posegraph::Dimension::k2 ? "Planar" : "Spatial";
                         });

// The HAUV factor set on a 3-D chain: odometry that drifts, plus depth, roll/pitch, absolute position,
// 3-DOF planar (sonar) and 5-DOF camera constraints and a landmark, all noise-free against the truth. The
// absolute and loop factors must pull a perturbed start back onto the truth.
TEST(Solver, HullInspectionFactorsAreMetExactly) {
  std::mt19937 rng(21);
  PoseGraph g(posegraph::Dimension::k3);
  std::vector<geo::Pose3> truth;
  for (int i = 0; i < 12; ++i) {
    truth.push_back(pose3(2.0 * i, 0.5 * std::sin(i), 3.0 + 0.2 * i, 0.05 * std::sin(i), 0.03 * i, 0.1 * i));
    g.add_pose({i, truth.back(), false, std::nullopt});
  }
  for (int i = 0; i + 1 < 12; ++i) {
    g.edges.push_back({i,
                       i + 1,
                       geo::relative(truth[i], truth[i + 1]),
                       random_information(6, rng),
                       EdgeKind::kOdometry,
                       {}});
  }
  for (int i = 0; i < 12; ++i) {
    g.depths.push_back({i, truth[i].p_m.z(), 0.05, {}});
    const Eigen::Matrix3d R = truth[i].q.toRotationMatrix();
    g.roll_pitch.push_back(
        {i, std::atan2(R(2, 1), R(2, 2)), std::asin(-R(2, 0)), random_information(2, rng), {}});
  }
  g.positions.push_back({0, truth[0].p_m, random_information(3, rng), false, {}});
  g.positions.push_back({11, truth[11].p_m, random_information(3, rng), true, {}});
  auto planar_of = [&](int a, int b) {
    const double ya = std::atan2(truth[a].q.toRotationMatrix()(1, 0), truth[a].q.toRotationMatrix()(0, 0));
    const double yb = std::atan2(truth[b].q.toRotationMatrix()(1, 0), truth[b].q.toRotationMatrix()(0, 0));
    const Eigen::Vector2d d = Eigen::Rotation2Dd(ya).inverse() * (truth[b].p_m - truth[a].p_m).head<2>();
    return posegraph::PlanarFactor{a,
                                   b,
                                   d.x(),
                                   d.y(),
                                   std::remainder(yb - ya, 2 * M_PI),
                                   random_information(3, rng),
                                   EdgeKind::kLoopClosure,
                                   {}};
  };
  g.planar_constraints.push_back(planar_of(1, 9));
  g.planar_constraints.push_back(planar_of(3, 10));
  auto camera_of = [&](int a, int b) {
    const geo::Pose3 T = geo::relative(truth[a], truth[b]);
    const Eigen::Vector3d t = T.p_m;
    posegraph::CameraFactor f;
    f.from = a;
    f.to = b;
    f.azimuth_rad = std::atan2(t.y(), t.x());
    f.elevation_rad = std::atan2(-t.z(), std::hypot(t.x(), t.y()));
    f.q_from_to = T.q;
    f.information = random_information(5, rng);
    return f;
  };
  g.camera_constraints.push_back(camera_of(0, 6));
  g.camera_constraints.push_back(camera_of(2, 11));
  const Eigen::Vector3d landmark(8.0, 4.0, 9.0);
  g.add_landmark({500, landmark + Eigen::Vector3d(1, -1, 0.5)});
  for (int i : {2, 5, 8}) {
    g.observations.push_back({i, 500, truth[i].inverse() * landmark, random_information(3, rng), {}});
  }
  perturb(g, rng, 0.3, 0.03);
  const SolveReport report = optimize(g);
  EXPECT_TRUE(report.anchored.empty());  // the absolute positions fix the gauge
  EXPECT_LT(report.final_cost, 1e-14);
  double angle = 0.0;
  EXPECT_LT(max_pose_error(g, truth, angle), 1e-6);
  EXPECT_LT(angle, 1e-7);
  EXPECT_LT((g.find_landmark(500)->p_world_m - landmark).norm(), 1e-6);
}

TEST(Solver, PlanarLandmarksAreLocated) {
  std::mt19937 rng(2);
  PoseGraph g(posegraph::Dimension::k2);
  std::vector<geo::Pose3> truth;
  for (int i = 0; i < 10; ++i) {
    truth.push_back(posegraph::planar_pose(i * 1.5, 0.2 * i * i, 0.15 * i));
    g.add_pose({i, truth.back(), i == 0, std::nullopt});
    if (i)
      g.edges.push_back({i - 1,
                         i,
                         geo::relative(truth[i - 1], truth[i]),
                         random_information(3, rng),
                         EdgeKind::kOdometry,
                         {}});
  }
  const std::vector<Eigen::Vector3d> marks = {{3, 5, 0}, {10, -4, 0}};
  for (std::size_t m = 0; m < marks.size(); ++m) {
    g.add_landmark({100 + static_cast<Key>(m), Eigen::Vector3d(0, 0, 0)});
    for (int i = 0; i < 10; i += 2) {
      g.observations.push_back(
          {i, 100 + static_cast<Key>(m), truth[i].inverse() * marks[m], random_information(3, rng), {}});
    }
  }
  perturb(g, rng, 0.2, 0.02);
  SolverOptions options;
  options.covariances = true;
  const SolveReport report = optimize(g, options);
  EXPECT_LT(report.final_cost, 1e-14);
  for (std::size_t m = 0; m < marks.size(); ++m) {
    EXPECT_LT((g.find_landmark(100 + static_cast<Key>(m))->p_world_m - marks[m]).norm(), 1e-6);
  }
  ASSERT_EQ(report.landmark_covariances.size(), 2u);
  EXPECT_GT(report.landmark_covariances[0].covariance(0, 0), 0.0);
  EXPECT_EQ(report.landmark_covariances[0].covariance(2, 2), 0.0);
}

TEST(Solver, AnUnconstrainedPoseIsNamed) {
  PoseGraph g(posegraph::Dimension::k2);
  g.add_pose({0, posegraph::planar_pose(0, 0, 0), false, std::nullopt});
  g.add_pose({1, posegraph::planar_pose(1, 0, 0), false, std::nullopt});
  g.add_pose({7, posegraph::planar_pose(5, 0, 0), false, std::nullopt});
  g.add_pose({8, posegraph::planar_pose(6, 0, 0), false, std::nullopt});
  g.edges.push_back(
      {0, 1, posegraph::planar_pose(1, 0, 0), Eigen::Matrix3d::Identity(), EdgeKind::kOdometry, {}});
  g.edges.push_back(
      {7, 8, posegraph::planar_pose(1, 0, 0), Eigen::Matrix3d::Identity(), EdgeKind::kOdometry, {}});
  EXPECT_EQ(unconstrained_poses(g), (std::vector<Key>{7, 8}));
  try {
    optimize(g);
    FAIL() << "expected an error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("7, 8"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unconstrained"), std::string::npos) << e.what();
  }
  // A prior fixes the gauge instead of the first pose: then 0 and 1 are the loose ones.
  g.priors.push_back({7, posegraph::planar_pose(5, 0, 0), Eigen::Matrix3d::Identity(), {}});
  EXPECT_EQ(unconstrained_poses(g), (std::vector<Key>{0, 1}));
  g.priors.push_back({0, posegraph::planar_pose(0, 0, 0), Eigen::Matrix3d::Identity(), {}});
  EXPECT_TRUE(unconstrained_poses(g).empty());
}

TEST(Solver, AnIndefiniteInformationMatrixIsNamedOrRepaired) {
  PoseGraph g(posegraph::Dimension::k3);
  g.add_pose({1, geo::Pose3::identity(), false, std::nullopt});
  g.add_pose({2, pose3(1, 0, 0, 0, 0, 0), false, std::nullopt});
  // cubicle.g2o's pattern: z-roll and z-pitch couplings far larger than the diagonal.
  Eigen::MatrixXd information = Eigen::MatrixXd::Identity(6, 6) * 10.0;
  information(2, 3) = information(3, 2) = 84022;
  information(2, 4) = information(4, 2) = 132748;
  g.edges.push_back({1, 2, pose3(1, 0, 0, 0, 0, 0), information, EdgeKind::kOdometry, {"cubicle.g2o", 5752}});
  PoseGraph copy = g;
  try {
    optimize(g);
    FAIL() << "expected an error";
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("edge 1->2"), std::string::npos) << what;
    EXPECT_NE(what.find("cubicle.g2o"), std::string::npos) << what;
  }
  const auto report = posegraph::check_information(copy);
  EXPECT_EQ(report.repaired, 1u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("edge 1->2 (cubicle.g2o:5752)"), std::string::npos) << report.warnings[0];
  // Decoupling removes exactly the translation-rotation terms.
  EXPECT_EQ(copy.edges[0].information, Eigen::MatrixXd::Identity(6, 6) * 10.0);
  EXPECT_NO_THROW(optimize(copy));
}

TEST(Solver, OptionsAreChecked) {
  EXPECT_EQ(parse_robust_loss("cauchy:2.5").kind, RobustLoss::Kind::kCauchy);
  EXPECT_DOUBLE_EQ(parse_robust_loss("huber:0.5").scale, 0.5);
  EXPECT_THROW(parse_robust_loss("cauchy:-1"), core::UsageError);
  EXPECT_THROW(parse_robust_loss("l3"), core::UsageError);
  EXPECT_EQ(parse_factor_type("loop_closure"), FactorType::kLoopClosure);
  EXPECT_THROW(parse_factor_type("loops"), core::UsageError);
  SolverOptions o;
  o.gnc.inlier_probability = 1.5;
  EXPECT_TRUE(o.check().has_value());
}

}  // namespace
}  // namespace auvkit::slam
