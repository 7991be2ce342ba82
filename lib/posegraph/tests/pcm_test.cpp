#include "posegraph/pcm.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "core/error.h"
#include "posegraph/outliers.h"
#include "testing/testing.h"

namespace auvkit::posegraph {
namespace {

// ---------------------------------------------------------------------------------------------------------
// A minimal g2o reader for the real files (notes formats_and_ceres.md 1.1/1.2): VERTEX_SE2, EDGE_SE2,
// VERTEX_SE3:QUAT, EDGE_SE3:QUAT, information upper-triangular row-major. Edges between consecutive ids are
// odometry, the rest loop closures. Poses named only by edges are added at the identity.
PoseGraph read_g2o(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  PoseGraph g(Dimension::k2);
  std::string line;
  std::size_t line_no = 0;
  auto read_info = [](std::istringstream& s, int n) {
    Eigen::MatrixXd m(n, n);
    for (int r = 0; r < n; ++r)
      for (int c = r; c < n; ++c) {
        s >> m(r, c);
        m(c, r) = m(r, c);
      }
    return m;
  };
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream s(line);
    std::string tag;
    if (!(s >> tag)) continue;
    if (tag == "VERTEX_SE2") {
      PoseVertex v;
      double x, y, th;
      s >> v.id >> x >> y >> th;
      v.T_world_body = planar_pose(x, y, th);
      g.add_pose(v);
    } else if (tag == "VERTEX_SE3:QUAT") {
      g.set_dimension(Dimension::k3);
      PoseVertex v;
      double x, y, z, qx, qy, qz, qw;
      s >> v.id >> x >> y >> z >> qx >> qy >> qz >> qw;
      v.T_world_body.p_m = {x, y, z};
      v.T_world_body.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
      g.add_pose(v);
    } else if (tag == "EDGE_SE2" || tag == "EDGE_SE3:QUAT") {
      RelativePoseEdge e;
      s >> e.from >> e.to;
      if (tag == "EDGE_SE2") {
        double x, y, th;
        s >> x >> y >> th;
        e.T_from_to = planar_pose(x, y, th);
        e.information = read_info(s, 3);
      } else {
        g.set_dimension(Dimension::k3);
        double x, y, z, qx, qy, qz, qw;
        s >> x >> y >> z >> qx >> qy >> qz >> qw;
        e.T_from_to.p_m = {x, y, z};
        e.T_from_to.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
        e.information = read_info(s, 6);
      }
      if (!s) throw std::runtime_error(path + ":" + std::to_string(line_no) + ": bad edge");
      e.kind = (e.to - e.from == 1 || e.from - e.to == 1) ? EdgeKind::kOdometry : EdgeKind::kLoopClosure;
      e.source = {path, line_no};
      g.edges.push_back(std::move(e));
    }
  }
  for (const RelativePoseEdge& e : g.edges)
    for (Key k : {e.from, e.to})
      if (!g.find_pose(k)) g.add_pose(PoseVertex{k, {}, false, std::nullopt});
  return g;
}

// ---------------------------------------------------------------------------------------------------------
// Synthetic loop graphs: laps of a circle (2-D) or a helix (3-D), odometry between consecutive poses and a
// genuine loop closure from every other pose to the same place one lap earlier. Measurements are the true
// relative poses, plus noise drawn from each edge's own covariance when noisy.

// Draws a measurement of T with noise of covariance information^-1 in graph.h's conventions.
geo::Pose3 noisy(const geo::Pose3& T, const Eigen::MatrixXd& information, bool planar, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd sigma = information.inverse();
  const Eigen::MatrixXd L = sigma.llt().matrixL();
  Eigen::VectorXd z(sigma.rows());
  for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = normal(rng);
  const Eigen::VectorXd e = L * z;
  if (planar) return T * planar_pose(e(0), e(1), e(2));  // g2o EDGE_SE2: right perturbation
  geo::Pose3 out;                                        // (t + dt, q Exp(phi))
  out.p_m = T.p_m + e.head<3>();
  const Eigen::Vector3d phi = e.tail<3>();
  out.q =
      (T.q * Eigen::Quaterniond(Eigen::AngleAxisd(
                 phi.norm(), phi.norm() > 0 ? Eigen::Vector3d(phi.normalized()) : Eigen::Vector3d::UnitX())))
          .normalized();
  return out;
}

PoseGraph loop_graph(Dimension dim, bool with_noise, std::uint64_t seed) {
  const bool planar = dim == Dimension::k2;
  const int per_lap = 40, laps = 3;
  const double radius_m = 20.0;
  PoseGraph g(dim);
  for (int n = 0; n < per_lap * laps; ++n) {
    const double a = 2 * M_PI * n / per_lap;
    PoseVertex v;
    v.id = n;
    if (planar) {
      v.T_world_body = planar_pose(radius_m * std::cos(a), radius_m * std::sin(a), a + M_PI / 2);
    } else {
      v.T_world_body.p_m = {radius_m * std::cos(a), radius_m * std::sin(a), 2.0 * n / per_lap};
      v.T_world_body.q = Eigen::AngleAxisd(a + M_PI / 2, Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(0.1 * std::sin(3 * a), Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(0.05 * std::cos(2 * a), Eigen::Vector3d::UnitX());
    }
    g.add_pose(v);
  }
  // sigma 0.05 m and 0.01 rad (odometry), 0.1 m and 0.02 rad (loop closures).
  auto information = [&](double sigma_m, double sigma_rad) {
    const int n = tangent_dim(dim);
    Eigen::MatrixXd I = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      const bool rotation = planar ? i == 2 : i >= 3;
      I(i, i) = 1.0 / std::pow(rotation ? sigma_rad : sigma_m, 2);
    }
    return I;
  };
  std::mt19937_64 rng(seed);
  auto add = [&](Key from, Key to, EdgeKind kind, const Eigen::MatrixXd& info) {
    RelativePoseEdge e;
    e.from = from;
    e.to = to;
    e.kind = kind;
    e.information = info;
    const geo::Pose3 truth = geo::relative(g.find_pose(from)->T_world_body, g.find_pose(to)->T_world_body);
    e.T_from_to = with_noise ? noisy(truth, info, planar, rng) : truth;
    g.edges.push_back(std::move(e));
  };
  for (int n = 0; n + 1 < per_lap * laps; ++n) add(n, n + 1, EdgeKind::kOdometry, information(0.05, 0.01));
  for (int n = per_lap; n < per_lap * laps; n += 2)
    add(n, n - per_lap, EdgeKind::kLoopClosure, information(0.1, 0.02));
  return g;
}

// ---------------------------------------------------------------------------------------------------------

TEST(Pcm, DefaultOptionsValidate) { EXPECT_FALSE(PcmOptions{}.check().has_value()); }

TEST(Pcm, BadOptionsNameFieldValueAndRule) {
  PcmOptions o;
  o.probability = 1.5;
  ASSERT_TRUE(o.check());
  EXPECT_EQ(*o.check(), "pcm.probability = 1.500000, must be in (0, 1)");
  EXPECT_THROW(pairwise_consistency(loop_graph(Dimension::k2, false, 1), o), core::UsageError);
  o = {};
  o.threshold = -1.0;
  ASSERT_TRUE(o.check());
  EXPECT_EQ(*o.check(), "pcm.threshold = -1.000000, must be > 0");
}

TEST(Pcm, Se3ExpAndLogAreInverse) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 100; ++trial) {
    Vector6d xi;
    for (int i = 0; i < 6; ++i) xi(i) = normal(rng);
    if (xi.tail<3>().norm() >= M_PI) xi.tail<3>() *= 3.0 / xi.tail<3>().norm();
    EXPECT_LT((se3_log(se3_exp(xi)) - xi).norm(), 1e-9) << trial;
  }
  // Ad(T) Exp(xi) = ... : T Exp(xi) T^-1 = Exp(Ad(T) xi), checked numerically.
  geo::Pose3 T = se3_exp((Vector6d() << 1, -2, 0.5, 0.3, -0.2, 0.9).finished());
  const Vector6d xi = (Vector6d() << 0.2, 0.1, -0.3, 0.05, 0.02, -0.04).finished();
  EXPECT_LT((se3_log(T * se3_exp(xi) * T.inverse()) - se3_adjoint(T) * xi).norm(), 1e-9);
}

