#include "slam/solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"
#include "slam/factors.h"

namespace auvkit::slam {

using posegraph::Key;
using posegraph::PoseGraph;

namespace {

constexpr std::array<const char*, kFactorTypeCount> kFactorTypeNames = {
    "odometry", "loop_closure", "prior", "depth", "roll_pitch", "position", "planar", "camera", "landmark"};

}  // namespace

std::string to_string(FactorType type) { return kFactorTypeNames[static_cast<std::size_t>(type)]; }

FactorType parse_factor_type(std::string_view text) {
  for (std::size_t i = 0; i < kFactorTypeCount; ++i) {
    if (text == kFactorTypeNames[i]) return static_cast<FactorType>(i);
  }
  throw core::UsageError("factor type '" + std::string(text) +
                         "' is not one of odometry, loop_closure, prior, depth, roll_pitch, position, "
                         "planar, camera, landmark");
}

std::string to_string(const RobustLoss& loss) {
  const char* name = "none";
  switch (loss.kind) {
    case RobustLoss::Kind::kNone:
      return "none";
    case RobustLoss::Kind::kHuber:
      name = "huber";
      break;
    case RobustLoss::Kind::kCauchy:
      name = "cauchy";
      break;
    case RobustLoss::Kind::kSoftL1:
      name = "soft_l1";
      break;
    case RobustLoss::Kind::kTukey:
      name = "tukey";
      break;
  }
  std::ostringstream s;
  s << name << ":" << loss.scale;
  return s.str();
}

RobustLoss parse_robust_loss(std::string_view text) {
  RobustLoss loss;
  const auto colon = text.find(':');
  const std::string_view name = text.substr(0, colon);
  if (name == "none") {
    loss.kind = RobustLoss::Kind::kNone;
  } else if (name == "huber") {
    loss.kind = RobustLoss::Kind::kHuber;
  } else if (name == "cauchy") {
    loss.kind = RobustLoss::Kind::kCauchy;
  } else if (name == "soft_l1") {
    loss.kind = RobustLoss::Kind::kSoftL1;
  } else if (name == "tukey") {
    loss.kind = RobustLoss::Kind::kTukey;
  } else {
    throw core::UsageError("robust loss '" + std::string(text) +
                           "' is not one of none, huber[:scale], cauchy[:scale], soft_l1[:scale], "
                           "tukey[:scale]");
  }
  if (colon != std::string_view::npos) {
    const std::string number(text.substr(colon + 1));
    char* end = nullptr;
    loss.scale = std::strtod(number.c_str(), &end);
    if (number.empty() || *end != '\0' || !(loss.scale > 0.0) || !std::isfinite(loss.scale)) {
      throw core::UsageError("robust loss '" + std::string(text) + "': the scale must be a number > 0");
    }
  }
  return loss;
}

std::optional<std::string> GncOptions::check() const {
  if (!(inlier_probability > 0.0 && inlier_probability < 1.0))
    return "gnc.inlier_probability = " + std::to_string(inlier_probability) + ", must be in (0, 1)";
  if (!(mu_step > 1.0)) return "gnc.mu_step = " + std::to_string(mu_step) + ", must be > 1";
  if (max_outer_iterations < 1)
    return "gnc.max_outer_iterations = " + std::to_string(max_outer_iterations) + ", must be >= 1";
  if (inner_iterations < 1)
    return "gnc.inner_iterations = " + std::to_string(inner_iterations) + ", must be >= 1";
  if (!(inner_function_tolerance > 0.0))
    return "gnc.inner_function_tolerance = " + std::to_string(inner_function_tolerance) + ", must be > 0";
  return std::nullopt;
}

std::optional<std::string> SolverOptions::check() const {
  if (max_iterations < 1)
    return "solver.max_iterations = " + std::to_string(max_iterations) + ", must be >= 1";
  if (!(function_tolerance >= 0.0)) return "solver.function_tolerance must be >= 0";
  if (!(gradient_tolerance >= 0.0)) return "solver.gradient_tolerance must be >= 0";
  if (!(parameter_tolerance >= 0.0)) return "solver.parameter_tolerance must be >= 0";
  if (threads < 1) return "solver.threads = " + std::to_string(threads) + ", must be >= 1";
  for (const RobustLoss& loss : losses) {
    if (loss.kind != RobustLoss::Kind::kNone && !(loss.scale > 0.0))
      return "solver.losses: scale " + std::to_string(loss.scale) + ", must be > 0";
  }
  return gnc.check();
}

namespace {

// ----------------------------------------------------------------------------------------------------
// Which poses the gauge holds, and which poses nothing ties to it.

struct UnionFind {
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
  std::vector<std::size_t> parent;
};

// The poses held constant: the fixed ones; else, when no prior or absolute position fixes the gauge,
// the first pose.
std::vector<std::size_t> anchor_slots(const PoseGraph& graph) {
  std::vector<std::size_t> anchors;
  for (std::size_t i = 0; i < graph.poses().size(); ++i) {
    if (graph.poses()[i].fixed) anchors.push_back(i);
  }
  if (anchors.empty() && graph.priors.empty() && graph.positions.empty() && !graph.poses().empty()) {
    anchors.push_back(0);
  }
  return anchors;
}

std::size_t slot_or_throw(const PoseGraph& graph, Key id, const std::string& what,
                          const posegraph::SourceRef& source) {
  if (auto slot = graph.pose_slot(id)) return *slot;
  std::ostringstream s;
  s << what << " names pose " << id << ", which the graph does not have";
  throw core::InputError(source.file, std::nullopt, s.str(),
                         source.line ? std::optional<uint64_t>(source.line) : std::nullopt);
}

std::size_t landmark_slot_or_throw(const PoseGraph& graph, Key id, const std::string& what,
                                   const posegraph::SourceRef& source) {
  if (auto slot = graph.landmark_slot(id)) return *slot;
  std::ostringstream s;
  s << what << " names landmark " << id << ", which the graph does not have";
  throw core::InputError(source.file, std::nullopt, s.str(),
                         source.line ? std::optional<uint64_t>(source.line) : std::nullopt);
}

std::string pair_name(const char* what, Key a, Key b) {
  std::ostringstream s;
  s << what << " " << a << "->" << b;
  return s.str();
}

}  // namespace

std::vector<Key> unconstrained_poses(const PoseGraph& graph) {
  const std::size_t n = graph.poses().size();
  UnionFind sets(n + graph.landmarks().size() + 1);
  const std::size_t root = n + graph.landmarks().size();  // the gauge
  for (std::size_t slot : anchor_slots(graph)) sets.join(slot, root);
  auto pose = [&](Key id, const char* what, const posegraph::SourceRef& src) {
    return slot_or_throw(graph, id, what, src);
  };
  for (const auto& f : graph.priors) sets.join(pose(f.id, "prior", f.source), root);
  for (const auto& f : graph.positions) sets.join(pose(f.id, "position", f.source), root);
  for (const auto& e : graph.edges) sets.join(pose(e.from, "edge", e.source), pose(e.to, "edge", e.source));
  for (const auto& e : graph.planar_constraints)
    sets.join(pose(e.from, "planar constraint", e.source), pose(e.to, "planar constraint", e.source));
  for (const auto& e : graph.camera_constraints)
    sets.join(pose(e.from, "camera constraint", e.source), pose(e.to, "camera constraint", e.source));
  for (const auto& o : graph.observations) {
    sets.join(pose(o.pose, "observation", o.source),
              n + landmark_slot_or_throw(graph, o.landmark, "observation", o.source));
  }
  std::vector<Key> loose;
  const std::size_t gauge = sets.find(root);
  for (std::size_t i = 0; i < n; ++i) {
    if (sets.find(i) != gauge) loose.push_back(graph.poses()[i].id);
  }
  return loose;
}

namespace {

// ----------------------------------------------------------------------------------------------------
// The parameter blocks: one position and one orientation block per pose, one point per landmark.

struct State {
  std::vector<std::array<double, 3>> p;
  std::vector<std::array<double, 4>> q;  // Eigen order (x, y, z, w)
  std::vector<double> theta;             // 2-D
  std::vector<std::array<double, 3>> l;

