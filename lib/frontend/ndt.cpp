#include "frontend/ndt.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::frontend {
namespace {

constexpr const char* kStage = "ndt";

std::string describe(const char* field, double value, const char* rule) {
  std::ostringstream s;
  s << "ndt." << field << " = " << value << ", must be " << rule;
  return s.str();
}

bool finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

void require_finite(std::span<const Eigen::Vector2d> points, const char* what) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!finite(points[i])) {
      std::ostringstream s;
      s << kStage << ": " << what << " point " << i << " is not finite";
      throw core::UsageError(s.str());
    }
  }
}

// -s(T) with its gradient and Hessian in (tx, ty, theta), plus what acceptance and the information need.
struct Evaluation {
  double cost = 0;  // -s
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  int matched = 0;
  Eigen::Matrix3d gn_information = Eigen::Matrix3d::Zero();  // sum over grids of J^T W J, gated points
  double gated_chi2 = 0;                                     // sum of q over those residuals
  int gated_residuals = 0;
};

// For x = (a, b):  T(x) = (c a - s b + tx, s a + c b + ty),
//   J = dT/d(tx, ty, theta) = [1 0 -s a - c b; 0 1 c a - s b],  d2T/dtheta2 = (-c a + s b, -s a - c b).
// Per point and grid, e = exp(-q/2), q = d^T W d, d = T(x) - mu, W = Sigma^-1:
//   d(-e)/dp_k       = e d^T W J_k
//   d2(-e)/dp_k dp_l = e [ -(d^T W J_k)(d^T W J_l) + J_l^T W J_k + d^T W d2T/dp_k dp_l ]
// (Biber & Strasser eqs. 4-6 with the sign of a cost).
//
// `cells`, when given, holds the cell of every (point, grid) pair fixed at the start of a Newton iteration
// (point-major): the score with cells looked up afresh jumps where a point crosses a cell edge, and a line
// search on it stalls; with the cells held fixed it is smooth, and the next iteration re-associates.
using Association = std::vector<const NdtMap::Cell*>;

Association associate(const NdtMap& map, std::span<const Eigen::Vector2d> scan, const Planar& T) {
  Association cells;
  cells.reserve(scan.size() * map.grid_count());
  const double c = std::cos(T.yaw_rad), s = std::sin(T.yaw_rad);
  for (const Eigen::Vector2d& x : scan) {
    const Eigen::Vector2d Tx(c * x.x() - s * x.y() + T.x_m, s * x.x() + c * x.y() + T.y_m);
    for (int g = 0; g < map.grid_count(); ++g) cells.push_back(map.cell_at(g, Tx));
  }
  return cells;
}

Evaluation evaluate(const NdtMap& map, std::span<const Eigen::Vector2d> scan, const Planar& T,
                    bool derivatives, const Association* cells = nullptr) {
  Evaluation out;
  std::size_t k = 0;
  const double c = std::cos(T.yaw_rad), s = std::sin(T.yaw_rad);
  const double gate2 = map.options().match_gate_sigma * map.options().match_gate_sigma;
  for (const Eigen::Vector2d& x : scan) {
    const double a = x.x(), b = x.y();
    const Eigen::Vector2d Tx(c * a - s * b + T.x_m, s * a + c * b + T.y_m);
    Eigen::Matrix<double, 2, 3> J;
    J << 1, 0, -s * a - c * b, 0, 1, c * a - s * b;
    const Eigen::Vector2d d2_theta(-c * a + s * b, -s * a - c * b);
    bool matched = false;
    for (int g = 0; g < map.grid_count(); ++g) {
      const NdtMap::Cell* cell = cells ? (*cells)[k++] : map.cell_at(g, Tx);
      if (cell == nullptr) continue;
      const Eigen::Vector2d d = Tx - cell->mean;
      const Eigen::Vector2d Wd = cell->information * d;
      const double q = d.dot(Wd);
      const double e = std::exp(-0.5 * q);
      out.cost -= e;
      if (q < gate2) {
        matched = true;
        out.gn_information += J.transpose() * cell->information * J;
        out.gated_chi2 += q;
        ++out.gated_residuals;
      }
      if (!derivatives || e < 1e-12) continue;
      const Eigen::Vector3d dq = J.transpose() * Wd;  // d^T W J_k
      out.gradient += e * dq;
      out.hessian += e * (-dq * dq.transpose() + J.transpose() * cell->information * J);
      out.hessian(2, 2) += e * Wd.dot(d2_theta);
    }
    if (matched) ++out.matched;
  }
  return out;
}