// A straight 2-D chain of N unit steps with yaw noise sigma^2 only: a yaw error after step m turns the
// N - m steps after it, so by hand var(y) = sigma^2 sum_{j<N} j^2, cov(y, yaw) = sigma^2 sum_{j<N} j,
// var(yaw) = N sigma^2 (N = 10: 285, 45, 10).
TEST(Pcm, OdometryChainCovarianceOfAStraightLine) {
  PoseGraph g(Dimension::k2);
  const int N = 10;
  const double var_rad2 = 1e-4;
  for (int n = 0; n <= N; ++n) g.add_pose(PoseVertex{n, planar_pose(n, 0, 0), false, std::nullopt});
  for (int n = 0; n < N; ++n) {
    RelativePoseEdge e;
    e.from = n;
    e.to = n + 1;
    e.kind = EdgeKind::kOdometry;
    e.T_from_to = planar_pose(1, 0, 0);
    e.information = Eigen::Vector3d(1e12, 1e12, 1 / var_rad2).asDiagonal();
    g.edges.push_back(e);
  }
  const OdometryChain chain(g);
  const auto s = chain.between(0, N);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->T_a_b.p_m.x(), N, 1e-12);
  EXPECT_NEAR(s->covariance(1, 1), 285 * var_rad2, 1e-9);
  EXPECT_NEAR(s->covariance(1, 5), 45 * var_rad2, 1e-9);
  EXPECT_NEAR(s->covariance(5, 5), 10 * var_rad2, 1e-9);
  // A sub-chain 3 -> 7 is a chain of 4 steps: 0 + 1 + 4 + 9 = 14.
  const auto sub = chain.between(3, 7);
  ASSERT_TRUE(sub);
  EXPECT_NEAR(sub->covariance(1, 1), 14 * var_rad2, 1e-9);
  EXPECT_NEAR(sub->covariance(5, 5), 4 * var_rad2, 1e-9);
}