  explicit State(const PoseGraph& graph) {
    for (const auto& v : graph.poses()) {
      p.push_back({v.T_world_body.p_m.x(), v.T_world_body.p_m.y(), v.T_world_body.p_m.z()});
      const Eigen::Quaterniond q_n = v.T_world_body.q.normalized();
      q.push_back({q_n.x(), q_n.y(), q_n.z(), q_n.w()});
      theta.push_back(posegraph::yaw_of(q_n));
    }
    for (const auto& v : graph.landmarks()) l.push_back({v.p_world_m.x(), v.p_world_m.y(), v.p_world_m.z()});
  }

  void write_back(PoseGraph& graph) const {
    auto& poses = graph.poses();
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (graph.planar()) {
        poses[i].T_world_body = posegraph::planar_pose(p[i][0], p[i][1], factors::wrap_angle(theta[i]));
      } else {
        poses[i].T_world_body.p_m = Eigen::Vector3d(p[i][0], p[i][1], p[i][2]);
        poses[i].T_world_body.q = Eigen::Quaterniond(q[i][3], q[i][0], q[i][1], q[i][2]).normalized();
      }
    }
    auto& landmarks = graph.landmarks();
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      landmarks[i].p_world_m = Eigen::Vector3d(l[i][0], l[i][1], graph.planar() ? 0.0 : l[i][2]);
    }
  }
};