Planar add(const Planar& a, const Eigen::Vector3d& step) {
  return {a.x_m + step.x(), a.y_m + step.y(), geo::wrap_pi(a.yaw_rad + step.z())};
}

struct Solve {
  Planar T;
  double cost = 0;
  int iterations = 0;
  bool converged = false;
};

// Newton iterations on -s from `start`, cells re-associated every iteration. An indefinite Hessian is shifted
// to positive definite (Biber & Strasser sec. III-B); a step that does not lower the cost is halved (at most
// 12 times; then we are at a stationary point to the step tolerance and call it converged).
Solve newton(const NdtMap& map, std::span<const Eigen::Vector2d> scan, const Planar& start) {
  const NdtOptions& o = map.options();
  Solve out{start, 0, 0, false};
  for (int it = 0; it < o.max_iterations; ++it) {
    out.iterations = it + 1;
    const Association cells = associate(map, scan, out.T);
    const Evaluation ev = evaluate(map, scan, out.T, true, &cells);
    out.cost = ev.cost;
    if (ev.cost == 0) return out;  // no point lands in a populated cell: nothing to climb
    // Saddle-free Newton: the Hessian's eigenvalues by magnitude, floored at 1e-3 of the largest, so
    // that the step always descends and a flat direction does not send it off the map; then the step
    // is clipped to half a cell (and the rotation that moves a point 10 m out by half a cell), the range
    // over which the local quadratic model of a cell's Gaussian means anything.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (ev.hessian + ev.hessian.transpose()));
    Eigen::Vector3d lambda = es.eigenvalues().cwiseAbs();
    const double largest = lambda.maxCoeff();
    if (!(largest > 0)) break;
    lambda = lambda.cwiseMax(1e-3 * largest);
    Eigen::Vector3d step = -(es.eigenvectors() * lambda.cwiseInverse().asDiagonal() *
                             es.eigenvectors().transpose() * ev.gradient);
    if (!step.allFinite()) break;
    const double max_translation = 0.5 * o.cell_m, max_rotation = 0.05 * o.cell_m;
    const double clip =
        std::max({1.0, step.head<2>().norm() / max_translation, std::abs(step.z()) / max_rotation});
    step /= clip;
    bool lowered = false;
    for (int halving = 0; halving <= 12; ++halving) {
      const Planar trial = add(out.T, step);
      if (evaluate(map, scan, trial, false, &cells).cost <= ev.cost) {
        out.T = trial;
        lowered = true;
        break;
      }
      step *= 0.5;
    }
    const bool small =
        step.head<2>().norm() < o.step_tolerance_m && std::abs(step.z()) < o.step_tolerance_rad;
    if (small || !lowered) {
      out.converged = true;
      break;
    }
  }
  out.cost = evaluate(map, scan, out.T, false).cost;
  return out;
}

Solve solve_coarse_to_fine(const NdtMap& map, std::span<const Eigen::Vector2d> scan, const Planar& start) {
  Planar from = start;
  if (const NdtMap* coarse = map.coarser()) from = solve_coarse_to_fine(*coarse, scan, start).T;
  return newton(map, scan, from);
}

// Scan points at T in a populated cell of any grid.
int count_covered(const NdtMap& map, std::span<const Eigen::Vector2d> scan, const Planar& T) {
  const double c = std::cos(T.yaw_rad), s = std::sin(T.yaw_rad);
  int n = 0;
  for (const Eigen::Vector2d& x : scan) {
    const Eigen::Vector2d Tx(c * x.x() - s * x.y() + T.x_m, s * x.x() + c * x.y() + T.y_m);
    for (int g = 0; g < map.grid_count(); ++g) {
      if (map.cell_at(g, Tx)) {
        ++n;
        break;
      }
    }
  }
  return n;
}