// An odometry edge stored backwards (n+1 -> n, the inverse measurement with the inverse's covariance)
// gives the same chain as the forward edge.
TEST(Pcm, OdometryChainAcceptsReversedEdges) {
  PoseGraph forward(Dimension::k2);
  for (int n = 0; n <= 5; ++n) forward.add_pose(PoseVertex{n, {}, false, std::nullopt});
  for (int n = 0; n < 5; ++n) {
    RelativePoseEdge e;
    e.from = n;
    e.to = n + 1;
    e.kind = EdgeKind::kOdometry;
    e.T_from_to = planar_pose(1.0 + 0.1 * n, 0.3, 0.2 * n - 0.3);
    e.information = Eigen::Vector3d(100, 400, 900).asDiagonal();
    e.information(0, 2) = e.information(2, 0) = 20;
    forward.edges.push_back(e);
  }
  PoseGraph backward = forward;
  RelativePoseEdge& e = backward.edges[2];
  // (T Exp(xi))^-1 = T^-1 Exp(-Ad(T) xi): covariance Ad Sigma Ad^T, restricted to (x, y, yaw).
  const Matrix6d sigma6 = edge_covariance(e, Dimension::k2);
  const Matrix6d ad = se3_adjoint(e.T_from_to);
  const Matrix6d inv6 = ad * sigma6 * ad.transpose();
  Eigen::Matrix3d inv3;
  const int rows[3] = {0, 1, 5};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) inv3(r, c) = inv6(rows[r], rows[c]);
  std::swap(e.from, e.to);
  e.T_from_to = e.T_from_to.inverse();
  e.information = inv3.inverse();
  const auto a = OdometryChain(forward).between(0, 5), b = OdometryChain(backward).between(0, 5);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(geo::is_approx(a->T_a_b, b->T_a_b, 1e-12, 1e-12));
  EXPECT_LT((a->covariance - b->covariance).norm(), 1e-12 * a->covariance.norm());
  // And 5 -> 0 is the inverse segment.
  const auto back = OdometryChain(forward).between(5, 0);
  ASSERT_TRUE(back);
  EXPECT_TRUE(geo::is_approx(back->T_a_b, a->T_a_b.inverse(), 1e-12, 1e-12));
}