ceres::LossFunction* make_loss(const RobustLoss& loss) {
  switch (loss.kind) {
    case RobustLoss::Kind::kNone:
      return nullptr;
    case RobustLoss::Kind::kHuber:
      return new ceres::HuberLoss(loss.scale);
    case RobustLoss::Kind::kCauchy:
      return new ceres::CauchyLoss(loss.scale);
    case RobustLoss::Kind::kSoftL1:
      return new ceres::SoftLOneLoss(loss.scale);
    case RobustLoss::Kind::kTukey:
      return new ceres::TukeyLoss(loss.scale);
  }
  return nullptr;
}

template <int N>
Eigen::Matrix<double, N, N> whitener(const Eigen::MatrixXd& information, const std::string& name,
                                     const posegraph::SourceRef& source) {
  Eigen::Matrix<double, N, N> U;
  if (information.rows() != N || information.cols() != N || !factors::upper_factor<N>(information, U)) {
    std::ostringstream s;
    s << name << ": information matrix is not a positive definite " << N << "x" << N
      << " matrix (check or repair it with posegraph::check_information, slam-batch --information)";
    throw core::InputError(source.file, std::nullopt, s.str(),
                           source.line ? std::optional<uint64_t>(source.line) : std::nullopt);
  }
  return U;
}

struct LoopClosureBlock {
  std::size_t edge = 0;
  ceres::ResidualBlockId id = nullptr;
  ceres::LossFunctionWrapper* loss = nullptr;  // owned by the problem
  double weight = 1.0;
};

class ProblemBuilder {
 public:
  ProblemBuilder(PoseGraph& graph, const SolverOptions& options, State& state, ceres::Problem& problem)
      : graph_(graph), options_(options), state_(state), problem_(problem) {}

