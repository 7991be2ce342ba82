// 2-D normal distributions transform (NDT) registration of sonar feature points on the local plane, as
// the HAUV system aligns imaging-sonar frames (Johannsson, Kaess, Englot, Hover & Leonard, IROS 2010;
// Biber & Strasser, "The normal distributions transform", IROS 2003). Docs: docs/slam/frontends.md.
//
// The reference point set is binned into square cells; every cell with enough points gets the mean and
// the (eigenvalue-floored) covariance of its points. With shifted grids there are four such grids, offset
// by half a cell in x, in y and in both, so that every point sees four overlapping Gaussians and the score
// has no seams at cell edges. A transform T = (tx, ty, theta) maps a scan point x to T(x) = R(theta) x + t
// and scores it
//     s(T) = sum over grids, sum over points of exp(-q / 2),   q = d^T Sigma^-1 d,   d = T(x) - mu
// (mu, Sigma of the cell T(x) lands in). Newton iterations with the analytic gradient and Hessian of -s
// (Biber & Strasser sec. III; Magnusson's thesis, 2009, ch. 6) maximise s from each initial guess; the best
// converged solution wins. Acceptance is conservative (a wrong loop closure hurts more than a missing
// one): the normalised score s / (points x grids) and the number of matched points must both pass.
//
// Frames: both point sets are on the local plane (sonar_points.h); the result T_ref_scan is the pose of
// the scan's frame seen from the reference's frame, so with reference = keyframe `from` and scan =
// keyframe `to` it is the PlanarFactor from -> to.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "posegraph/graph.h"

namespace auvkit::frontend {

// A planar rigid transform: x' = R(yaw) x + (x, y).
struct Planar {
  double x_m = 0;
  double y_m = 0;
  double yaw_rad = 0;
};

struct NdtOptions {
  // Cell side, m. Default 1.0: HAUV sonar features cluster in blobs and edges a few decimetres to metres
  // across on a 5-20 m fan, so a 1 m cell holds several points of one structure and the score's basin is
  // about a cell wide. > 0.
  double cell_m = 1.0;
  // Cells with fewer reference points get no Gaussian (a covariance needs >= 3 points in 2-D). >= 3.
  // Default 3.
  int min_points_per_cell = 3;
  // The smaller covariance eigenvalue is raised to at least this fraction of the larger one (Magnusson
  // ch. 6.2: keeps points on a line from making a singular cell). In (0, 1]. Default 0.01.
  double eigenvalue_ratio_floor = 0.01;
  // Both eigenvalues are raised to at least this, m^2 (the point noise the covariance cannot be smaller
  // than). > 0. Default 0.0025 (5 cm).
  double min_variance_m2 = 0.0025;
  // Coarse-to-fine: the maps at 2, 4, .. x cell_m on which each guess is first solved, coarsest first
  // (Magnusson ch. 6.3: widens the basin of one guess from about half a cell to about one coarse cell).
  // 0 .. 4. Default 1.
  int coarse_levels = 1;
  // Four grids shifted by half a cell (true) or one grid (false). Default true.
  bool shifted_grids = true;
  // Newton iterations per initial guess, >= 1. Default 40.
  int max_iterations = 40;
  // A guess has converged when the Newton step is below both of these. m > 0, default 1e-4; rad > 0,
  // default 1e-5.
  double step_tolerance_m = 1e-4;
  double step_tolerance_rad = 1e-5;
  // Initial guesses: the prior, then the prior plus each of these offsets (x m, y m, yaw rad, added to
  // T_ref_scan's components).
  // Default: +-2 m in x and y, +-0.35 rad (20 deg) in yaw: an FLS fan is 5-20 m deep, dead reckoning
  // drifts a few metres between revisits, and the basin from one guess is about one cell.
  std::vector<Planar> guess_offsets = {{2, 0, 0},  {-2, 0, 0},   {0, 2, 0},
                                       {0, -2, 0}, {0, 0, 0.35}, {0, 0, -0.35}};
  // A scan point is matched when, in some grid, it lands in a populated cell within this Mahalanobis
  // distance of its mean. > 0. Default 2.5.
  double match_gate_sigma = 2.5;
  // Acceptance (measured on the synthetic hull scene of lib/frontend/tests, ~275 points a frame with 10 %
  // outliers and half the fan overlapping; docs/slam/frontends.md): true pairs score 0.13-0.21 and match
  // 87-132 points; pairs of different scenes and pairs without overlap reach 0.31 and 87. The score
  // alone does not separate them (line scenes align by chance), the matched count does, so:
  // normalised score s / (points x grids), in [0, 1]. Default 0.12.
  double min_normalised_score = 0.12;
  // Matched points, >= 1. Default 90 (scale it with the number of features a frame has).
  int min_matched = 90;
  // Matched points as a fraction of the scan's points, in [0, 1]. Default 0.25.
  double min_matched_fraction = 0.25;
  // Information = this x the variance-factor-scaled Gauss-Newton information of the matched points (see
  // NdtResult::information). > 0. Default 0.7: with 1.0 the mean NEES over 60 seeded trials of the
  // synthetic scene was 4.35 instead of 3 (the cell Gaussians and the scan points share the scene's
  // structure, so the residuals are not independent); 0.7 = 3 / 4.35 makes it consistent there.
  double information_scale = 0.7;

