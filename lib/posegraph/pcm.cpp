#include "posegraph/pcm.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"

namespace auvkit::posegraph {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);  // an edge not (yet) in graph.edges

std::string edge_name(const RelativePoseEdge& e, std::size_t index) {
  std::ostringstream s;
  s << "edge ";
  if (index != kNoIndex) s << index << " ";
  s << "(" << e.from << "->" << e.to;
  if (!e.source.file.empty() || e.source.line != 0) s << ", " << e.source.file << ":" << e.source.line;
  s << ")";
  return s.str();
}

[[noreturn]] void bad_edge(const RelativePoseEdge& e, std::size_t index, const std::string& what) {
  throw core::InputError(e.source.file, std::nullopt, "pcm: " + edge_name(e, index) + ": " + what,
                         e.source.line ? std::optional<std::uint64_t>(e.source.line) : std::nullopt);
}

// The planar subspace (x, y, yaw) of the 6-D tangent: planar poses map it onto itself under Ad.
constexpr int kPlanar[3] = {0, 1, 5};

Matrix6d covariance_of(const RelativePoseEdge& edge, Dimension dimension, std::size_t index) {
  const int n = tangent_dim(dimension);
  if (edge.information.rows() != n || edge.information.cols() != n)
    bad_edge(edge, index,
             "information is " + std::to_string(edge.information.rows()) + "x" +
                 std::to_string(edge.information.cols()) + ", expected " + std::to_string(n) + "x" +
                 std::to_string(n));
  const Eigen::MatrixXd information = 0.5 * (edge.information + edge.information.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(information);
  if (llt.info() != Eigen::Success || !information.allFinite())
    bad_edge(edge, index, "information matrix is not positive definite");
  const Eigen::MatrixXd sigma = llt.solve(Eigen::MatrixXd::Identity(n, n));
  Matrix6d out = Matrix6d::Zero();
  if (dimension == Dimension::k2) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(kPlanar[r], kPlanar[c]) = sigma(r, c);
  } else {
    // graph.h's error (t - t_hat, phi) -> right perturbation (R_hat^T (t - t_hat), phi).
    Matrix6d G = Matrix6d::Identity();
    G.topLeftCorner<3, 3>() = edge.T_from_to.q.toRotationMatrix().transpose();
    out = G * sigma * G.transpose();
  }
  return 0.5 * (out + out.transpose());
}

// Squared Mahalanobis distance r^T Sigma^-1 r, over the planar rows only in 2-D.
double mahalanobis2(const Vector6d& r, const Matrix6d& sigma, bool planar) {
  if (planar) {
    Eigen::Matrix3d s;
    Eigen::Vector3d v;
    for (int a = 0; a < 3; ++a) {
      v(a) = r(kPlanar[a]);
      for (int b = 0; b < 3; ++b) s(a, b) = sigma(kPlanar[a], kPlanar[b]);
    }
    return v.dot(s.ldlt().solve(v));
  }
  return r.dot(sigma.ldlt().solve(r));
}

}  // namespace

Matrix6d se3_adjoint(const geo::Pose3& T) {
  const Eigen::Matrix3d R = T.q.toRotationMatrix();
  Matrix6d ad = Matrix6d::Zero();
  ad.topLeftCorner<3, 3>() = R;
  ad.topRightCorner<3, 3>() = skew(T.p_m) * R;
  ad.bottomRightCorner<3, 3>() = R;
  return ad;
}

// V(phi) = I + (1 - cos th)/th^2 [phi]x + (th - sin th)/th^3 [phi]x^2 maps rho to the translation.
geo::Pose3 se3_exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  const double th = phi.norm();
  const Eigen::Matrix3d P = skew(phi);
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
  geo::Pose3 T;
  if (th < 1e-10) {
    V += 0.5 * P;
    T.q = Eigen::Quaterniond(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
  } else {
    V += (1 - std::cos(th)) / (th * th) * P + (th - std::sin(th)) / (th * th * th) * P * P;
    T.q = Eigen::Quaterniond(Eigen::AngleAxisd(th, phi / th));
  }
  T.p_m = V * rho;
  return T;
}

// V^-1 = I - 1/2 [phi]x + (1/th^2)(1 - th sin th / (2 (1 - cos th))) [phi]x^2.
Vector6d se3_log(const geo::Pose3& T) {
  Eigen::AngleAxisd aa(T.q.normalized());
  double th = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (th > M_PI) {  // AngleAxis may return (2 pi - th) about -axis conventions; keep th in [0, pi]
    th = 2 * M_PI - th;
    axis = -axis;
  }
  const Eigen::Vector3d phi = th * axis;
  const Eigen::Matrix3d P = skew(phi);
  Eigen::Matrix3d Vinv = Eigen::Matrix3d::Identity() - 0.5 * P;
  if (th < 1e-6)
    Vinv += (1.0 / 12.0) * P * P;
  else
    Vinv += (1.0 / (th * th)) * (1 - th * std::sin(th) / (2 * (1 - std::cos(th)))) * P * P;
  Vector6d xi;
  xi.head<3>() = Vinv * T.p_m;
  xi.tail<3>() = phi;
  return xi;
}

