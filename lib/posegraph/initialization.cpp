#include "posegraph/initialization.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>

#include "core/error.h"
#include "posegraph/objective.h"

namespace auvkit::posegraph {

namespace {

using Method = InitializationOptions::Method;
constexpr const char* kStage = "posegraph init";

// An edge with its endpoints resolved to slots of graph.poses().
struct SlotEdge {
  std::size_t i = 0;
  std::size_t j = 0;
  const RelativePoseEdge* edge = nullptr;
};

// Which poses are anchors, which are reachable from one, and the index of every unknown (reachable,
// not an anchor) in the linear systems (-1 for the others).
struct Layout {
  std::vector<SlotEdge> edges;
  std::vector<char> anchor;
  std::vector<char> reached;
  std::vector<long> unknown;
  std::size_t unknowns = 0;
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> adjacency;  // (neighbour slot, edge index)
};

Layout make_layout(const PoseGraph& graph) {
  const std::size_t n = graph.poses().size();
  Layout L;
  L.edges.reserve(graph.edges.size());
  L.adjacency.resize(n);
  for (const RelativePoseEdge& edge : graph.edges) {
    const auto si = graph.pose_slot(edge.from);
    const auto sj = graph.pose_slot(edge.to);
    if (!si || !sj) {
      objective_internal::throw_edge_error(
          kStage, edge,
          "names pose " + std::to_string(!si ? edge.from : edge.to) + ", which is not in the graph");
    }
    L.adjacency[*si].emplace_back(*sj, L.edges.size());
    L.adjacency[*sj].emplace_back(*si, L.edges.size());
    L.edges.push_back({*si, *sj, &edge});
  }
  L.anchor.assign(n, 0);
  bool any_fixed = false;
  for (std::size_t s = 0; s < n; ++s) {
    if (graph.poses()[s].fixed) L.anchor[s] = 1, any_fixed = true;
  }
  if (!any_fixed && n > 0) L.anchor[0] = 1;
  // Breadth-first search from all anchors: a pose in a component without an anchor keeps its value.
  L.reached = L.anchor;
  std::vector<std::size_t> queue;
  for (std::size_t s = 0; s < n; ++s)
    if (L.anchor[s]) queue.push_back(s);
  for (std::size_t head = 0; head < queue.size(); ++head) {
    for (const auto& [next, e] : L.adjacency[queue[head]]) {
      if (!L.reached[next]) L.reached[next] = 1, queue.push_back(next);
    }
  }
  L.unknown.assign(n, -1);
  for (std::size_t s = 0; s < n; ++s) {
    if (L.reached[s] && !L.anchor[s]) L.unknown[s] = static_cast<long>(L.unknowns++);
  }
  return L;
}

// Solves H X = B for the symmetric positive-definite normal equations H (lower and upper given).
Eigen::MatrixXd solve_normal_equations(const std::vector<Eigen::Triplet<double>>& triplets, long size,
                                       const Eigen::MatrixXd& rhs, const char* what) {
  Eigen::SparseMatrix<double> H(size, size);
  H.setFromTriplets(triplets.begin(), triplets.end());  // duplicates are summed
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  if (ldlt.info() != Eigen::Success) {
    throw std::runtime_error(std::string(kStage) + ": chordal " + what +
                             " normal equations are not positive definite (numerical failure)");
  }
  Eigen::MatrixXd X = ldlt.solve(rhs);
  if (ldlt.info() != Eigen::Success || !X.allFinite()) {
    throw std::runtime_error(std::string(kStage) + ": chordal " + what + " solve failed");
  }
  return X;
}

// Adds w * A to the block (row r, col c) of size b x b.
void add_block(std::vector<Eigen::Triplet<double>>& t, long r, long c, const Eigen::MatrixXd& A, double w) {
  for (long a = 0; a < A.rows(); ++a)
    for (long b = 0; b < A.cols(); ++b)
      if (A(a, b) != 0.0) t.emplace_back(r + a, c + b, w * A(a, b));
}

// Chordal relaxation. Rotations: with X_i = R_i^T (3-D, 3x3) or X_i = (cos theta_i, sin theta_i) (2-D,
// 2x1), the edge constraint R_j = R_i R~_ij is the linear X_j = M X_i with M = R~^T (3-D) or Rot(dtheta)
// (2-D), so min sum kappa ||X_j - M X_i||^2 is one sparse linear least-squares problem with 3 (or 1)
// right-hand sides; anchors enter as constants. Then each X_i is projected to SO(d), and the translations
// solve min sum tau ||t_j - t_i - R_i t~_ij||^2 (a weighted graph Laplacian with d right-hand sides).
void chordal(PoseGraph& graph, const Layout& L, bool weighted) {
  const bool planar = graph.planar();
  const int b = planar ? 2 : 3;     // block size of one pose's rotation unknowns
  const int cols = planar ? 1 : 3;  // right-hand sides
  const int d = planar ? 2 : 3;     // translation dimension
  auto& poses = graph.poses();
  const std::size_t n = poses.size();

  std::vector<SeSyncWeights> weights(L.edges.size(), SeSyncWeights{1.0, 1.0});
  if (weighted) {
    for (std::size_t e = 0; e < L.edges.size(); ++e) {
      if (L.reached[L.edges[e].i]) weights[e] = sesync_weights(*L.edges[e].edge, graph.dimension());
    }
  }

  // Known rotation unknowns of the anchors, in the X form above.
  auto x_of = [&](const geo::Pose3& T) -> Eigen::MatrixXd {
    if (planar) {
      const double th = yaw_of(T.q);
      return Eigen::Vector2d(std::cos(th), std::sin(th));
    }
    return T.q.normalized().toRotationMatrix().transpose();
  };
  auto m_of = [&](const geo::Pose3& T_meas) -> Eigen::MatrixXd {
    if (planar) return Eigen::Rotation2Dd(yaw_of(T_meas.q)).matrix();
    return T_meas.q.normalized().toRotationMatrix().transpose();
  };

  // 1. Relaxed rotations.
  const long size_r = static_cast<long>(L.unknowns) * b;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(L.edges.size() * 4 * b * b);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(size_r, cols);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(b, b);
  for (std::size_t e = 0; e < L.edges.size(); ++e) {
    const auto& [i, j, edge] = L.edges[e];
    const long ui = L.unknown[i], uj = L.unknown[j];
    if (ui < 0 && uj < 0) continue;  // both anchors (or an unreached component)
    const double w = weights[e].kappa;
    const Eigen::MatrixXd M = m_of(edge->T_from_to);
    // residual X_j - M X_i
    if (ui >= 0) add_block(trip, ui * b, ui * b, M.transpose() * M, w);
    if (uj >= 0) add_block(trip, uj * b, uj * b, I, w);
    if (ui >= 0 && uj >= 0) {
      add_block(trip, ui * b, uj * b, -M.transpose(), w);
      add_block(trip, uj * b, ui * b, -M, w);
    } else if (ui >= 0) {
      rhs.middleRows(ui * b, b) += w * M.transpose() * x_of(poses[j].T_world_body);
    } else {
      rhs.middleRows(uj * b, b) += w * M * x_of(poses[i].T_world_body);
    }
  }
  const Eigen::MatrixXd X = solve_normal_equations(trip, size_r, rhs, "rotation");

  // 2. Projection to SO(d): the rotations every translation row uses (anchors keep theirs).
  std::vector<Eigen::Matrix3d> R(n, Eigen::Matrix3d::Identity());
  for (std::size_t s = 0; s < n; ++s) {
    if (!L.reached[s]) continue;
    const long u = L.unknown[s];
    if (u < 0) {
      R[s] = poses[s].T_world_body.q.normalized().toRotationMatrix();
    } else if (planar) {
      const Eigen::Vector2d cs = X.middleRows(u * b, b);
      R[s] = Eigen::AngleAxisd(std::atan2(cs(1), cs(0)), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else {
      // Nearest rotation in the Frobenius norm: U diag(1, 1, det(U V^T)) V^T.
      const Eigen::Matrix3d relaxed = X.middleRows(u * b, b).transpose();
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(relaxed, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
      R[s] = svd.matrixU() * D * svd.matrixV().transpose();
    }
  }

  // 3. Translations with the rotations fixed.
  const long size_t_ = static_cast<long>(L.unknowns);
  trip.clear();
  Eigen::MatrixXd rhs_t = Eigen::MatrixXd::Zero(size_t_, d);
  for (std::size_t e = 0; e < L.edges.size(); ++e) {
    const auto& [i, j, edge] = L.edges[e];
    const long ui = L.unknown[i], uj = L.unknown[j];
    if (ui < 0 && uj < 0) continue;
    const double w = weights[e].tau;
    const Eigen::VectorXd c = (R[i] * edge->T_from_to.p_m).head(d);  // t_j - t_i should equal c
    if (ui >= 0) trip.emplace_back(ui, ui, w);
    if (uj >= 0) trip.emplace_back(uj, uj, w);
    if (ui >= 0 && uj >= 0) {
      trip.emplace_back(ui, uj, -w);
      trip.emplace_back(uj, ui, -w);
      rhs_t.row(ui) -= w * c.transpose();
      rhs_t.row(uj) += w * c.transpose();
    } else if (ui >= 0) {
      rhs_t.row(ui) += w * (poses[j].T_world_body.p_m.head(d) - c).transpose();
    } else {
      rhs_t.row(uj) += w * (poses[i].T_world_body.p_m.head(d) + c).transpose();
    }
  }
  const Eigen::MatrixXd t = solve_normal_equations(trip, size_t_, rhs_t, "translation");

  for (std::size_t s = 0; s < n; ++s) {
    const long u = L.unknown[s];
    if (u < 0) continue;
    geo::Pose3& T = poses[s].T_world_body;
    if (planar) {
      T = planar_pose(t(u, 0), t(u, 1), std::atan2(R[s](1, 0), R[s](0, 0)));
    } else {
      T.q = Eigen::Quaterniond(R[s]).normalized();
      T.p_m = t.row(u).transpose();
    }
  }
}

// trace(Omega^-1), the spanning tree's edge cost. An information matrix that is not positive definite
// (cubicle's) falls back to sum 1/Omega_kk over its positive diagonal entries, so the edge stays usable
// but is avoided.
double covariance_trace(const Eigen::MatrixXd& information) {
  const Eigen::MatrixXd omega = 0.5 * (information + information.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(omega);
  if (llt.info() == Eigen::Success) {
    const double tr = llt.solve(Eigen::MatrixXd::Identity(omega.rows(), omega.cols())).trace();
    if (std::isfinite(tr) && tr > 0.0) return tr;
  }
  double tr = 0.0;
  for (long k = 0; k < omega.rows(); ++k) tr += omega(k, k) > 0.0 ? 1.0 / omega(k, k) : 1e12;
  return tr;
}

// Dijkstra from all anchors with the given edge costs, then each tree edge composes its measurement:
// T_to = T_from * T_meas forwards, T_from = T_to * T_meas^-1 backwards.
void compose_along_tree(PoseGraph& graph, const Layout& L, const std::vector<double>& cost) {
  auto& poses = graph.poses();
  const std::size_t n = poses.size();
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> parent_edge(n, kNone);
  std::vector<char> settled(n, 0);
  using Item = std::pair<double, std::size_t>;  // (distance, slot); ties by lower slot, i.e. file order
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::size_t s = 0; s < n; ++s) {
    if (L.anchor[s]) dist[s] = 0.0, queue.emplace(0.0, s);
  }
  std::vector<std::size_t> order;  // settling order: a pose's parent is always earlier
  while (!queue.empty()) {
    const auto [d, s] = queue.top();
    queue.pop();
    if (settled[s]) continue;
    settled[s] = 1;
    order.push_back(s);
    for (const auto& [next, e] : L.adjacency[s]) {
      const double nd = d + cost[e];
      if (!settled[next] && nd < dist[next]) {
        dist[next] = nd;
        parent_edge[next] = e;
        queue.emplace(nd, next);
      }
    }
  }
  for (const std::size_t s : order) {
    if (L.anchor[s]) continue;
    const SlotEdge& e = L.edges[parent_edge[s]];
    geo::Pose3 T = e.j == s ? poses[e.i].T_world_body * e.edge->T_from_to
                            : poses[e.j].T_world_body * e.edge->T_from_to.inverse();
    if (graph.planar()) T = planar_pose(T.p_m.x(), T.p_m.y(), yaw_of(T.q));
    poses[s].T_world_body = T;
  }
}

void initialise_landmarks(PoseGraph& graph, const Layout& L, InitializationReport& report) {
  std::vector<char> placed(graph.landmarks().size(), 0);
  for (const LandmarkObservation& obs : graph.observations) {
    const auto pose = graph.pose_slot(obs.pose);
    const auto landmark = graph.landmark_slot(obs.landmark);
    if (!pose || !landmark) {
      const std::optional<uint64_t> record =
          obs.source.line > 0 ? std::optional<uint64_t>(obs.source.line) : std::nullopt;
      throw core::InputError(
          obs.source.file, std::nullopt,
          std::string(kStage) + ": observation " + std::to_string(obs.pose) + "->" +
              std::to_string(obs.landmark) + " names " +
              (!pose ? "pose " + std::to_string(obs.pose) : "landmark " + std::to_string(obs.landmark)) +
              ", which is not in the graph",
          record);
    }
    if (placed[*landmark] || !L.reached[*pose]) continue;
    Eigen::Vector3d p = graph.poses()[*pose].T_world_body * obs.p_body_m;
    if (graph.planar()) p.z() = 0.0;
    graph.landmarks()[*landmark].p_world_m = p;
    placed[*landmark] = 1;
    ++report.landmarks_initialised;
  }
}

}  // namespace

std::string method_name(Method method) {
  switch (method) {
    case Method::kChordal:
      return "chordal";
    case Method::kSpanningTree:
      return "spanning_tree";
    case Method::kOdometry:
      return "odometry";
  }
  return "unknown";
}

std::optional<std::string> InitializationOptions::check() const {
  if (method != Method::kChordal && method != Method::kSpanningTree && method != Method::kOdometry) {
    return "init.method = " + std::to_string(static_cast<int>(method)) +
           ", must be chordal, spanning_tree or odometry";
  }
  if (max_unreached_examples < 1) {
    return "init.max_unreached_examples = 0, must be >= 1";
  }
  return std::nullopt;
}

InitializationReport initialize(PoseGraph& graph, const InitializationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (const auto problem = options.check()) throw core::UsageError(std::string(kStage) + ": " + *problem);
  InitializationReport report;
  report.method = method_name(options.method);
  const Layout L = make_layout(graph);

  if (L.unknowns > 0) {
    switch (options.method) {
      case Method::kChordal:
        chordal(graph, L, options.chordal_weighted);
        break;
      case Method::kSpanningTree: {
        std::vector<double> cost(L.edges.size());
        for (std::size_t e = 0; e < cost.size(); ++e)
          cost[e] = covariance_trace(L.edges[e].edge->information);
        compose_along_tree(graph, L, cost);
        break;
      }
      case Method::kOdometry: {
        // Hop counts where any path of odometry edges beats any path that needs a loop closure.
        const double loop_cost = static_cast<double>(L.edges.size() + 1);
        std::vector<double> cost(L.edges.size());
        for (std::size_t e = 0; e < cost.size(); ++e)
          cost[e] = L.edges[e].edge->kind == EdgeKind::kOdometry ? 1.0 : loop_cost;
        compose_along_tree(graph, L, cost);
        break;
      }
    }
  }
  report.poses_initialised = L.unknowns;
  for (std::size_t s = 0; s < graph.poses().size(); ++s) {
    if (L.anchor[s]) ++report.anchors;
    if (!L.reached[s]) {
      ++report.unreached;
      if (report.unreached_examples.size() < options.max_unreached_examples)
        report.unreached_examples.push_back(graph.poses()[s].id);
    }
  }
  initialise_landmarks(graph, L, report);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace auvkit::posegraph