// The propagated 3-D covariance against Monte Carlo: sample every odometry edge from its own covariance,
// compose, and compare the sample covariance of Log(T_hat^-1 T) with the prediction (forward and reverse).
TEST(Pcm, OdometryChainCovarianceMatchesMonteCarloIn3d) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  PoseGraph g(Dimension::k3);
  const int N = 8;
  for (int n = 0; n <= N; ++n) g.add_pose(PoseVertex{n, {}, false, std::nullopt});
  for (int n = 0; n < N; ++n) {
    RelativePoseEdge e;
    e.from = n;
    e.to = n + 1;
    e.kind = EdgeKind::kOdometry;
    Vector6d xi;
    for (int i = 0; i < 6; ++i) xi(i) = normal(rng);
    e.T_from_to = se3_exp(xi);
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(6, 6) * 0.01;
    e.information = (A * A.transpose() + 1e-5 * Eigen::MatrixXd::Identity(6, 6)).inverse();
    g.edges.push_back(e);
  }
  const OdometryChain chain(g);
  for (auto [a, b] : {std::pair<int, int>{2, 7}, {7, 2}}) {
    const auto s = chain.between(a, b);
    ASSERT_TRUE(s);
    Matrix6d sample = Matrix6d::Zero();
    const int samples = 20000;
    for (int k = 0; k < samples; ++k) {
      geo::Pose3 T_0_a, T_0_b;
      geo::Pose3 T;
      for (int n = 0; n < N; ++n) {
        T = T * noisy(g.edges[n].T_from_to, g.edges[n].information, false, rng);
        if (n + 1 == a) T_0_a = T;
        if (n + 1 == b) T_0_b = T;
      }
      const Vector6d r = se3_log(s->T_a_b.inverse() * (T_0_a.inverse() * T_0_b));
      sample += r * r.transpose();
    }
    sample /= samples;
    EXPECT_LT((sample - s->covariance).norm() / s->covariance.norm(), 0.05) << a << "->" << b;
  }
}

struct Row {
  std::string name;
  std::size_t candidates = 0, injected = 0;
  PrecisionRecall pr;
  bool exact = false;
  double seconds = 0;
  std::string brief;
  // Per outlier, the odometry length (in steps) of the shortest cycle it forms with a genuine closure,
  // i.e. its strongest test; median over the outliers caught and over those missed. PCM tests a candidate
  // only through odometry between its endpoints and other candidates', and that covariance grows with length.
  double caught_gap = 0, missed_gap = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Row measure(const std::string& name, PoseGraph g, std::size_t outliers, std::uint64_t seed,
            const PcmOptions& options = {}) {
  const std::vector<std::size_t> injected = inject_outlier_loop_closures(g, outliers, seed);
  const auto t0 = std::chrono::steady_clock::now();
  const PcmReport report = pairwise_consistency(g, options);
  Row row;
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  row.name = name;
  row.candidates = report.candidates;
  row.injected = outliers;
  row.pr = score_rejection(report.accepted, report.rejected, injected);
  row.exact = report.exact;
  row.brief = report.brief();
  std::vector<double> caught, missed;
  const std::vector<bool> is_injected = [&] {
    std::vector<bool> v(g.edges.size(), false);
    for (std::size_t e : injected) v[e] = true;
    return v;
  }();
  for (std::size_t e : injected) {
    const Key i = g.edges[e].from, k = g.edges[e].to;
    Key shortest = std::numeric_limits<Key>::max();
    for (std::size_t b = 0; b < g.edges.size(); ++b) {
      if (is_injected[b] || g.edges[b].kind != EdgeKind::kLoopClosure) continue;
      const Key j = g.edges[b].from, l = g.edges[b].to;
      shortest = std::min({shortest, std::abs(i - j) + std::abs(l - k), std::abs(i - l) + std::abs(j - k)});
    }
    const double gap = static_cast<double>(shortest);
    (std::binary_search(report.rejected.begin(), report.rejected.end(), e) ? caught : missed).push_back(gap);
  }
  row.caught_gap = median(caught);
  row.missed_gap = median(missed);
  return row;
}

void print_table(const std::vector<Row>& rows) {
  std::printf(
      "| graph | loop closures | outliers | TP | FP (genuine rejected) | FN | precision | recall | exact | s "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    std::printf("| %s | %zu | %zu | %zu | %zu | %zu | %.3f | %.3f | %s | %.2f |\n", r.name.c_str(),
                r.candidates - r.injected, r.injected, r.pr.true_positive, r.pr.false_positive,
                r.pr.false_negative, r.pr.precision(), r.pr.recall(), r.exact ? "yes" : "no", r.seconds);
}

TEST(Pcm, NoiseFreeLoopsKeepEveryGenuineClosureAndRejectEveryOutlier) {
  // By construction every genuine cycle is exactly the identity, and a random outlier agrees with
  // nothing: the clique is exactly the genuine set.
  std::vector<Row> rows;
  for (Dimension dim : {Dimension::k2, Dimension::k3}) {
    const Row r = measure(dim == Dimension::k2 ? "circle 2-D noise-free" : "helix 3-D noise-free",
                          loop_graph(dim, false, 1), 20, 99);
    rows.push_back(r);
    EXPECT_EQ(r.pr.true_positive, 20u);
    EXPECT_EQ(r.pr.false_positive, 0u);
    EXPECT_EQ(r.pr.true_negative, 40u);
    EXPECT_TRUE(r.exact);
  }
  print_table(rows);
}

TEST(Pcm, NoisyLoopsPrecisionAndRecall) {
  // Noise drawn from the edges' own covariances, so the gate (chi-square 0.99) holds for about 99% of
  // genuine pairs. Measured (seeds 1..3, 20 outliers each): recall 1.0, precision 1.0 in 2-D and 3-D;
  // asserted with margin at 0.9.
  std::vector<Row> rows;
  for (Dimension dim : {Dimension::k2, Dimension::k3})
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Row r = measure(std::string(dim == Dimension::k2 ? "circle 2-D" : "helix 3-D") + " noisy seed " +
                                std::to_string(seed),
                            loop_graph(dim, true, seed), 20, 100 + seed);
      rows.push_back(r);
      EXPECT_GE(r.pr.recall(), 0.9) << r.name;
      EXPECT_GE(r.pr.precision(), 0.9) << r.name;
    }
  print_table(rows);
}

TEST(Pcm, CandidateOffTheChainIsAcceptedUntested) {
  PoseGraph g = loop_graph(Dimension::k2, false, 1);
  // Pose 1000 has no odometry: a loop closure to it cannot be tested and is accepted, and said so.
  g.add_pose(PoseVertex{1000, planar_pose(0, 0, 0), false, std::nullopt});
  RelativePoseEdge e = g.edges.back();
  e.to = 1000;
  e.T_from_to = planar_pose(55, -3, 2);  // nonsense, but untestable
  g.edges.push_back(e);
  const PcmReport report = pairwise_consistency(g);
  EXPECT_EQ(report.untestable, (std::vector<std::size_t>{g.edges.size() - 1}));
  EXPECT_TRUE(std::count(report.accepted.begin(), report.accepted.end(), g.edges.size() - 1));
  EXPECT_TRUE(report.rejected.empty());
  EXPECT_EQ(report.candidates, 41u);
}

TEST(Pcm, BadEdgesAreInputErrorsNamingTheEdge) {
  PoseGraph g = loop_graph(Dimension::k2, false, 1);
  g.edges.back().information(2, 2) = -1;
  g.edges.back().source = {"ring.g2o", 77};
  try {
    pairwise_consistency(g);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ring.g2o:77"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
  }
  g = loop_graph(Dimension::k2, false, 1);
  g.edges.back().to = 5000;
  try {
    pairwise_consistency(g);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("names pose 5000, which is not in the graph"), std::string::npos)
        << e.what();
  }
  g = loop_graph(Dimension::k3, false, 1);
  g.edges.back().information = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_THROW(pairwise_consistency(g), core::InputError);
}