Matrix6d edge_covariance(const RelativePoseEdge& edge, Dimension dimension) {
  return covariance_of(edge, dimension, kNoIndex);
}

std::optional<std::string> PcmOptions::check() const {
  if (!(probability > 0 && probability < 1))
    return "pcm.probability = " + std::to_string(probability) + ", must be in (0, 1)";
  if (threshold && !(*threshold > 0 && std::isfinite(*threshold)))
    return "pcm.threshold = " + std::to_string(*threshold) + ", must be > 0";
  if (auto problem = clique.check()) return "pcm." + *problem;
  return std::nullopt;
}

std::string PcmReport::brief() const {
  std::ostringstream s;
  s << "pcm: " << accepted.size() << " of " << candidates << " loop closures accepted (" << rejected.size()
    << " rejected, " << untestable.size() << " untestable); " << pairs_tested << " pairs tested, "
    << consistent_pairs << " consistent, " << untestable_pairs << " untestable; gate " << gate << "; clique "
    << (exact ? "exact" : "not proven maximum") << " (" << clique_expansions << " expansions)";
  return s.str();
}

OdometryChain::OdometryChain(const PoseGraph& graph) {
  for (const PoseVertex& v : graph.poses()) keys_.push_back(v.id);
  std::sort(keys_.begin(), keys_.end());
  std::map<std::pair<Key, Key>, std::size_t> odometry;  // (smaller id, larger id) -> first edge
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    const RelativePoseEdge& edge = graph.edges[e];
    if (edge.kind != EdgeKind::kOdometry) continue;
    odometry.try_emplace({std::min(edge.from, edge.to), std::max(edge.from, edge.to)}, e);
  }
  const std::size_t n = keys_.size();
  prefix_.resize(n);
  prefix_cov_.resize(n);
  chain_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto link = i == 0 ? odometry.end() : odometry.find({keys_[i - 1], keys_[i]});
    if (link == odometry.end()) {  // a new chain starts here
      chain_of_[i] = chain_size_.size();
      chain_size_.push_back(1);
      prefix_[i] = geo::Pose3::identity();
      prefix_cov_[i] = Matrix6d::Zero();
      continue;
    }
    const RelativePoseEdge& edge = graph.edges[link->second];
    geo::Pose3 step = edge.T_from_to;
    Matrix6d sigma = covariance_of(edge, graph.dimension(), link->second);
    if (edge.from == keys_[i]) {
      // Reversed: (T Exp(xi))^-1 = T^-1 Exp(-Ad(T) xi).
      const Matrix6d ad = se3_adjoint(step);
      sigma = ad * sigma * ad.transpose();
      step = step.inverse();
    }
    chain_of_[i] = chain_of_[i - 1];
    ++chain_size_[chain_of_[i]];
    prefix_[i] = prefix_[i - 1] * step;
    const Matrix6d ad = se3_adjoint(prefix_[i]);
    prefix_cov_[i] = prefix_cov_[i - 1] + ad * sigma * ad.transpose();
  }
}

std::optional<OdometryChain::Place> OdometryChain::place(Key id) const {
  const auto it = std::lower_bound(keys_.begin(), keys_.end(), id);
  if (it == keys_.end() || *it != id) return std::nullopt;
  const auto index = static_cast<std::size_t>(it - keys_.begin());
  if (chain_size_[chain_of_[index]] < 2) return std::nullopt;
  return Place{chain_of_[index], index};
}

std::optional<OdometryChain::Segment> OdometryChain::between(Key a, Key b) const {
  const auto pa = place(a), pb = place(b);
  if (!pa || !pb || pa->chain != pb->chain) return std::nullopt;
  const geo::Pose3& Pa = prefix_[pa->index];
  const geo::Pose3& Pb = prefix_[pb->index];
  Segment s;
  s.T_a_b = Pa.inverse() * Pb;
  // P_a^-1 Exp(d) P_b = T_a_b Exp(Ad(P_b^-1) d), d having covariance |S_b - S_a|.
  const Matrix6d d = pb->index > pa->index ? Matrix6d(prefix_cov_[pb->index] - prefix_cov_[pa->index])
                                           : Matrix6d(prefix_cov_[pa->index] - prefix_cov_[pb->index]);
  const Matrix6d ad = se3_adjoint(Pb.inverse());
  s.covariance = ad * d * ad.transpose();
  s.covariance = 0.5 * (s.covariance + s.covariance.transpose());
  return s;
}

namespace {

// A candidate seen from chain A (at pose i) to chain B (at pose k). With prefixes P (chain A) and Q
// (chain B), z = P_i^-1 Z Q_k Exp(xi): Z = P_i z Q_k^-1 is the candidate's disagreement with odometry
// (identity when they agree), W = Ad(Q_k) Sigma Ad(Q_k)^T its noise moved to B's origin, V = Ad(Z) W Ad(Z)^T
// the same in A's origin. Reversing swaps the chains, inverts Z and swaps W and V.
struct Oriented {
  std::size_t chain_a = 0, chain_b = 0;
  std::size_t i = 0, k = 0;  // indices into the chain's prefix arrays
  geo::Pose3 Z;
  Matrix6d ad_Z, W, V;
  Oriented reversed() const {
    Oriented r;
    r.chain_a = chain_b;
    r.chain_b = chain_a;
    r.i = k;
    r.k = i;
    r.Z = Z.inverse();
    r.ad_Z = se3_adjoint(r.Z);
    r.W = V;
    r.V = W;
    return r;
  }
};

}  // namespace