void fill_scores(NdtResult& r, const Evaluation& ev, int grids, const NdtOptions& o) {
  const double denominator = static_cast<double>(r.scan_points) * grids;
  r.normalised_score = denominator > 0 ? -ev.cost / denominator : 0.0;
  r.matched = ev.matched;
  const int m = ev.gated_residuals;
  if (m >= 2) {
    // Variance factor: chi2 per degree of freedom of the 2-D residuals after fitting 3 parameters.
    const double sigma0_2 = std::max(ev.gated_chi2 / std::max(1, 2 * m - 3), 1e-6);
    r.information = o.information_scale / sigma0_2 * ev.gn_information / grids;
  }
}

void decide(NdtResult& r, const NdtOptions& o) {
  std::ostringstream why;
  const double fraction = r.scan_points > 0 ? static_cast<double>(r.matched) / r.scan_points : 0.0;
  if (r.normalised_score < o.min_normalised_score) {
    r.rejection = NdtRejection::kLowScore;
    why << "normalised score " << r.normalised_score << " < min_normalised_score " << o.min_normalised_score;
  } else if (r.matched < o.min_matched || fraction < o.min_matched_fraction) {
    r.rejection = NdtRejection::kFewMatched;
    why << "matched " << r.matched << " of " << r.scan_points << " points (need >= " << o.min_matched
        << " and fraction >= " << o.min_matched_fraction << ")";
  } else {
    r.rejection = NdtRejection::kNone;
  }
  r.accepted = r.rejection == NdtRejection::kNone;
  r.why = why.str();
}

}  // namespace

const char* to_string(NdtRejection r) {
  switch (r) {
    case NdtRejection::kNone:
      return "accepted";
    case NdtRejection::kTooFewPoints:
      return "too_few_points";
    case NdtRejection::kNoConvergence:
      return "no_convergence";
    case NdtRejection::kLowScore:
      return "low_score";
    case NdtRejection::kFewMatched:
      return "few_matched_points";
  }
  return "?";
}

std::optional<std::string> NdtOptions::check() const {
  if (!(cell_m > 0) || !std::isfinite(cell_m)) return describe("cell_m", cell_m, "> 0");
  if (min_points_per_cell < 3) return describe("min_points_per_cell", min_points_per_cell, ">= 3");
  if (!(eigenvalue_ratio_floor > 0 && eigenvalue_ratio_floor <= 1))
    return describe("eigenvalue_ratio_floor", eigenvalue_ratio_floor, "in (0, 1]");
  if (!(min_variance_m2 > 0) || !std::isfinite(min_variance_m2))
    return describe("min_variance_m2", min_variance_m2, "> 0");
  if (coarse_levels < 0 || coarse_levels > 4) return describe("coarse_levels", coarse_levels, "in [0, 4]");
  if (max_iterations < 1) return describe("max_iterations", max_iterations, ">= 1");
  if (!(step_tolerance_m > 0)) return describe("step_tolerance_m", step_tolerance_m, "> 0");
  if (!(step_tolerance_rad > 0)) return describe("step_tolerance_rad", step_tolerance_rad, "> 0");
  for (std::size_t i = 0; i < guess_offsets.size(); ++i) {
    const Planar& g = guess_offsets[i];
    if (!std::isfinite(g.x_m) || !std::isfinite(g.y_m) || !std::isfinite(g.yaw_rad)) {
      return "ndt.guess_offsets[" + std::to_string(i) + "] is not finite";
    }
  }
  if (!(match_gate_sigma > 0) || !std::isfinite(match_gate_sigma))
    return describe("match_gate_sigma", match_gate_sigma, "> 0");
  if (!(min_normalised_score >= 0 && min_normalised_score <= 1))
    return describe("min_normalised_score", min_normalised_score, "in [0, 1]");
  if (min_matched < 1) return describe("min_matched", min_matched, ">= 1");
  if (!(min_matched_fraction >= 0 && min_matched_fraction <= 1))
    return describe("min_matched_fraction", min_matched_fraction, "in [0, 1]");
  if (!(information_scale > 0) || !std::isfinite(information_scale))
    return describe("information_scale", information_scale, "> 0");
  return std::nullopt;
}

