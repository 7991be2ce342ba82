#include "posegraph/information.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace auvkit::posegraph {

std::string to_string(InformationRepair repair) {
  switch (repair) {
    case InformationRepair::kReject:
      return "reject";
    case InformationRepair::kClipEigen:
      return "clip";
    case InformationRepair::kDropCoupling:
      return "decouple";
    case InformationRepair::kFail:
      return "fail";
  }
  return "?";
}

InformationRepair parse_information_repair(std::string_view text) {
  if (text == "reject") return InformationRepair::kReject;
  if (text == "clip") return InformationRepair::kClipEigen;
  if (text == "decouple") return InformationRepair::kDropCoupling;
  if (text == "fail") return InformationRepair::kFail;
  throw core::UsageError("information repair '" + std::string(text) +
                         "' is not one of reject, clip, decouple, fail");
}

std::optional<std::string> InformationOptions::check() const {
  if (!(relative_floor > 0.0 && relative_floor < 1.0)) {
    std::ostringstream s;
    s << "information.relative_floor = " << relative_floor << ", must be in (0, 1)";
    return s.str();
  }
  return std::nullopt;
}

namespace {

struct Spectrum {
  double min = 0.0;
  double max = 0.0;
  bool finite = false;
  bool symmetric = false;
};

Spectrum spectrum(const Eigen::MatrixXd& m) {
  Spectrum s;
  s.finite = m.allFinite() && m.rows() == m.cols() && m.rows() > 0;
  if (!s.finite) return s;
  const double scale = std::max(m.cwiseAbs().maxCoeff(), 1e-300);
  s.symmetric = (m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  s.min = eig.eigenvalues().minCoeff();
  s.max = eig.eigenvalues().maxCoeff();
  return s;
}

bool pd(const Spectrum& s, double floor) {
  return s.finite && s.symmetric && s.max > 0.0 && s.min >= floor * s.max;
}

Eigen::MatrixXd clip(const Eigen::MatrixXd& m, double floor) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (m + m.transpose()));
  Eigen::VectorXd lambda = eig.eigenvalues();
  const double top = lambda.cwiseAbs().maxCoeff();
  // An all-zero or all-negative matrix carries no usable information: fall back to the magnitudes.
  const double largest = lambda.maxCoeff() > 0.0 ? lambda.maxCoeff() : top;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) lambda[i] = std::max(lambda[i], floor * largest);
  Eigen::MatrixXd out = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
  return 0.5 * (out + out.transpose());
}

}  // namespace

bool is_positive_definite(const Eigen::MatrixXd& information, double relative_floor) {
  return pd(spectrum(information), relative_floor);
}

std::optional<Eigen::MatrixXd> repair_information(const Eigen::MatrixXd& information,
                                                  InformationRepair repair, double floor) {
  if (!information.allFinite() || information.rows() != information.cols()) return std::nullopt;
  Eigen::MatrixXd m = 0.5 * (information + information.transpose());
  switch (repair) {
    case InformationRepair::kReject:
    case InformationRepair::kFail:
      return std::nullopt;
    case InformationRepair::kClipEigen:
      return clip(m, floor);
    case InformationRepair::kDropCoupling: {
      const Eigen::Index n = m.rows();
      // Relative poses: translation block first (2 or 3 rows), then rotation. The usual corruption
      // (cubicle.g2o) sits in the translation-rotation coupling, so drop that first.
      const Eigen::Index t = n == 6 ? 3 : (n == 3 ? 2 : n);
      if (t < n) {
        m.block(0, t, t, n - t).setZero();
        m.block(t, 0, n - t, t).setZero();
      }
      if (pd(spectrum(m), floor)) return m;
      // Then the coupling inside each block that is still bad.
      for (const auto& [start, size] : {std::pair<Eigen::Index, Eigen::Index>{0, t}, {t, n - t}}) {
        if (size <= 1) continue;
        if (pd(spectrum(m.block(start, start, size, size)), floor)) continue;
        const Eigen::VectorXd d = m.block(start, start, size, size).diagonal();
        m.block(start, start, size, size) = d.asDiagonal();
      }
      if (pd(spectrum(m), floor)) return m;
      return clip(m, floor);
    }
  }
  return std::nullopt;
}

std::string describe_edge(const RelativePoseEdge& edge) {
  std::ostringstream s;
  s << "edge " << edge.from << "->" << edge.to;
  if (!edge.source.file.empty()) {
    s << " (" << edge.source.file;
    if (edge.source.line) s << ":" << edge.source.line;
    s << ")";
  }
  return s.str();
}