TEST(Outliers, InjectionIsDeterministicAndLooksLikeALoopClosure) {
  PoseGraph a = loop_graph(Dimension::k3, false, 1), b = a;
  const auto ia = inject_outlier_loop_closures(a, 15, 7), ib = inject_outlier_loop_closures(b, 15, 7);
  ASSERT_EQ(ia, ib);
  ASSERT_EQ(ia.size(), 15u);
  EXPECT_EQ(ia.front(), a.edges.size() - 15);
  for (std::size_t k = 0; k < ia.size(); ++k) {
    const RelativePoseEdge& e = a.edges[ia[k]];
    EXPECT_TRUE(geo::is_approx(e.T_from_to, b.edges[ib[k]].T_from_to, 0, 0));
    EXPECT_EQ(e.kind, EdgeKind::kLoopClosure);
    EXPECT_GT(std::abs(e.to - e.from), 1);
    // Every genuine loop closure of loop_graph has information diag(100, 100, 100, 2500, 2500, 2500).
    EXPECT_TRUE(e.information.isApprox(a.edges[a.edges.size() - 16].information));
    EXPECT_EQ(e.source.file, "injected outlier");
  }
  PoseGraph c = loop_graph(Dimension::k3, false, 1);
  const auto ic = inject_outlier_loop_closures(c, 15, 8);
  EXPECT_FALSE(geo::is_approx(c.edges[ic[0]].T_from_to, a.edges[ia[0]].T_from_to, 1e-9, 1e-9));
  PoseGraph tiny(Dimension::k2);
  EXPECT_THROW(inject_outlier_loop_closures(tiny, 1, 1), core::UsageError);
}