PcmReport pairwise_consistency(const PoseGraph& graph, const PcmOptions& options) {
  if (auto problem = options.check()) throw core::UsageError(*problem);
  const bool planar = graph.planar();
  PcmReport report;
  report.gate =
      options.threshold ? *options.threshold : core::chi_square_quantile(options.probability, planar ? 3 : 6);

  const OdometryChain chain(graph);
  std::vector<std::size_t> tested_edges;  // consistency-graph node -> edge index
  std::vector<Oriented> forward, backward;
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    const RelativePoseEdge& edge = graph.edges[e];
    if (edge.kind == EdgeKind::kOdometry) continue;
    ++report.candidates;
    if (!graph.find_pose(edge.from) || !graph.find_pose(edge.to))
      bad_edge(edge, e,
               "names pose " + std::to_string(graph.find_pose(edge.from) ? edge.to : edge.from) +
                   ", which is not in the graph");
    const Matrix6d sigma = covariance_of(edge, graph.dimension(), e);
    const auto from = chain.place(edge.from), to = chain.place(edge.to);
    if (!from || !to) {
      report.untestable.push_back(e);
      continue;
    }
    Oriented o;
    o.chain_a = from->chain;
    o.chain_b = to->chain;
    o.i = from->index;
    o.k = to->index;
    const geo::Pose3& Pi = chain.prefix(o.i);
    const geo::Pose3& Qk = chain.prefix(o.k);
    o.Z = Pi * edge.T_from_to * Qk.inverse();
    o.ad_Z = se3_adjoint(o.Z);
    const Matrix6d ad_Q = se3_adjoint(Qk);
    o.W = ad_Q * sigma * ad_Q.transpose();
    o.V = o.ad_Z * o.W * o.ad_Z.transpose();
    tested_edges.push_back(e);
    backward.push_back(o.reversed());
    forward.push_back(std::move(o));
  }

  auto segment_cov = [&](std::size_t x, std::size_t y) -> Matrix6d {
    return y > x ? Matrix6d(chain.prefix_covariance(y) - chain.prefix_covariance(x))
                 : Matrix6d(chain.prefix_covariance(x) - chain.prefix_covariance(y));
  };
  auto gap = [](std::size_t x, std::size_t y) { return x > y ? x - y : y - x; };

  const std::size_t L = tested_edges.size();
  UndirectedGraph consistency(L);
  for (std::size_t ia = 0; ia < L; ++ia) {
    const Oriented& a = forward[ia];
    for (std::size_t ib = ia + 1; ib < L; ++ib) {
      // Orient b from a's chain A to a's chain B; when both fit (one chain), take the shorter odometry.
      const Oriented* b = nullptr;
      const Oriented& bf = forward[ib];
      const Oriented& br = backward[ib];
      const bool fits_forward = bf.chain_a == a.chain_a && bf.chain_b == a.chain_b;
      const bool fits_backward = br.chain_a == a.chain_a && br.chain_b == a.chain_b;
      if (fits_forward && fits_backward)
        b = gap(a.i, bf.i) + gap(bf.k, a.k) <= gap(a.i, br.i) + gap(br.k, a.k) ? &bf : &br;
      else if (fits_forward)
        b = &bf;
      else if (fits_backward)
        b = &br;
      if (!b) {
        ++report.untestable_pairs;
        consistency.add_edge(ia, ib);
        continue;
      }
      // Cycle z_a^-1 odo(i->j) z_b odo(l->k), conjugated into chain A's origin: Z_b Z_a^-1, covariance
      // V_a + S_ij + V_b + Ad(Z_b) S_lk Ad(Z_b)^T (header and docs/slam/outliers.md).
      const Vector6d r = se3_log(b->Z * a.Z.inverse());
      const Matrix6d sigma =
          a.V + segment_cov(a.i, b->i) + b->V + b->ad_Z * segment_cov(b->k, a.k) * b->ad_Z.transpose();
      ++report.pairs_tested;
      if (mahalanobis2(r, sigma, planar) <= report.gate) {
        ++report.consistent_pairs;
        consistency.add_edge(ia, ib);
      }
    }
  }

  const CliqueResult clique = maximum_clique(consistency, options.clique);
  report.exact = clique.exact;
  report.clique_expansions = clique.expansions;
  std::vector<bool> keep(L, false);
  for (std::size_t node : clique.members) keep[node] = true;
  report.accepted = report.untestable;
  for (std::size_t node = 0; node < L; ++node)
    (keep[node] ? report.accepted : report.rejected).push_back(tested_edges[node]);
  std::sort(report.accepted.begin(), report.accepted.end());
  std::sort(report.rejected.begin(), report.rejected.end());
  return report;
}

}  // namespace auvkit::posegraph