namespace {

std::string describe_source(const std::string& what, const SourceRef& source) {
  std::ostringstream s;
  s << what;
  if (!source.file.empty()) {
    s << " (" << source.file;
    if (source.line) s << ":" << source.line;
    s << ")";
  }
  return s.str();
}

// Checks one matrix; returns false when the factor must be removed.
bool check_one(Eigen::MatrixXd& information, const std::string& name, const SourceRef& source,
               const InformationOptions& options, InformationReport& report) {
  ++report.checked;
  const Spectrum s = spectrum(information);
  if (pd(s, options.relative_floor)) return true;
  std::ostringstream why;
  if (!s.finite) {
    why << "information is not finite";
  } else if (!s.symmetric) {
    why << "information is not symmetric";
  } else {
    why << "information is not positive definite: smallest eigenvalue " << s.min << ", largest " << s.max;
  }
  if (options.repair == InformationRepair::kFail) {
    std::string where = name;
    if (source.line) where += " on line " + std::to_string(source.line);
    throw core::InputError(
        source.file, std::nullopt,
        where + ": " + why.str() + " (repair it with --information clip|decouple, or reject it)");
  }
  auto repaired =
      s.finite ? repair_information(information, options.repair, options.relative_floor) : std::nullopt;
  const bool keep = repaired.has_value();
  if (keep) {
    information = *repaired;
    ++report.repaired;
  } else {
    ++report.rejected;
  }
  if (report.warnings.size() < InformationReport::max_warnings) {
    report.warnings.push_back(describe_source(name, source) + ": " + why.str() + "; " +
                              (keep ? to_string(options.repair) + "d" : "rejected"));
  }
  return keep;
}

template <typename Factor, typename Name>
void check_all(std::vector<Factor>& factors, Name name, const InformationOptions& options,
               InformationReport& report) {
  std::vector<Factor> kept;
  kept.reserve(factors.size());
  for (Factor& f : factors) {
    Eigen::MatrixXd m = f.information;
    if (check_one(m, name(f), f.source, options, report)) {
      f.information = m;
      kept.push_back(std::move(f));
    }
  }
  factors = std::move(kept);
}

}  // namespace

InformationReport check_information(PoseGraph& graph, const InformationOptions& options) {
  if (auto problem = options.check()) throw core::UsageError(*problem);
  InformationReport report;
  auto pair_name = [](const char* what, Key a, Key b) {
    return std::string(what) + " " + std::to_string(a) + "->" + std::to_string(b);
  };
  auto one_name = [](const char* what, Key a) { return std::string(what) + " on " + std::to_string(a); };
  check_all(
      graph.edges, [&](const RelativePoseEdge& e) { return pair_name("edge", e.from, e.to); }, options,
      report);
  check_all(
      graph.priors, [&](const PosePrior& f) { return one_name("prior", f.id); }, options, report);
  check_all(
      graph.roll_pitch, [&](const RollPitchFactor& f) { return one_name("roll/pitch", f.id); }, options,
      report);
  check_all(
      graph.positions, [&](const PositionFactor& f) { return one_name("position", f.id); }, options, report);
  check_all(
      graph.planar_constraints,
      [&](const PlanarFactor& f) { return pair_name("planar constraint", f.from, f.to); }, options, report);
  check_all(
      graph.camera_constraints,
      [&](const CameraFactor& f) { return pair_name("camera constraint", f.from, f.to); }, options, report);
  check_all(
      graph.observations,
      [&](const LandmarkObservation& f) { return pair_name("observation", f.pose, f.landmark); }, options,
      report);
  // Depth factors carry a sigma, not a matrix.
  std::vector<DepthFactor> depths;
  for (DepthFactor& d : graph.depths) {
    ++report.checked;
    if (std::isfinite(d.depth_m) && std::isfinite(d.sigma_m) && d.sigma_m > 0.0) {
      depths.push_back(d);
      continue;
    }
    if (options.repair == InformationRepair::kFail) {
      throw core::InputError(d.source.file, std::nullopt,
                             one_name("depth", d.id) + ": depth or sigma not finite and positive");
    }
    ++report.rejected;
    if (report.warnings.size() < InformationReport::max_warnings)
      report.warnings.push_back(describe_source(one_name("depth", d.id), d.source) +
                                ": depth or sigma not finite and positive; rejected");
  }
  graph.depths = std::move(depths);
  return report;
}

}  // namespace auvkit::posegraph