  std::vector<LoopClosureBlock> build() {
    const bool planar = graph_.planar();
    if (planar && (!graph_.depths.empty() || !graph_.roll_pitch.empty() ||
                   !graph_.planar_constraints.empty() || !graph_.camera_constraints.empty())) {
      throw core::UsageError(
          "a 2-D graph cannot hold depth, roll/pitch, planar (sonar) or camera factors; make it 3-D");
    }
    std::vector<LoopClosureBlock> loops;
    for (std::size_t k = 0; k < graph_.edges.size(); ++k) {
      const auto& e = graph_.edges[k];
      const std::string name = posegraph::describe_edge(e);
      const std::size_t a = slot_or_throw(graph_, e.from, name, e.source);
      const std::size_t b = slot_or_throw(graph_, e.to, name, e.source);
      if (a == b) {
        throw core::InputError(e.source.file, std::nullopt, name + " joins a pose to itself",
                               e.source.line ? std::optional<uint64_t>(e.source.line) : std::nullopt);
      }
      const bool loop = e.kind == posegraph::EdgeKind::kLoopClosure;
      const FactorType type = loop ? FactorType::kLoopClosure : FactorType::kOdometry;
      ceres::LossFunction* loss = make_loss(options_.losses[static_cast<std::size_t>(type)]);
      ceres::LossFunctionWrapper* wrapper = nullptr;
      if (loop && options_.gnc.enabled) {
        wrapper = new ceres::LossFunctionWrapper(loss, ceres::TAKE_OWNERSHIP);
        loss = wrapper;
      }
      ceres::ResidualBlockId id;
      if (planar) {
        const auto U = whitener<3>(e.information, name, e.source);
        auto* cost =
            new ceres::AutoDiffCostFunction<factors::RelativePose2, 3, 2, 1, 2, 1>(new factors::RelativePose2(
                e.T_from_to.p_m.x(), e.T_from_to.p_m.y(), posegraph::yaw_of(e.T_from_to.q), U));
        id = problem_.AddResidualBlock(cost, loss, pos(a), &state_.theta[a], pos(b), &state_.theta[b]);
      } else {
        const auto U = whitener<6>(e.information, name, e.source);
        auto* cost = new ceres::AutoDiffCostFunction<factors::RelativePose3, 6, 3, 4, 3, 4>(
            new factors::RelativePose3(e.T_from_to, U));
        id = problem_.AddResidualBlock(cost, loss, pos(a), rot(a), pos(b), rot(b));
      }
      if (wrapper) loops.push_back({k, id, wrapper, 1.0});
    }
    for (const auto& f : graph_.priors) {
      const std::string name = "prior on " + std::to_string(f.id);
      const std::size_t a = slot_or_throw(graph_, f.id, name, f.source);
      ceres::LossFunction* loss = make_loss(options_.losses[static_cast<std::size_t>(FactorType::kPrior)]);
      if (planar) {
        const auto U = whitener<3>(f.information, name, f.source);
        problem_.AddResidualBlock(
            new ceres::AutoDiffCostFunction<factors::PosePrior2, 3, 2, 1>(new factors::PosePrior2(
                f.T_world_body.p_m.x(), f.T_world_body.p_m.y(), posegraph::yaw_of(f.T_world_body.q), U)),
            loss, pos(a), &state_.theta[a]);
      } else {
        const auto U = whitener<6>(f.information, name, f.source);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::PosePrior3, 6, 3, 4>(
                                      new factors::PosePrior3(f.T_world_body, U)),
                                  loss, pos(a), rot(a));
      }
    }
    for (const auto& f : graph_.depths) {
      const std::string name = "depth on " + std::to_string(f.id);
      const std::size_t a = slot_or_throw(graph_, f.id, name, f.source);
      if (!(f.sigma_m > 0.0) || !std::isfinite(f.depth_m)) {
        throw core::InputError(f.source.file, std::nullopt, name + ": depth not finite or sigma not > 0");
      }
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<factors::Depth, 1, 3>(new factors::Depth(f.depth_m, f.sigma_m)),
          make_loss(options_.losses[static_cast<std::size_t>(FactorType::kDepth)]), pos(a));
    }
    for (const auto& f : graph_.roll_pitch) {
      const std::string name = "roll/pitch on " + std::to_string(f.id);
      const std::size_t a = slot_or_throw(graph_, f.id, name, f.source);
      const auto U = whitener<2>(f.information, name, f.source);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::RollPitch, 2, 4>(
                                    new factors::RollPitch(f.roll_rad, f.pitch_rad, U)),
                                make_loss(options_.losses[static_cast<std::size_t>(FactorType::kRollPitch)]),
                                rot(a));
    }
    for (const auto& f : graph_.positions) {
      const std::string name = "position on " + std::to_string(f.id);
      const std::size_t a = slot_or_throw(graph_, f.id, name, f.source);
      ceres::LossFunction* loss = make_loss(options_.losses[static_cast<std::size_t>(FactorType::kPosition)]);
      if (planar || f.horizontal_only) {
        const auto U = whitener<2>(f.information.topLeftCorner<2, 2>(), name, f.source);
        // The block is 2 wide in a planar graph and 3 wide (z unused here) in a 3-D one.
        ceres::CostFunction* cost = planar ? static_cast<ceres::CostFunction*>(
                                                 new ceres::AutoDiffCostFunction<factors::Position<2>, 2, 2>(
                                                     new factors::Position<2>(f.p_world_m, U)))
                                           : new ceres::AutoDiffCostFunction<factors::Position<2>, 2, 3>(
                                                 new factors::Position<2>(f.p_world_m, U));
        problem_.AddResidualBlock(cost, loss, pos(a));
      } else {
        const auto U = whitener<3>(f.information, name, f.source);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::Position<3>, 3, 3>(
                                      new factors::Position<3>(f.p_world_m, U)),
                                  loss, pos(a));
      }
    }
    for (const auto& f : graph_.planar_constraints) {
      const std::string name = pair_name("planar constraint", f.from, f.to);
      const std::size_t a = slot_or_throw(graph_, f.from, name, f.source);
      const std::size_t b = slot_or_throw(graph_, f.to, name, f.source);
      const auto U = whitener<3>(f.information, name, f.source);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::Planar, 3, 3, 4, 3, 4>(
                                    new factors::Planar(f.dx_m, f.dy_m, f.dyaw_rad, U)),
                                make_loss(options_.losses[static_cast<std::size_t>(FactorType::kPlanar)]),
                                pos(a), rot(a), pos(b), rot(b));
    }
    for (const auto& f : graph_.camera_constraints) {
      const std::string name = pair_name("camera constraint", f.from, f.to);
      const std::size_t a = slot_or_throw(graph_, f.from, name, f.source);
      const std::size_t b = slot_or_throw(graph_, f.to, name, f.source);
      const auto U = whitener<5>(f.information, name, f.source);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::Camera, 5, 3, 4, 3, 4>(
                                    new factors::Camera(f.azimuth_rad, f.elevation_rad, f.q_from_to, U)),
                                make_loss(options_.losses[static_cast<std::size_t>(FactorType::kCamera)]),
                                pos(a), rot(a), pos(b), rot(b));
    }
    for (const auto& o : graph_.observations) {
      const std::string name = pair_name("observation", o.pose, o.landmark);
      const std::size_t a = slot_or_throw(graph_, o.pose, name, o.source);
      const std::size_t m = landmark_slot_or_throw(graph_, o.landmark, name, o.source);
      ceres::LossFunction* loss = make_loss(options_.losses[static_cast<std::size_t>(FactorType::kLandmark)]);
      if (planar) {
        const auto U = whitener<2>(o.information.topLeftCorner<2, 2>(), name, o.source);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::Landmark2, 2, 2, 1, 2>(
                                      new factors::Landmark2(o.p_body_m.head<2>(), U)),
                                  loss, pos(a), &state_.theta[a], state_.l[m].data());
      } else {
        const auto U = whitener<3>(o.information, name, o.source);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<factors::Landmark3, 3, 3, 4, 3>(
                                      new factors::Landmark3(o.p_body_m, U)),
                                  loss, pos(a), rot(a), state_.l[m].data());
      }
    }
    // Orientation manifolds, and the gauge.
    if (!planar) {
      for (std::size_t i = 0; i < state_.q.size(); ++i) {
        if (problem_.HasParameterBlock(rot(i))) problem_.SetManifold(rot(i), &quaternion_manifold_);
      }
    }
    for (std::size_t slot : anchor_slots(graph_)) {
      if (problem_.HasParameterBlock(pos(slot))) problem_.SetParameterBlockConstant(pos(slot));
      double* r = planar ? &state_.theta[slot] : rot(slot);
      if (problem_.HasParameterBlock(r)) problem_.SetParameterBlockConstant(r);
    }
    return loops;
  }

  double* pos(std::size_t slot) { return state_.p[slot].data(); }
  double* rot(std::size_t slot) { return state_.q[slot].data(); }

 private:
  PoseGraph& graph_;
  const SolverOptions& options_;
  State& state_;
  ceres::Problem& problem_;
  // Shared by every orientation block; the problem does not own it (Problem::Options below).
  factors::RightQuaternionManifold quaternion_manifold_;
};

