#include "posegraph/objective.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace auvkit::posegraph {

namespace objective_internal {

std::string edge_label(const RelativePoseEdge& edge) {
  std::string s = "edge " + std::to_string(edge.from) + "->" + std::to_string(edge.to);
  if (!edge.source.file.empty() || edge.source.line > 0) {
    s += " (" + (edge.source.file.empty() ? std::string("<graph>") : edge.source.file);
    if (edge.source.line > 0) s += ":" + std::to_string(edge.source.line);
    s += ")";
  }
  return s;
}

void throw_edge_error(const std::string& stage, const RelativePoseEdge& edge, const std::string& what) {
  const std::optional<uint64_t> record =
      edge.source.line > 0 ? std::optional<uint64_t>(edge.source.line) : std::nullopt;
  throw core::InputError(edge.source.file, std::nullopt, stage + ": " + edge_label(edge) + ": " + what,
                         record);
}

}  // namespace objective_internal

namespace {

using objective_internal::throw_edge_error;

// trace(B^-1) of a small symmetric block; NaN when B is singular.
double trace_of_inverse(const Eigen::MatrixXd& block) {
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(block);
  if (!lu.isInvertible()) return std::numeric_limits<double>::quiet_NaN();
  return lu.inverse().trace();
}

void check_information_size(const std::string& stage, const RelativePoseEdge& edge, Dimension dimension) {
  const int n = tangent_dim(dimension);
  if (edge.information.rows() != n || edge.information.cols() != n) {
    throw_edge_error(stage, edge,
                     "information matrix is " + std::to_string(edge.information.rows()) + "x" +
                         std::to_string(edge.information.cols()) + ", expected " + std::to_string(n) + "x" +
                         std::to_string(n));
  }
}

struct EdgePoses {
  const PoseVertex* from;
  const PoseVertex* to;
};

EdgePoses edge_poses(const std::string& stage, const PoseGraph& graph, const RelativePoseEdge& edge) {
  const PoseVertex* from = graph.find_pose(edge.from);
  const PoseVertex* to = graph.find_pose(edge.to);
  if (from == nullptr || to == nullptr) {
    throw_edge_error(stage, edge,
                     "names pose " + std::to_string(from == nullptr ? edge.from : edge.to) +
                         ", which is not in the graph");
  }
  return {from, to};
}

// The 2x2 rotation of a planar pose.
Eigen::Matrix2d rotation2(const Eigen::Quaterniond& q) { return Eigen::Rotation2Dd(yaw_of(q)).matrix(); }

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

}  // namespace

SeSyncWeights sesync_weights(const RelativePoseEdge& edge, Dimension dimension) {
  const std::string stage = "posegraph objective";
  check_information_size(stage, edge, dimension);
  // Symmetrise: files give the upper triangle; a reader may leave tiny asymmetries.
  const Eigen::MatrixXd omega = 0.5 * (edge.information + edge.information.transpose());
  SeSyncWeights w;
  if (dimension == Dimension::k2) {
    w.tau = 2.0 / trace_of_inverse(omega.topLeftCorner(2, 2));
    w.kappa = omega(2, 2);
  } else {
    w.tau = 3.0 / trace_of_inverse(omega.topLeftCorner(3, 3));
    w.kappa = 3.0 / (2.0 * trace_of_inverse(omega.bottomRightCorner(3, 3)));
  }
  if (!(std::isfinite(w.tau) && w.tau > 0.0)) {
    throw_edge_error(stage, edge,
                     "translation block of the information matrix gives SE-Sync weight tau = " +
                         std::to_string(w.tau) + ", must be a positive number");
  }
  if (!(std::isfinite(w.kappa) && w.kappa > 0.0)) {
    throw_edge_error(stage, edge,
                     "rotation block of the information matrix gives SE-Sync weight kappa = " +
                         std::to_string(w.kappa) + ", must be a positive number");
  }
  return w;
}

SeSyncObjective sesync_objective(const PoseGraph& graph) {
  const std::string stage = "posegraph objective";
  SeSyncObjective f;
  for (const RelativePoseEdge& edge : graph.edges) {
    const auto [from, to] = edge_poses(stage, graph, edge);
    const SeSyncWeights w = sesync_weights(edge, graph.dimension());
    const geo::Pose3& Ti = from->T_world_body;
    const geo::Pose3& Tj = to->T_world_body;
    if (graph.planar()) {
      // ||R_j - R_i R~||_F^2 on 2x2 rotations (= 8 sin^2(phi/2)), translations in the plane.
      const Eigen::Matrix2d Ri = rotation2(Ti.q);
      const Eigen::Matrix2d Rj = rotation2(Tj.q);
      const Eigen::Matrix2d Rm = rotation2(edge.T_from_to.q);
      const Eigen::Vector2d dt = Tj.p_m.head<2>() - Ti.p_m.head<2>() - Ri * edge.T_from_to.p_m.head<2>();
      f.rotation += w.kappa * (Rj - Ri * Rm).squaredNorm();
      f.translation += w.tau * dt.squaredNorm();
    } else {
      const Eigen::Matrix3d Ri = Ti.q.normalized().toRotationMatrix();
      const Eigen::Matrix3d Rj = Tj.q.normalized().toRotationMatrix();
      const Eigen::Matrix3d Rm = edge.T_from_to.q.normalized().toRotationMatrix();
      const Eigen::Vector3d dt = Tj.p_m - Ti.p_m - Ri * edge.T_from_to.p_m;
      f.rotation += w.kappa * (Rj - Ri * Rm).squaredNorm();
      f.translation += w.tau * dt.squaredNorm();
    }
    ++f.edges;
  }
  f.total = f.rotation + f.translation;
  return f;
}

double chi2(const PoseGraph& graph) {
  const std::string stage = "posegraph chi2";
  double sum = 0.0;
  for (const RelativePoseEdge& edge : graph.edges) {
    const auto [from, to] = edge_poses(stage, graph, edge);
    check_information_size(stage, edge, graph.dimension());
    const geo::Pose3& Ti = from->T_world_body;
    const geo::Pose3& Tj = to->T_world_body;
    if (graph.planar()) {
      const Eigen::Matrix2d Ri = rotation2(Ti.q);
      Eigen::Vector3d r;
      r.head<2>() = Ri.transpose() * (Tj.p_m.head<2>() - Ti.p_m.head<2>()) - edge.T_from_to.p_m.head<2>();
      r(2) = wrap_angle(yaw_of(Tj.q) - yaw_of(Ti.q) - yaw_of(edge.T_from_to.q));
      sum += r.dot(edge.information * r);
    } else {
      const Eigen::Quaterniond qi = Ti.q.normalized();
      const Eigen::Quaterniond qj = Tj.q.normalized();
      Eigen::Quaterniond dq = edge.T_from_to.q.normalized().conjugate() * qi.conjugate() * qj;
      if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();  // the same rotation, the short way round
      Eigen::Matrix<double, 6, 1> r;
      r.head<3>() = qi.conjugate() * (Tj.p_m - Ti.p_m) - edge.T_from_to.p_m;
      r.tail<3>() = 2.0 * dq.vec();
      sum += r.dot(edge.information * r);
    }
  }
  return sum;
}

}  // namespace auvkit::posegraph