NdtMap::NdtMap(std::span<const Eigen::Vector2d> reference_m, const NdtOptions& options) : options_(options) {
  if (const auto problem = options_.check()) throw core::UsageError(std::string(kStage) + ": " + *problem);
  require_finite(reference_m, "reference");
  if (reference_m.empty()) return;
  if (options_.coarse_levels > 0) {
    NdtOptions coarse = options_;
    coarse.cell_m *= 2;
    coarse.coarse_levels -= 1;
    coarser_.emplace_back(reference_m, coarse);
  }
  Eigen::Vector2d lo = reference_m[0], hi = reference_m[0];
  for (const auto& p : reference_m) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double cell = options_.cell_m;
  const double half = 0.5 * cell;
  const std::vector<Eigen::Vector2d> shifts =
      options_.shifted_grids ? std::vector<Eigen::Vector2d>{{0, 0}, {half, 0}, {0, half}, {half, half}}
                             : std::vector<Eigen::Vector2d>{{0, 0}};
  // A dense grid: one frame's points span metres to tens of metres. Refuse a span that would need more
  // than kMaxCells cells (points in the wrong frame or unit) rather than allocate gigabytes.
  constexpr double kMaxCells = 4e6;
  const double cells = ((hi.x() - lo.x()) / cell + 3) * ((hi.y() - lo.y()) / cell + 3);
  if (!(cells <= kMaxCells)) {
    std::ostringstream s;
    s << kStage << ": reference points span " << hi.x() - lo.x() << " m x " << hi.y() - lo.y() << " m, "
      << cells << " cells of " << cell << " m (at most " << kMaxCells
      << "): points in the wrong frame or unit?";
    throw core::UsageError(s.str());
  }
  for (const Eigen::Vector2d& shift : shifts) {
    Grid grid;
    // One cell of margin so that a shifted grid still covers every point.
    grid.origin_m = lo - Eigen::Vector2d::Constant(cell) + shift;
    grid.cols = static_cast<int>(std::floor((hi.x() - grid.origin_m.x()) / cell)) + 1;
    grid.rows = static_cast<int>(std::floor((hi.y() - grid.origin_m.y()) / cell)) + 1;
    std::vector<std::vector<int>> members(static_cast<std::size_t>(grid.cols) * grid.rows);
    for (std::size_t i = 0; i < reference_m.size(); ++i) {
      const Eigen::Vector2d u = (reference_m[i] - grid.origin_m) / cell;
      const int cx = static_cast<int>(std::floor(u.x())), cy = static_cast<int>(std::floor(u.y()));
      members[static_cast<std::size_t>(cy) * grid.cols + cx].push_back(static_cast<int>(i));
    }
    grid.slot.assign(members.size(), -1);
    for (std::size_t k = 0; k < members.size(); ++k) {
      const auto& idx = members[k];
      if (static_cast<int>(idx.size()) < options_.min_points_per_cell) continue;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (int i : idx) mean += reference_m[i];
      mean /= static_cast<double>(idx.size());
      Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
      for (int i : idx) cov += (reference_m[i] - mean) * (reference_m[i] - mean).transpose();
      cov /= static_cast<double>(idx.size() - 1);
      // Eigenvalue floor: the smaller at least ratio x the larger, both at least the point noise.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
      Eigen::Vector2d lambda = es.eigenvalues();
      const double floor =
          std::max(options_.min_variance_m2, options_.eigenvalue_ratio_floor * lambda.maxCoeff());
      lambda = lambda.cwiseMax(floor);
      Cell c;
      c.mean = mean;
      c.information = es.eigenvectors() * lambda.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
      c.points = static_cast<int>(idx.size());
      grid.slot[k] = static_cast<int>(grid.cells.size());
      grid.cells.push_back(c);
    }
    grids_.push_back(std::move(grid));
  }
}