// Progress lines on stderr (stdout may be a data stream in a pipeline).
class StderrProgress : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    std::fprintf(stderr, "slam: iteration %3d  cost %.10g  change %.3g  |gradient| %.3g  trust radius %.3g\n",
                 s.iteration, s.cost, s.cost_change, s.gradient_max_norm, s.trust_region_radius);
    return ceres::SOLVER_CONTINUE;
  }
};

ceres::Solver::Options solver_options(const SolverOptions& o, bool has_landmarks) {
  ceres::Solver::Options s;
  s.trust_region_strategy_type =
      o.minimizer == SolverOptions::Minimizer::kDogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  switch (o.linear) {
    case SolverOptions::Linear::kSparseCholesky:
      s.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      break;
    case SolverOptions::Linear::kSparseSchur:
      s.linear_solver_type = has_landmarks ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
      break;
    case SolverOptions::Linear::kIterativeSchur:
      s.linear_solver_type = has_landmarks ? ceres::ITERATIVE_SCHUR : ceres::CGNR;
      break;
  }
  s.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  s.max_num_iterations = o.max_iterations;
  s.function_tolerance = o.function_tolerance;
  s.gradient_tolerance = o.gradient_tolerance;
  s.parameter_tolerance = o.parameter_tolerance;
  s.num_threads = o.threads;
  s.logging_type = ceres::SILENT;
  s.minimizer_progress_to_stdout = false;
  return s;
}