  // nullopt, or what is wrong: "ndt.cell_m = -1, must be > 0".
  std::optional<std::string> check() const;
};

// The reference scan's Gaussians: build once, register many scans against it.
class NdtMap {
 public:
  struct Cell {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d information = Eigen::Matrix2d::Identity();  // floored covariance, inverted
    int points = 0;
  };

  // Throws core::UsageError for bad options or a non-finite point.
  NdtMap(std::span<const Eigen::Vector2d> reference_m, const NdtOptions& options);

  // The populated cell of grid g (0 .. grid_count()-1) containing p, or nullptr.
  const Cell* cell_at(int g, const Eigen::Vector2d& p) const;
  int grid_count() const { return static_cast<int>(grids_.size()); }
  // Populated cells over all grids.
  std::size_t cell_count() const;
  const NdtOptions& options() const { return options_; }
  // The map at twice the cell size (coarse_levels - 1 levels below it), or nullptr.
  const NdtMap* coarser() const { return coarser_.empty() ? nullptr : &coarser_.front(); }

 private:
  struct Grid {
    Eigen::Vector2d origin_m;  // lower corner of cell (0, 0)
    int cols = 0, rows = 0;
    std::vector<int> slot;  // row-major: index into cells, or -1
    std::vector<Cell> cells;
  };
  NdtOptions options_;
  std::vector<Grid> grids_;
  std::vector<NdtMap> coarser_;  // zero or one element
};

enum class NdtRejection {
  kNone,           // accepted
  kTooFewPoints,   // the scan or the reference has fewer points than min_matched
  kNoConvergence,  // no initial guess converged within max_iterations
  kLowScore,       // normalised score below min_normalised_score
  kFewMatched,     // matched count or fraction below its threshold
};
// "accepted", "too_few_points", "no_convergence", "low_score", "few_matched_points" (summary keys).
const char* to_string(NdtRejection r);

struct NdtResult {
  // T_ref_scan: the scan frame's pose in the reference frame.
  Planar T_ref_scan;
  // Information of (x, y, yaw), PlanarFactor order. Gauss-Newton on the matched points' residuals
  // d_i = T(x_i) - mu_i with weights Sigma_i^-1, per grid, averaged over the grids:
  //     I = information_scale / sigma0^2 x (1 / grids) sum J_i^T Sigma_i^-1 J_i,
  //     sigma0^2 = sum d_i^T Sigma_i^-1 d_i / (2 m - 3)    (m matched residuals, the variance factor),
  // so a scan noisier than the cell covariances claim gets less information. Zero when nothing matched.
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  double normalised_score = 0;  // s / (scan points x grids), in [0, 1]
  int matched = 0;              // scan points matched (NdtOptions::match_gate_sigma)
  int scan_points = 0;
  int covered = 0;      // scan points in a populated cell of some grid (diagnostic)
  int iterations = 0;   // Newton iterations of the winning guess
  int guess_index = 0;  // 0 = the prior, i = the prior plus guess_offsets[i - 1]
  int converged_guesses = 0;
  bool accepted = false;
  NdtRejection rejection = NdtRejection::kNone;
  std::string why;  // "" when accepted, otherwise which test failed with its numbers
};

// Registers scan_m (points in the scan's frame) to the map from the prior T_ref_scan. Throws
// core::UsageError for a non-finite point or prior.
NdtResult ndt_register(const NdtMap& map, std::span<const Eigen::Vector2d> scan_m, const Planar& prior);

// The normalised score and matched count of a fixed transform (no optimisation): for the test of a
// pair at its predicted pose and for diagnostics.
NdtResult ndt_evaluate(const NdtMap& map, std::span<const Eigen::Vector2d> scan_m, const Planar& T_ref_scan);

// The PlanarFactor from -> to of an accepted result (reference = from, scan = to). Throws
// core::UsageError when the result was not accepted.
posegraph::PlanarFactor to_planar_factor(const NdtResult& result, posegraph::Key from, posegraph::Key to);

}  // namespace auvkit::frontend