const NdtMap::Cell* NdtMap::cell_at(int g, const Eigen::Vector2d& p) const {
  const Grid& grid = grids_[static_cast<std::size_t>(g)];
  const Eigen::Vector2d u = (p - grid.origin_m) / options_.cell_m;
  if (!(u.x() >= 0 && u.y() >= 0 && u.x() < grid.cols && u.y() < grid.rows)) return nullptr;
  const int k =
      grid.slot[static_cast<std::size_t>(static_cast<int>(u.y())) * grid.cols + static_cast<int>(u.x())];
  return k < 0 ? nullptr : &grid.cells[static_cast<std::size_t>(k)];
}

std::size_t NdtMap::cell_count() const {
  std::size_t n = 0;
  for (const auto& g : grids_) n += g.cells.size();
  return n;
}

NdtResult ndt_evaluate(const NdtMap& map, std::span<const Eigen::Vector2d> scan_m, const Planar& T_ref_scan) {
  require_finite(scan_m, "scan");
  NdtResult r;
  r.T_ref_scan = T_ref_scan;
  r.scan_points = static_cast<int>(scan_m.size());
  if (map.grid_count() == 0) {
    r.rejection = NdtRejection::kTooFewPoints;
    r.why = "reference has no points";
    return r;
  }
  fill_scores(r, evaluate(map, scan_m, T_ref_scan, false), map.grid_count(), map.options());
  r.covered = count_covered(map, scan_m, T_ref_scan);
  decide(r, map.options());
  return r;
}

NdtResult ndt_register(const NdtMap& map, std::span<const Eigen::Vector2d> scan_m, const Planar& prior) {
  require_finite(scan_m, "scan");
  if (!std::isfinite(prior.x_m) || !std::isfinite(prior.y_m) || !std::isfinite(prior.yaw_rad)) {
    throw core::UsageError(std::string(kStage) + ": the prior is not finite");
  }
  const NdtOptions& o = map.options();
  NdtResult r;
  r.T_ref_scan = prior;
  r.scan_points = static_cast<int>(scan_m.size());
  if (map.cell_count() == 0 || r.scan_points < o.min_matched) {
    r.rejection = NdtRejection::kTooFewPoints;
    std::ostringstream s;
    s << "scan has " << r.scan_points << " points and the reference " << map.cell_count()
      << " populated cells (need >= " << o.min_matched << " points and one cell)";
    r.why = s.str();
    return r;
  }
  std::optional<Solve> best;
  for (std::size_t i = 0; i <= o.guess_offsets.size(); ++i) {
    Planar start = prior;
    if (i > 0) {
      const Planar& off = o.guess_offsets[i - 1];
      start = {prior.x_m + off.x_m, prior.y_m + off.y_m, geo::wrap_pi(prior.yaw_rad + off.yaw_rad)};
    }
    const Solve s = solve_coarse_to_fine(map, scan_m, start);
    if (!s.converged) continue;
    ++r.converged_guesses;
    if (!best || s.cost < best->cost) {
      best = s;
      r.guess_index = static_cast<int>(i);
    }
  }
  if (!best) {
    r.rejection = NdtRejection::kNoConvergence;
    r.why = "no initial guess converged within ndt.max_iterations = " + std::to_string(o.max_iterations);
    return r;
  }
  r.T_ref_scan = best->T;
  r.iterations = best->iterations;
  fill_scores(r, evaluate(map, scan_m, best->T, false), map.grid_count(), o);
  r.covered = count_covered(map, scan_m, best->T);
  decide(r, o);
  return r;
}

posegraph::PlanarFactor to_planar_factor(const NdtResult& result, posegraph::Key from, posegraph::Key to) {
  if (!result.accepted) {
    throw core::UsageError(std::string(kStage) + ": registration " + std::to_string(from) + "->" +
                           std::to_string(to) + " was rejected (" + result.why + "); no factor");
  }
  posegraph::PlanarFactor f;
  f.from = from;
  f.to = to;
  f.dx_m = result.T_ref_scan.x_m;
  f.dy_m = result.T_ref_scan.y_m;
  f.dyaw_rad = result.T_ref_scan.yaw_rad;
  f.information = 0.5 * (result.information + result.information.transpose());
  f.kind = posegraph::EdgeKind::kLoopClosure;
  f.source.file = "sonar " + std::to_string(from) + "->" + std::to_string(to);
  return f;
}

}  // namespace auvkit::frontend