// Whitened squared residual r^T Omega r of a block, without its loss.
double squared_residual(ceres::Problem& problem, ceres::ResidualBlockId id) {
  double cost = 0.0;
  problem.EvaluateResidualBlock(id, /*apply_loss_function=*/false, &cost, nullptr, nullptr);
  return 2.0 * cost;
}

void set_weight(LoopClosureBlock& block, double weight, const RobustLoss& base) {
  block.weight = weight;
  // A weight of exactly 0 would give Ceres a zero loss derivative; 1e-12 removes the factor just as well.
  block.loss->Reset(new ceres::ScaledLoss(make_loss(base), std::max(weight, 1e-12), ceres::TAKE_OWNERSHIP),
                    ceres::TAKE_OWNERSHIP);
}

}  // namespace

SolveReport optimize(PoseGraph& graph, const SolverOptions& options) {
  if (auto problem = options.check()) throw core::UsageError(*problem);
  SolveReport report;
  if (graph.poses().empty()) throw core::InputError("", std::nullopt, "the graph has no poses");
  if (const auto loose = unconstrained_poses(graph); !loose.empty()) {
    std::ostringstream s;
    s << loose.size() << " pose" << (loose.size() == 1 ? " is" : "s are")
      << " unconstrained: no chain of factors connects ";
    for (std::size_t i = 0; i < std::min<std::size_t>(loose.size(), 10); ++i)
      s << (i ? ", " : "") << loose[i];
    if (loose.size() > 10) s << ", ...";
    s << " to the anchored poses or to an absolute factor";
    throw core::InputError("", std::nullopt, s.str());
  }

  State state(graph);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ProblemBuilder builder(graph, options, state, problem);
  std::vector<LoopClosureBlock> loops = builder.build();
  for (std::size_t slot : anchor_slots(graph)) report.anchored.push_back(graph.poses()[slot].id);
  report.residual_blocks = static_cast<std::size_t>(problem.NumResidualBlocks());
  report.parameter_blocks = static_cast<std::size_t>(problem.NumParameterBlocks());

  ceres::Solver::Options ceres_options = solver_options(options, !graph.landmarks().empty());
  StderrProgress progress;
  if (options.verbose) {
    ceres_options.callbacks.push_back(&progress);
    ceres_options.update_state_every_iteration = false;
  }
  const auto start = std::chrono::steady_clock::now();
  ceres::Solver::Summary summary;
  bool first = true;
  auto solve = [&](const ceres::Solver::Options& o) {
    ceres::Solve(o, &problem, &summary);
    if (first) report.initial_cost = summary.initial_cost;
    first = false;
    report.iterations += static_cast<int>(summary.iterations.size()) - 1;
  };

  if (options.gnc.enabled && !loops.empty()) {
    // GNC-TLS (Yang et al. 2020, section IV): start from the least-squares solution, then raise mu and
    // re-weight until every weight is 0 or 1.
    const RobustLoss base = options.losses[static_cast<std::size_t>(FactorType::kLoopClosure)];
    const int dof = graph.planar() ? 3 : 6;
    const double c2 = core::chi_square_quantile(options.gnc.inlier_probability, dof);
    ceres::Solver::Options inner = ceres_options;
    inner.max_num_iterations = options.gnc.inner_iterations;
    inner.function_tolerance = std::max(options.function_tolerance, options.gnc.inner_function_tolerance);
    solve(inner);
    double r2_max = 0.0;
    for (auto& block : loops) r2_max = std::max(r2_max, squared_residual(problem, block.id));
    if (2.0 * r2_max > c2) {
      double mu = c2 / (2.0 * r2_max - c2);
      for (int outer = 0; outer < options.gnc.max_outer_iterations; ++outer) {
        bool binary = true;
        for (auto& block : loops) {
          const double r2 = squared_residual(problem, block.id);
          double w;
          if (r2 <= mu / (mu + 1.0) * c2) {
            w = 1.0;
          } else if (r2 >= (mu + 1.0) / mu * c2) {
            w = 0.0;
          } else {
            w = std::sqrt(c2 * mu * (mu + 1.0) / r2) - mu;
          }
          set_weight(block, w, base);
          binary = binary && (w < 1e-4 || w > 1.0 - 1e-4);
        }
        report.gnc_outer_iterations = outer + 1;
        if (options.verbose) {
          std::fprintf(stderr, "slam: gnc %d mu %.4g, loop-closure weight/squared residual:", outer, mu);
          for (auto& b : loops) std::fprintf(stderr, " %.2f/%.3g", b.weight, squared_residual(problem, b.id));
          std::fprintf(stderr, "\n");
        }
        solve(inner);
        if (binary) break;
        mu *= options.gnc.mu_step;
      }
    }
    for (auto& block : loops) {
      if (block.weight < 0.5) {
        set_weight(block, 0.0, base);
        report.rejected_loop_closures.push_back(block.edge);
      } else {
        set_weight(block, 1.0, base);
      }
    }
  }
  solve(ceres_options);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.final_cost = summary.final_cost;
  if (options.verbose) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  report.termination = summary.message;
  report.converged = summary.termination_type == ceres::CONVERGENCE;

  if (options.covariances) {
    ceres::Covariance::Options cov_options;
    cov_options.algorithm_type = ceres::SPARSE_QR;
    cov_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    cov_options.num_threads = options.threads;
    ceres::Covariance covariance(cov_options);
    std::vector<std::pair<const double*, const double*>> blocks;
    const bool planar = graph.planar();
    for (std::size_t i = 0; i < state.p.size(); ++i) {
      const double* r = planar ? &state.theta[i] : state.q[i].data();
      blocks.emplace_back(state.p[i].data(), state.p[i].data());
      blocks.emplace_back(state.p[i].data(), r);
      blocks.emplace_back(r, r);
    }
    for (auto& l : state.l) blocks.emplace_back(l.data(), l.data());
    if (!covariance.Compute(blocks, &problem)) {
      throw core::InputError("", std::nullopt,
                             "the marginal covariances cannot be computed: the information matrix of the "
                             "solution is rank deficient (a pose or landmark is not fully observed)");
    }
    const int t = planar ? 2 : 3;
    const int r_dim = planar ? 1 : 3;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    for (std::size_t i = 0; i < state.p.size(); ++i) {
      const double* r = planar ? &state.theta[i] : state.q[i].data();
      RowMajor pp(t, t), pr(t, r_dim), rr(r_dim, r_dim);
      covariance.GetCovarianceBlockInTangentSpace(state.p[i].data(), state.p[i].data(), pp.data());
      covariance.GetCovarianceBlockInTangentSpace(state.p[i].data(), r, pr.data());
      covariance.GetCovarianceBlockInTangentSpace(r, r, rr.data());
      PoseCovariance c;
      c.id = graph.poses()[i].id;
      c.covariance.resize(t + r_dim, t + r_dim);
      c.covariance.topLeftCorner(t, t) = pp;
      c.covariance.topRightCorner(t, r_dim) = pr;
      c.covariance.bottomLeftCorner(r_dim, t) = pr.transpose();
      c.covariance.bottomRightCorner(r_dim, r_dim) = rr;
      report.pose_covariances.push_back(std::move(c));
    }
    for (std::size_t i = 0; i < state.l.size(); ++i) {
      RowMajor ll(t, t);
      covariance.GetCovarianceBlockInTangentSpace(state.l[i].data(), state.l[i].data(), ll.data());
      LandmarkCovariance c;
      c.id = graph.landmarks()[i].id;
      c.covariance.topLeftCorner(t, t) = ll;
      report.landmark_covariances.push_back(c);
    }
  }
  state.write_back(graph);
  return report;
}

}  // namespace auvkit::slam