TEST(Outliers, ScoreCountsByHand) {
  // Candidates 1..6, injected {5, 6}; rejected {2, 5}: TP 1 (5), FP 1 (2), FN 1 (6), TN 3 (1, 3, 4).
  const PrecisionRecall pr = score_rejection({1, 3, 4, 6}, {2, 5}, {5, 6});
  EXPECT_EQ(pr.true_positive, 1u);
  EXPECT_EQ(pr.false_positive, 1u);
  EXPECT_EQ(pr.false_negative, 1u);
  EXPECT_EQ(pr.true_negative, 3u);
  EXPECT_DOUBLE_EQ(pr.precision(), 0.5);
  EXPECT_DOUBLE_EQ(pr.recall(), 0.5);
  EXPECT_DOUBLE_EQ(PrecisionRecall{}.precision(), 1.0);
  EXPECT_THROW(score_rejection({1}, {2}, {9}), core::UsageError);
}

// The real benchmark graphs with injected outliers. Normal runs measure one graph; AUVKIT_PCM_TABLE=1 runs
// the whole table of docs/slam/outliers.md.
struct RealGraph {
  const char* name;
  const char* path;
};
constexpr RealGraph kRealGraphs[] = {
    {"ring", "posegraph/vertigo/ring/originalDataset_ring.g2o"},
    {"ringCity", "posegraph/vertigo/ringCity/originalDataset_ringCity.g2o"},
    {"manhattan (Olson)", "posegraph/vertigo/manhattan/manhattanOlson3500_Olson.g2o"},
    {"intel", "posegraph/se-sync/intel.g2o"},
    {"sphere2500", "posegraph/se-sync/sphere2500.g2o"},
};

TEST(PcmReal, RingWith50OutliersRejectsMostAndNoGenuine) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/vertigo/ring/originalDataset_ring.g2o");
  const Row r = measure("ring", read_g2o(path.string()), 50, 1050);
  print_table({r});
  // Measured: TP 45, FP 0, FN 5 (recall 0.90, precision 1.00; docs/slam/outliers.md); asserted with margin.
  // The ring's 26 genuine closures are one consecutive run (408..433 -> 0..25), so an outlier far from it
  // is tested only through long, very uncertain odometry (0.087 rad per step): the misses are those.
  EXPECT_GE(r.pr.recall(), 0.8);
  EXPECT_GE(r.pr.precision(), 0.95);
  EXPECT_EQ(r.pr.false_positive, 0u);
}

TEST(PcmReal, Table) {
  if (!std::getenv("AUVKIT_PCM_TABLE")) GTEST_SKIP() << "set AUVKIT_PCM_TABLE=1 to measure the full table";
  // AUVKIT_PCM_PROBABILITY overrides the gate's chi-square probability (default 0.99).
  PcmOptions options;
  if (const char* p = std::getenv("AUVKIT_PCM_PROBABILITY")) options.probability = std::atof(p);
  std::vector<Row> rows;
  for (const RealGraph& graph : kRealGraphs) {
    const auto path = testing::shared_data(graph.path);
    if (path.empty()) {
      std::printf("absent: %s\n", graph.path);
      continue;
    }
    const PoseGraph g = read_g2o(path.string());
    for (std::size_t outliers : {10u, 50u, 100u}) {
      rows.push_back(measure(graph.name, g, outliers, 1000 + outliers, options));
      std::printf(
          "%s: %s; shortest test cycle (median, odometry steps) of outliers caught %.0f, missed %.0f\n",
          graph.name, rows.back().brief.c_str(), rows.back().caught_gap, rows.back().missed_gap);
      std::fflush(stdout);
    }
  }
  print_table(rows);
  // newcollege_long carries its own wrong loop closures: which edges does PCM reject?
  for (const char* name : {"posegraph/vertigo/newcollege/newcollege_short.g2o",
                           "posegraph/vertigo/newcollege/newcollege_long.g2o"}) {
    const auto path = testing::shared_data(name);
    if (path.empty()) continue;
    const PoseGraph g = read_g2o(path.string());
    const PcmReport report = pairwise_consistency(g, options);
    std::printf("%s: %s\nrejected lines:", name, report.brief().c_str());
    for (std::size_t e : report.rejected) std::printf(" %zu", g.edges[e].source.line);
    std::printf("\n");
  }
}

}  // namespace
}  // namespace auvkit::posegraph
