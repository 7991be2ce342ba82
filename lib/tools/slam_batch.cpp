#include "tools/slam_batch.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

#include "auvkit/nav.pb.h"
#include "auvkit/slam.pb.h"
#include "core/error.h"
#include "core/io.h"
#include "core/summary.h"
#include "msg/proto_io.h"
#include "posegraph/graph_io.h"
#include "posegraph/information.h"
#include "posegraph/initialization.h"
#include "posegraph/mission_graph.h"
#include "posegraph/objective.h"
#include "posegraph/pcm.h"
#include "posegraph/trajectory_io.h"
#include "slam/solver.h"
#include "tools/graph_message.h"
#include "tools/log_io.h"
#include "tools/log_reader.h"
#include "tools/mission_frontends.h"
#include "tools/mission_inputs.h"
#include "tools/mission_sonar.h"

namespace auvkit::tools {
namespace {

using core::OptionType;
using posegraph::GraphFormat;
using posegraph::PoseGraph;

// ------------------------------------------------------------------ shared by the subcommands

void add_format_option(core::OptionTable& t, const std::string& key, const std::string& flag,
                       const std::string& what) {
  t.add({.key = key,
         .flag = flag,
         .type = OptionType::kChoice,
         .default_value = "",
         .help =
             what + " (default: from the file name: .g2o, .graph/.toro, .txt sniffed between TORO and iSAM)",
         .choices = {"", "g2o", "toro", "isam"}});
}

std::optional<GraphFormat> format_option(const core::Invocation& inv, const std::string& key) {
  const std::string text = inv.options.get_string(key);
  if (text.empty()) return std::nullopt;
  return posegraph::parse_graph_format(text);
}

PoseGraph read_input_graph(const std::string& path, std::optional<GraphFormat> format,
                           core::RunSummary& summary, posegraph::GraphReadReport& report) {
  PoseGraph graph;
  if (path == "-") {
    if (!format) throw core::UsageError("reading a graph from standard input needs --format");
    graph = posegraph::read_graph(std::cin, "<stdin>", *format, {}, &report);
  } else {
    graph = posegraph::read_graph(path, format, {}, &report);
  }
  summary.set("input", path);
  summary.set("format", posegraph::to_string(report.format));
  summary.set("dimension", graph.planar() ? 2 : 3);
  summary.set("poses", graph.poses().size());
  summary.set("landmarks", graph.landmarks().size());
  summary.set("edges", graph.edges.size());
  summary.set("factors", graph.factor_count());
  if (report.composed_initial_guess)
    summary.set("initial_guess", "composed from the edges (no vertices in the file)");
  for (const auto& [tag, count] : report.skipped_tags)
    summary.add("skipped_tag_" + tag, static_cast<int64_t>(count));
  return graph;
}

// Errors the library raises without knowing the file (an unconstrained pose) get the input's name.
[[noreturn]] void rethrow_naming(const core::InputError& e, const std::string& input) {
  if (!e.file().empty()) throw e;
  throw core::InputError(input, e.offset(), e.detail(), e.record());
}

GraphFormat output_format(const std::string& output, std::optional<GraphFormat> given, GraphFormat input) {
  if (given) return *given;
  if (output == "-" || output == "/dev/null") return input;
  const std::string ext = std::filesystem::path(output).extension().string();
  if (ext == ".g2o") return GraphFormat::kG2o;
  if (ext == ".graph" || ext == ".toro") return GraphFormat::kToro;
  if (ext == ".txt") return GraphFormat::kIsam;
  throw core::UsageError("output " + output +
                         ": cannot tell the graph format from the name; use .g2o, "
                         ".graph/.toro, .txt (iSAM) or --output-format");
}

void write_text(const std::string& path, const std::string& text) {
  auto sink = core::open_sink(path, /*allow_terminal=*/true);
  sink->write(text.data(), text.size());
  sink->commit();
}

nlohmann::ordered_json objective_json(const posegraph::SeSyncObjective& f, double chi2) {
  nlohmann::ordered_json j;
  j["sesync_F"] = f.total;
  j["sesync_rotation"] = f.rotation;
  j["sesync_translation"] = f.translation;
  j["chi2"] = chi2;
  return j;
}

// ------------------------------------------------------------------ solve

core::ToolSpec solve_spec() {
  core::ToolSpec s;
  s.name = "slam-batch solve";
  s.purpose = "optimise a pose graph (g2o, TORO or iSAM file) on Ceres";
  s.usage = "[options] GRAPH [-o SOLVED_GRAPH]";
  s.details =
      "Reads the graph, checks every information matrix (--information), rejects inconsistent loop "
      "closures (--outliers), initialises the poses (--init; chordal relaxation by default, which reaches "
      "the global basin where Gauss-Newton from odometry does not), then runs Levenberg-Marquardt with "
      "rotations on their manifold and writes the solved graph (standard output unless -o). The summary "
      "gives the SE-Sync objective F and chi2 at the file's guess, after initialisation and at the solution "
      "(docs/slam/objective.md).";
  s.examples = {"slam-batch solve torus3D.g2o -o torus3D-solved.g2o --tum torus3D.tum",
                "slam-batch solve manhattan.g2o --outliers pcm --json -o /dev/null",
                "slam-batch solve cubicle.g2o --information decouple --covariances cov.json -o out.g2o"};
  s.min_inputs = 1;
  s.max_inputs = 1;
  s.binary_output = false;
  auto& t = s.options;
  add_format_option(t, "format", "format", "input graph format");
  add_format_option(t, "output_format", "output-format", "output graph format");
  t.add({.key = "init",
         .flag = "init",
         .type = OptionType::kChoice,
         .default_value = "chordal",
         .help =
             "initial poses: chordal (relaxation, Carlone et al. 2015), spanning_tree (compose along the "
             "least-uncertain tree), odometry (compose the odometry chain) or none (the file's own guess)",
         .choices = {"chordal", "spanning_tree", "odometry", "none"}});
  t.add({.key = "information",
         .flag = "information",
         .type = OptionType::kChoice,
         .default_value = "decouple",
         .help = "what to do with an information matrix that is not positive definite: decouple (drop the "
                 "translation-rotation coupling, then the coupling inside a block, then clip), clip (raise "
                 "eigenvalues to a floor), reject (drop the factor) or fail; each one is named in a warning",
         .choices = {"decouple", "clip", "reject", "fail"}});
  t.add({.key = "outliers",
         .flag = "outliers",
         .type = OptionType::kChoice,
         .default_value = "none",
         .help = "loop-closure outlier rejection: none, pcm (pairwise consistency maximisation before the "
                 "solve), gnc (graduated non-convexity with truncated least squares during it) or pcm+gnc",
         .choices = {"none", "pcm", "gnc", "pcm+gnc"}});
  t.add({.key = "outlier_probability",
         .flag = "outlier-probability",
         .type = OptionType::kDouble,
         .default_value = "0.99",
         .help = "chi-square probability of the PCM consistency gate and of GNC's inlier threshold",
         .min = 1e-6,
         .max = 1 - 1e-9});
  t.add({.key = "loss",
         .flag = "loss",
         .type = OptionType::kString,
         .help =
             "robust loss per factor type, TYPE=KIND[:SCALE] (types odometry, loop_closure, prior, depth, "
             "roll_pitch, position, planar, camera, landmark; kinds none, huber, cauchy, soft_l1, tukey; "
             "scale in sigmas, default 1); repeatable",
         .repeatable = true});
  t.add({.key = "max_iterations",
         .flag = "max-iterations",
         .type = OptionType::kInt,
         .default_value = "200",
         .help = "Levenberg-Marquardt iterations at most",
         .min = 1});
  t.add({.key = "minimizer",
         .flag = "minimizer",
         .type = OptionType::kChoice,
         .default_value = "lm",
         .help = "trust-region strategy: lm (Levenberg-Marquardt) or dogleg",
         .choices = {"lm", "dogleg"}});
  t.add({.key = "threads",
         .flag = "threads",
         .type = OptionType::kInt,
         .default_value = "1",
         .help = "solver threads",
         .min = 1,
         .max = 256});
  t.add({.key = "tum",
         .flag = "tum",
         .type = OptionType::kString,
         .help = "also write the trajectory as TUM text (stamp tx ty tz qx qy qz qw; stamp = the vertex id "
                 "when the graph has no times)"});
  t.add({.key = "kitti",
         .flag = "kitti",
         .type = OptionType::kString,
         .help = "also write the trajectory as KITTI text (the 3x4 [R|t] of each pose, row-major)"});
  t.add({.key = "landmarks",
         .flag = "landmarks",
         .type = OptionType::kString,
         .help = "also write the landmarks as CSV (id,x_m,y_m,z_m[,sigma_x_m,sigma_y_m,sigma_z_m])"});
  t.add({.key = "covariances",
         .flag = "covariances",
         .type = OptionType::kString,
         .help = "compute per-pose marginal covariances (gauge: the anchored poses) and write them as JSON "
                 "lines {id, covariance (row-major; x y z rx ry rz, rotation in the body frame; 2-D x y "
                 "theta)}"});
  t.add({.key = "verbose",
         .flag = "verbose",
         .short_flag = 'v',
         .type = OptionType::kBool,
         .default_value = "false",
         .help = "print the solver's iterations on standard error"});
  return s;
}

slam::SolverOptions solver_options(const core::Invocation& inv) {
  slam::SolverOptions o;
  o.max_iterations = static_cast<int>(inv.options.get_int("max_iterations"));
  o.minimizer = inv.options.get_string("minimizer") == "dogleg"
                    ? slam::SolverOptions::Minimizer::kDogleg
                    : slam::SolverOptions::Minimizer::kLevenbergMarquardt;
  o.threads = static_cast<int>(inv.options.get_int("threads"));
  o.verbose = inv.options.get_bool("verbose");
  for (const std::string& item : inv.options.get_list("loss")) {
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw core::UsageError("--loss " + item + ": expected TYPE=KIND[:SCALE], e.g. loop_closure=cauchy:2");
    const slam::FactorType type = slam::parse_factor_type(item.substr(0, eq));
    o.losses[static_cast<std::size_t>(type)] = slam::parse_robust_loss(item.substr(eq + 1));
  }
  const std::string outliers = inv.options.get_string("outliers");
  o.gnc.enabled = outliers == "gnc" || outliers == "pcm+gnc";
  o.gnc.inlier_probability = inv.options.get_double("outlier_probability");
  o.covariances = inv.options.has("covariances");
  if (auto e = o.check()) throw core::UsageError(*e);
  return o;
}

std::string landmarks_csv(const PoseGraph& graph, const slam::SolveReport& report) {
  std::ostringstream s;
  s << std::setprecision(12);
  const bool sigmas = !report.landmark_covariances.empty();
  s << "id,x_m,y_m,z_m" << (sigmas ? ",sigma_x_m,sigma_y_m,sigma_z_m" : "") << "\n";
  for (std::size_t i = 0; i < graph.landmarks().size(); ++i) {
    const auto& l = graph.landmarks()[i];
    s << l.id << "," << l.p_world_m.x() << "," << l.p_world_m.y() << "," << l.p_world_m.z();
    if (sigmas) {
      const Eigen::Matrix3d& c = report.landmark_covariances[i].covariance;
      s << "," << std::sqrt(c(0, 0)) << "," << std::sqrt(c(1, 1)) << "," << std::sqrt(c(2, 2));
    }
    s << "\n";
  }
  return s.str();
}

std::string covariances_jsonl(const slam::SolveReport& report) {
  std::ostringstream s;
  for (const auto& c : report.pose_covariances) {
    nlohmann::ordered_json j;
    j["id"] = c.id;
    j["dimension"] = c.covariance.rows();
    std::vector<double> values;
    for (Eigen::Index r = 0; r < c.covariance.rows(); ++r)
      for (Eigen::Index k = 0; k < c.covariance.cols(); ++k) values.push_back(c.covariance(r, k));
    j["covariance"] = values;
    s << j.dump() << "\n";
  }
  return s.str();
}

core::ExitCode run_solve(core::Invocation& inv) {
  core::RunSummary summary(inv.tool);
  posegraph::GraphReadReport read_report;
  const auto input_format = format_option(inv, "format");
  PoseGraph graph = read_input_graph(inv.inputs.front(), input_format, summary, read_report);
  const GraphFormat out_format =
      output_format(inv.output, format_option(inv, "output_format"), read_report.format);
  slam::SolverOptions options = solver_options(inv);

  // Information matrices.
  posegraph::InformationOptions info;
  info.repair = posegraph::parse_information_repair(inv.options.get_string("information"));
  const auto info_report = posegraph::check_information(graph, info);
  summary.set("information_repaired", info_report.repaired);
  summary.set("information_rejected", info_report.rejected);
  if (!inv.quiet) {
    for (const auto& w : info_report.warnings) std::cerr << inv.tool << ": warning: " << w << "\n";
    if (info_report.repaired + info_report.rejected > info_report.warnings.size()) {
      std::cerr << inv.tool << ": warning: "
                << (info_report.repaired + info_report.rejected - info_report.warnings.size())
                << " more information matrices were not positive definite\n";
    }
  }

  nlohmann::ordered_json objectives;
  objectives["file_guess"] = objective_json(posegraph::sesync_objective(graph), posegraph::chi2(graph));

  // Loop-closure consistency before the solve.
  const std::string outliers = inv.options.get_string("outliers");
  std::vector<std::size_t> rejected_edges;
  if (outliers == "pcm" || outliers == "pcm+gnc") {
    posegraph::PcmOptions pcm;
    pcm.probability = inv.options.get_double("outlier_probability");
    const auto pcm_report = posegraph::pairwise_consistency(graph, pcm);
    if (!inv.quiet) std::cerr << inv.tool << ": " << pcm_report.brief() << "\n";
    summary.set("pcm_rejected", pcm_report.rejected.size());
    summary.set("pcm_exact", pcm_report.exact);
    rejected_edges = pcm_report.rejected;
    const std::set<std::size_t> drop(pcm_report.rejected.begin(), pcm_report.rejected.end());
    std::vector<posegraph::RelativePoseEdge> kept;
    for (std::size_t i = 0; i < graph.edges.size(); ++i) {
      if (!drop.count(i)) kept.push_back(std::move(graph.edges[i]));
    }
    graph.edges = std::move(kept);
  }

  // Initial values.
  const std::string init = inv.options.get_string("init");
  if (init != "none") {
    posegraph::InitializationOptions io;
    io.method = init == "chordal"         ? posegraph::InitializationOptions::Method::kChordal
                : init == "spanning_tree" ? posegraph::InitializationOptions::Method::kSpanningTree
                                          : posegraph::InitializationOptions::Method::kOdometry;
    // GNC alone starts from the trusted edges only: a relaxation over every edge would be pulled by the very
    // loop closures GNC is to reject. With PCM first, the kept closures are consistent and take part.
    posegraph::InitializationReport ir;
    if (outliers == "gnc") {
      PoseGraph trusted = graph;
      trusted.edges.clear();
      for (const auto& e : graph.edges)
        if (e.kind == posegraph::EdgeKind::kOdometry) trusted.edges.push_back(e);
      ir = posegraph::initialize(trusted, io);
      if (ir.unreached > 0) {
        ir = posegraph::initialize(graph, io);  // odometry alone does not reach every pose
      } else {
        for (std::size_t i = 0; i < graph.poses().size(); ++i) graph.poses()[i] = trusted.poses()[i];
        graph.landmarks() = trusted.landmarks();
      }
      summary.set("init_edges", ir.unreached > 0 ? "all" : "odometry");
    } else {
      ir = posegraph::initialize(graph, io);
    }
    summary.set("init", ir.method);
    summary.set("init_seconds", ir.seconds);
    objectives["initialised"] = objective_json(posegraph::sesync_objective(graph), posegraph::chi2(graph));
  } else {
    summary.set("init", "none");
  }

  slam::SolveReport report;
  try {
    report = slam::optimize(graph, options);
  } catch (const core::InputError& e) {
    rethrow_naming(e, inv.inputs.front());
  }
  {
    // The yardstick over the loop closures kept: GNC's rejected ones are not part of the solution (PCM's
    // were already removed from the graph).
    PoseGraph scored = graph;
    if (!report.rejected_loop_closures.empty()) {
      const std::set<std::size_t> drop(report.rejected_loop_closures.begin(),
                                       report.rejected_loop_closures.end());
      scored.edges.clear();
      for (std::size_t i = 0; i < graph.edges.size(); ++i)
        if (!drop.count(i)) scored.edges.push_back(graph.edges[i]);
    }
    objectives["solution"] = objective_json(posegraph::sesync_objective(scored), posegraph::chi2(scored));
  }
  summary.set("solver_seconds", report.seconds);
  summary.set("iterations", report.iterations);
  summary.set("converged", report.converged);
  summary.set("termination", report.termination);
  summary.set("initial_cost", report.initial_cost);
  summary.set("final_cost", report.final_cost);
  if (options.gnc.enabled) {
    summary.set("gnc_rejected", report.rejected_loop_closures.size());
    summary.set("gnc_outer_iterations", report.gnc_outer_iterations);
  }
  summary.set("objective", objectives);
  if (!inv.quiet) {
    std::ostringstream line;
    line << std::setprecision(10) << inv.tool << ": SE-Sync F "
         << objectives["file_guess"]["sesync_F"].get<double>();
    if (objectives.contains("initialised"))
      line << " at the file's guess, " << objectives["initialised"]["sesync_F"].get<double>() << " after "
           << init;
    line << ", " << objectives["solution"]["sesync_F"].get<double>() << " at the solution ("
         << report.iterations << " iterations, " << std::setprecision(3) << report.seconds << " s)\n";
    std::cerr << line.str();
  }

  // Products.
  std::ostringstream graph_text;
  posegraph::write_graph(graph, graph_text, out_format);
  write_text(inv.output, graph_text.str());
  if (inv.options.has("tum"))
    posegraph::write_tum(graph, std::filesystem::path(inv.options.get_string("tum")));
  if (inv.options.has("kitti"))
    posegraph::write_kitti(graph, std::filesystem::path(inv.options.get_string("kitti")));
  if (inv.options.has("landmarks"))
    write_text(inv.options.get_string("landmarks"), landmarks_csv(graph, report));
  if (inv.options.has("covariances"))
    write_text(inv.options.get_string("covariances"), covariances_jsonl(report));
  return core::report(inv, summary, /*data_on_stdout=*/inv.output == "-");
}

// ------------------------------------------------------------------ evaluate

core::ToolSpec evaluate_spec() {
  core::ToolSpec s;
  s.name = "slam-batch evaluate";
  s.purpose = "the SE-Sync objective F and chi2 of a graph, at its own poses or at another file's";
  s.usage = "[options] GRAPH [--solution SOLVED_GRAPH]";
  s.details =
      "F = sum kappa |R_j - R_i R_ij|_F^2 + tau |t_j - t_i - R_i t_ij|^2 over the relative-pose edges, with "
      "SE-Sync's isotropic weights from each information matrix and no 1/2 (docs/slam/objective.md). With "
      "--solution, the poses come from that file (any format; matched by vertex id) and the edges from "
      "GRAPH, "
      "so solutions of different solvers are scored on the same measurements.";
  s.examples = {"slam-batch evaluate torus3D.g2o --solution solved.g2o --json"};
  s.min_inputs = 1;
  s.max_inputs = 1;
  s.writes_output = false;
  auto& t = s.options;
  add_format_option(t, "format", "format", "graph format");
  t.add({.key = "solution",
         .flag = "solution",
         .type = OptionType::kString,
         .help = "take the poses from this graph file (every pose of GRAPH must be in it)"});
  return s;
}

core::ExitCode run_evaluate(core::Invocation& inv) {
  core::RunSummary summary(inv.tool);
  posegraph::GraphReadReport read_report;
  PoseGraph graph = read_input_graph(inv.inputs.front(), format_option(inv, "format"), summary, read_report);
  if (inv.options.has("solution")) {
    const std::string path = inv.options.get_string("solution");
    const PoseGraph solution = posegraph::read_graph(path);
    for (auto& v : graph.poses()) {
      const auto* s = solution.find_pose(v.id);
      if (!s)
        throw core::InputError(path, std::nullopt, "has no pose " + std::to_string(v.id) + " of the graph");
      v.T_world_body = s->T_world_body;
    }
    summary.set("solution", path);
  }
  const auto f = posegraph::sesync_objective(graph);
  summary.set("objective", objective_json(f, posegraph::chi2(graph)));
  if (!inv.json) {
    std::cout << std::setprecision(10) << "sesync_F " << f.total << "\nsesync_rotation " << f.rotation
              << "\nsesync_translation " << f.translation << "\nchi2 " << posegraph::chi2(graph) << "\n";
  }
  return core::report(inv, summary, /*data_on_stdout=*/!inv.json);
}

// ------------------------------------------------------------------ convert

core::ToolSpec convert_spec() {
  core::ToolSpec s;
  s.name = "slam-batch convert";
  s.purpose = "rewrite a graph file in another format (g2o, TORO, iSAM)";
  s.usage = "[options] GRAPH -o OUT";
  s.examples = {"slam-batch convert csail.toro -o csail.g2o", "slam-batch convert city10000.txt -o city.g2o"};
  s.min_inputs = 1;
  s.max_inputs = 1;
  s.binary_output = false;
  add_format_option(s.options, "format", "format", "input graph format");
  add_format_option(s.options, "output_format", "output-format", "output graph format");
  return s;
}

core::ExitCode run_convert(core::Invocation& inv) {
  core::RunSummary summary(inv.tool);
  posegraph::GraphReadReport read_report;
  PoseGraph graph = read_input_graph(inv.inputs.front(), format_option(inv, "format"), summary, read_report);
  const GraphFormat out = output_format(inv.output, format_option(inv, "output_format"), read_report.format);
  std::ostringstream text;
  posegraph::write_graph(graph, text, out);
  write_text(inv.output, text.str());
  summary.set("output_format", posegraph::to_string(out));
  return core::report(inv, summary, /*data_on_stdout=*/inv.output == "-");
}

// ------------------------------------------------------------------ mission

core::ToolSpec mission_spec() {
  core::ToolSpec s;
  s.name = "slam-batch mission";
  s.purpose =
      "the vehicle's trajectory from a mission's navigation: dead reckoning fused with depth, attitude "
      "and absolute fixes in a pose graph";
  s.usage = "[options] MISSION.auv -o OUT.auv";
  s.details =
      "Integrates the DVL velocities with the attitude (dead reckoning), cuts keyframes every "
      "--keyframe-distance metres or --keyframe-interval seconds, and adds an odometry edge between "
      "consecutive "
      "keyframes, a depth and a roll/pitch factor at each, and a position factor for each GNSS, USBL or LBL "
      "fix "
      "(docs/slam/missions.md). The solved keyframes go out as auvkit.NavState on /nav/pose (sensor slam), "
      "the "
      "dead reckoning on /nav/dead_reckoning and the solved factor graph (auvkit.PoseGraph) on /slam/graph, "
      "after "
      "every message of the input (those three topics excepted). With side-scan detections in the file "
      "(auvkit.Detections of `detect` on --detections, and auvkit.Tracks of `track`), each detection becomes "
      "a body-frame sighting (slant range, side, altitude, mounting); sightings are associated into "
      "landmarks (track id, else nearest neighbour within a Mahalanobis gate widened by the dead "
      "reckoning's drift) and each landmark seen at least --landmark-min-sightings times becomes a landmark "
      "vertex with one observation factor per sighting; the solved landmarks go out as auvkit.LandmarkMap "
      "on /slam/landmarks.";
  s.examples = {"slam-batch mission survey.auv -o survey-slam.auv --tum slam.tum",
                "slam-batch mission survey.auv -o out.auv && auv-eval trajectory out.auv --topic /nav/pose"};
  s.min_inputs = 1;
  s.max_inputs = 1;
  auto& t = s.options;
  add_writer_options(t);
  const posegraph::MissionGraphOptions d;
  auto num = [&](const char* key, const char* flag, double value, const char* help, const char* unit) {
    std::ostringstream v;
    v << value;
    t.add({.key = key,
           .flag = flag,
           .type = OptionType::kDouble,
           .default_value = v.str(),
           .help = help,
           .unit = unit,
           .min = 0.0});
  };
  num("keyframe_distance", "keyframe-distance", d.keyframe_distance_m, "a keyframe after this much travel",
      "m");
  num("keyframe_interval", "keyframe-interval", d.keyframe_max_interval_s, "a keyframe at least this often",
      "s");
  num("dvl_sigma", "dvl-sigma", d.dvl_sigma_mps, "DVL velocity noise per axis, for samples that state none",
      "m/s");
  num("dvl_gap_sigma", "dvl-gap-sigma", d.dvl_gap_sigma_mps,
      "velocity error over a gap without bottom lock (the motion across it is interpolated)", "m/s");
  t.add({.key = "imu_gap",
         .flag = "imu-gap",
         .type = OptionType::kChoice,
         .default_value = "auto",
         .help =
             "bridge a DVL gap with the IMU's accelerations, corrected to end on the DVL's velocity: auto "
             "(when the file has auvkit.Imu samples covering the gap) or off (interpolate)",
         .choices = {"auto", "off"}});
  num("imu_gap_sigma", "imu-gap-sigma", d.imu_gap_sigma_mps, "velocity error over a gap the IMU bridges",
      "m/s");
  num("heading_random_walk", "heading-random-walk", d.heading_random_walk_rad_per_sqrt_s,
      "heading random walk added to the odometry's rotation noise", "rad/sqrt(s)");
  t.add({.key = "no_fixes",
         .flag = "no-fixes",
         .type = OptionType::kBool,
         .default_value = "false",
         .help = "leave the GNSS/USBL/LBL fixes out (dead reckoning with depth and attitude only)"});
  t.add({.key = "landmarks",
         .flag = "landmarks",
         .type = OptionType::kChoice,
         .default_value = "auto",
         .help = "landmarks from side-scan detections: auto (when the file has detections) or off",
         .choices = {"auto", "off"}});
  const MissionReadOptions rd;
  t.add({.key = "detections",
         .flag = "detections",
         .type = OptionType::kString,
         .default_value = rd.detections_regex,
         .help = "auvkit.Detections topics read as landmark sightings (regex, searched)",
         .unit = "REGEX"});
  t.add({.key = "tracks",
         .flag = "tracks",
         .type = OptionType::kBool,
         .default_value = "true",
         .help =
             "associate by the track ids of auvkit.Tracks (confirmed, fixed tracks) when the file has them"});
  t.add({.key = "landmark_gate",
         .flag = "landmark-gate",
         .type = OptionType::kDouble,
         .default_value = "0.99",
         .help = "association gate: chi-square (3 dof) probability of the Mahalanobis distance",
         .min = 1e-6,
         .max = 1 - 1e-9});
  num("landmark_ambiguity", "landmark-ambiguity", d.landmark_ambiguity_margin,
      "a sighting with two landmarks in the gate within this squared Mahalanobis distance of each other is "
      "dropped as ambiguous",
      "");
  num("landmark_drift", "landmark-drift", d.landmark_drift_fraction,
      "dead-reckoning drift per metre travelled that widens the gate between a landmark's sightings", "m/m");
  t.add({.key = "landmark_min_sightings",
         .flag = "landmark-min-sightings",
         .type = OptionType::kInt,
         .default_value = std::to_string(d.landmark_min_sightings),
         .help = "sightings a landmark needs to enter the graph",
         .min = 1});
  num("landmark_sigma_floor", "landmark-sigma-floor", d.landmark_sigma_floor_horizontal_m,
      "floor on an observation's horizontal one-sigma (body x, y)", "m");
  num("landmark_sigma_floor_vertical", "landmark-sigma-floor-vertical", d.landmark_sigma_floor_vertical_m,
      "floor on an observation's vertical one-sigma (body z)", "m");
  num("object_extent_sigma", "object-extent-sigma", rd.model.object_extent_sigma_m,
      "where on the object a detection falls, one-sigma along range and along track", "m");
  num("seabed_relief_sigma", "seabed-relief-sigma", rd.model.seabed_relief_sigma_m,
      "flat-seabed model's altitude error on top of the altimeter's", "m");
  t.add({.key = "landmark_loss",
         .flag = "landmark-loss",
         .type = OptionType::kString,
         .default_value = "huber:2",
         .help =
             "robust loss of the landmark observations, KIND[:SCALE] (none, huber, cauchy, soft_l1, tukey; "
             "scale in sigmas)"});
  t.add({.key = "landmarks_csv",
         .flag = "landmarks-csv",
         .type = OptionType::kString,
         .help = "also write the solved landmarks as CSV (id,x_m,y_m,z_m[,sigma_x_m,sigma_y_m,sigma_z_m])",
         .unit = "FILE"});
  // A front end's pairing: the k best partners per keyframe, the overlap they need, the time apart, and
  // the rounds of registering and solving (the camera's and the sonar's options, named by `front`).
  auto pairing = [&](const std::string& front, int candidates, double min_overlap, double separation_s,
                     const std::string& overlap, const std::string& overlap_help) {
    std::ostringstream o;
    o << min_overlap;
    t.add({.key = front + "_candidates",
           .flag = front + "-candidates",
           .type = OptionType::kInt,
           .default_value = std::to_string(candidates),
           .help = "the k partners with the largest predicted " + overlap + " registered per keyframe",
           .min = 1});
    t.add({.key = front + "_min_overlap",
           .flag = front + "-min-overlap",
           .type = OptionType::kDouble,
           .default_value = o.str(),
           .help = overlap_help,
           .min = 0.0,
           .max = 1.0});
    num((front + "_separation").c_str(), (front + "-separation").c_str(), separation_s,
        "keyframes nearer in time than this are left to the odometry", "s");
    t.add({.key = front + "_rounds",
           .flag = front + "-rounds",
           .type = OptionType::kInt,
           .default_value = "3",
           .help = "rounds of proposing, registering and solving (each at the last round's solution)",
           .min = 1});
  };
  const CameraFrontendOptions cd;
  t.add({.key = "camera",
         .flag = "camera",
         .type = OptionType::kChoice,
         .default_value = "auto",
         .help = "5-DOF camera loop closures between keyframes whose images overlap: auto (when the file has "
                 "camera images) or off",
         .choices = {"auto", "off"}});
  t.add({.key = "camera_topics",
         .flag = "camera-topics",
         .type = OptionType::kString,
         .default_value = cd.topics,
         .help = "foxglove.RawImage topics of the cameras (regex, searched; calibration on "
                 "/camera/<name>/calibration)",
         .unit = "REGEX"});
  pairing("camera", cd.candidates_per_keyframe, cd.min_predicted_overlap, cd.min_time_separation_s,
          "image overlap", "predicted image overlap a pair needs to be registered (fraction of the image)");
  const SonarFrontendOptions sd;
  t.add({.key = "sonar",
         .flag = "sonar",
         .type = OptionType::kChoice,
         .default_value = "auto",
         .help = "3-DOF planar loop closures by NDT between keyframes whose imaging-sonar fans overlap: auto "
                 "(when the file has auvkit.ImagingPing frames) or off",
         .choices = {"auto", "off"}});
  t.add({.key = "sonar_topics",
         .flag = "sonar-topics",
         .type = OptionType::kString,
         .default_value = sd.topics,
         .help = "auvkit.ImagingPing topics of the imaging sonars (regex, searched)",
         .unit = "REGEX"});
  t.add({.key = "sonar_plane",
         .flag = "sonar-plane",
         .type = OptionType::kChoice,
         .default_value = sd.plane,
         .help =
             "where the sonar returns lie: seabed (at the DVL's altitude below the vehicle) or hull (at the "
             "DVL's range above it)",
         .choices = {"seabed", "hull"}});
  pairing("sonar", sd.candidates_per_keyframe, sd.min_predicted_overlap, sd.min_time_separation_s,
          "fan overlap",
          "predicted overlap of two fans on the plane a pair needs to be registered (fraction of the smaller "
          "fan)");
  t.add({.key = "max_iterations",
         .flag = "max-iterations",
         .type = OptionType::kInt,
         .default_value = "200",
         .help = "Levenberg-Marquardt iterations at most",
         .min = 1});
  t.add({.key = "covariances",
         .flag = "covariances",
         .type = OptionType::kBool,
         .default_value = "false",
         .help = "write each keyframe's marginal covariance into /nav/pose's pose_covariance (and each "
                 "landmark's into /slam/landmarks)"});
  t.add({.key = "tum",
         .flag = "tum",
         .type = OptionType::kString,
         .help = "also write the keyframes as TUM text"});
  return s;
}

NavState nav_state(uint64_t stamp_ns, const geo::Pose3& T, const char* sensor) {
  NavState m;
  m.set_stamp_ns(stamp_ns);
  m.set_frame_id("world");
  m.set_sensor(sensor);
  m.set_child_frame_id("body");
  m.mutable_position_m()->set_x(T.p_m.x());
  m.mutable_position_m()->set_y(T.p_m.y());
  m.mutable_position_m()->set_z(T.p_m.z());
  m.mutable_orientation()->set_x(T.q.x());
  m.mutable_orientation()->set_y(T.q.y());
  m.mutable_orientation()->set_z(T.q.z());
  m.mutable_orientation()->set_w(T.q.w());
  return m;
}

core::ExitCode run_mission(core::Invocation& inv) {
  core::RunSummary summary(inv.tool);
  const std::string path = inv.inputs.front();
  if (path == "-") throw core::UsageError("slam-batch mission reads its input twice: give a file, not -");
  std::string notes;
  MissionReadOptions ro;
  ro.sightings = inv.options.get_string("landmarks") != "off";
  ro.detections_regex = inv.options.get_string("detections");
  ro.tracks = inv.options.get_bool("tracks");
  ro.model.object_extent_sigma_m = inv.options.get_double("object_extent_sigma");
  ro.model.seabed_relief_sigma_m = inv.options.get_double("seabed_relief_sigma");
  const posegraph::MissionInputs inputs = read_mission_inputs(path, &notes, ro);
  summary.set("input", path);
  summary.set("dvl_samples", inputs.dvl.size());
  summary.set("attitude_samples", inputs.attitude.size());
  summary.set("depth_samples", inputs.depth.size());
  summary.set("fixes", inputs.fixes.size());
  summary.set("imu_samples", inputs.imu.size());
  summary.set("sightings", inputs.sightings.size());
  if (!notes.empty() && !inv.quiet) std::cerr << inv.tool << ": " << notes << "\n";

  posegraph::MissionGraphOptions mo;
  mo.keyframe_distance_m = inv.options.get_double("keyframe_distance");
  mo.keyframe_max_interval_s = inv.options.get_double("keyframe_interval");
  mo.dvl_sigma_mps = inv.options.get_double("dvl_sigma");
  mo.dvl_gap_sigma_mps = inv.options.get_double("dvl_gap_sigma");
  mo.imu_gap_bridge = inv.options.get_string("imu_gap") != "off";
  mo.imu_gap_sigma_mps = inv.options.get_double("imu_gap_sigma");
  mo.heading_random_walk_rad_per_sqrt_s = inv.options.get_double("heading_random_walk");
  mo.use_fixes = !inv.options.get_bool("no_fixes");
  mo.use_landmarks = ro.sightings;
  mo.landmark_gate_probability = inv.options.get_double("landmark_gate");
  mo.landmark_ambiguity_margin = inv.options.get_double("landmark_ambiguity");
  mo.landmark_drift_fraction = inv.options.get_double("landmark_drift");
  mo.landmark_min_sightings = static_cast<int>(inv.options.get_int("landmark_min_sightings"));
  mo.landmark_sigma_floor_horizontal_m = inv.options.get_double("landmark_sigma_floor");
  mo.landmark_sigma_floor_vertical_m = inv.options.get_double("landmark_sigma_floor_vertical");
  if (auto e = mo.check()) throw core::UsageError(*e);
  posegraph::MissionGraph mission;
  try {
    mission = posegraph::build_mission_graph(inputs, mo);
  } catch (const core::InputError& e) {
    rethrow_naming(e, path);
  }
  summary.set("keyframes", mission.keyframes);
  summary.set("fixes_used", mission.fixes_used);
  summary.set("fixes_skipped", mission.fixes_skipped);
  summary.set("dvl_gaps", mission.dvl_gaps);
  summary.set("dvl_gaps_bridged_by_imu", mission.dvl_gaps_bridged_by_imu);
  {
    const auto& a = mission.landmarks;
    nlohmann::ordered_json j;
    j["sightings"] = a.sightings;
    j["outside_dvl_span"] = a.outside_dvl_span;
    j["by_track"] = a.by_track;
    j["by_gate"] = a.by_gate;
    j["new_landmarks"] = a.new_landmarks;
    j["ambiguous"] = a.ambiguous;
    j["too_few_sightings"] = a.too_few_sightings;
    j["observations"] = a.observations;
    j["landmarks"] = a.landmarks_in_graph;
    summary.set("landmarks", j);
  }

  slam::SolverOptions so;
  so.max_iterations = static_cast<int>(inv.options.get_int("max_iterations"));
  so.covariances = inv.options.get_bool("covariances");
  so.losses[static_cast<std::size_t>(slam::FactorType::kLandmark)] =
      slam::parse_robust_loss(inv.options.get_string("landmark_loss"));
  if (auto e = so.check()) throw core::UsageError(*e);
  CameraFrontendOptions co;
  co.enabled = inv.options.get_string("camera") != "off";
  co.topics = inv.options.get_string("camera_topics");
  co.candidates_per_keyframe = static_cast<int>(inv.options.get_int("camera_candidates"));
  co.min_predicted_overlap = inv.options.get_double("camera_min_overlap");
  co.min_time_separation_s = inv.options.get_double("camera_separation");
  if (auto e = co.check()) throw core::UsageError(*e);
  SonarFrontendOptions sonar;
  sonar.enabled = inv.options.get_string("sonar") != "off";
  sonar.topics = inv.options.get_string("sonar_topics");
  sonar.plane = inv.options.get_string("sonar_plane");
  sonar.candidates_per_keyframe = static_cast<int>(inv.options.get_int("sonar_candidates"));
  sonar.min_predicted_overlap = inv.options.get_double("sonar_min_overlap");
  sonar.min_time_separation_s = inv.options.get_double("sonar_separation");
  if (auto e = sonar.check()) throw core::UsageError(*e);
  const bool frontends = co.enabled || sonar.enabled;
  slam::SolveReport report;
  try {
    // The front ends pair keyframes at the navigation's solution; the constraints they add are solved
    // again from there.
    slam::SolverOptions first = so;
    first.covariances = false;
    report = slam::optimize(mission.graph, frontends ? first : so);
    if (co.enabled) {
      // Rounds of register-then-solve: each solve moves the keyframes, bringing other overlapping pairs
      // into view; each pair is tried once.
      FrontendReport fr;
      KeyPairs tried;
      for (int round = 0; round < inv.options.get_int("camera_rounds"); ++round) {
        const FrontendReport r = add_camera_constraints(path, mission.graph, co, &tried);
        fr += r;
        if (r.camera_accepted == 0) break;
        report = slam::optimize(mission.graph, first);
        if (const auto removed = remove_inconsistent_camera_constraints(mission.graph)) {
          fr.camera_accepted -= removed;
          fr.camera_rejections["inconsistent_with_solution"] += removed;
          report = slam::optimize(mission.graph, first);
        }
      }
      nlohmann::ordered_json j;
      j["frames"] = fr.camera_frames;
      j["candidates"] = fr.camera_candidates;
      j["accepted"] = fr.camera_accepted;
      j["rejected"] = fr.camera_rejections;
      j["seconds"] = fr.camera_seconds;
      summary.set("camera", j);
    }
    if (sonar.enabled) {
      SonarReport sr;
      KeyPairs tried;
      for (int round = 0; round < inv.options.get_int("sonar_rounds"); ++round) {
        const SonarReport r = add_sonar_constraints(path, mission.graph, sonar, &tried);
        sr += r;
        if (r.accepted == 0) break;
        report = slam::optimize(mission.graph, first);
      }
      nlohmann::ordered_json j;
      j["frames"] = sr.frames;
      j["frames_without_range"] = sr.frames_without_range;
      j["points"] = sr.points;
      j["off_plane"] = sr.off_plane;
      j["near_edge"] = sr.near_edge;
      j["candidates"] = sr.candidates;
      j["accepted"] = sr.accepted;
      j["rejected"] = sr.rejections;
      j["seconds"] = sr.seconds;
      summary.set("sonar", j);
    }
    if (frontends && so.covariances) report = slam::optimize(mission.graph, so);
  } catch (const core::InputError& e) {
    rethrow_naming(e, path);
  }
  summary.set("solver_seconds", report.seconds);
  summary.set("iterations", report.iterations);
  summary.set("converged", report.converged);
  summary.set("initial_cost", report.initial_cost);
  summary.set("final_cost", report.final_cost);

  // The input passes through, then the two trajectories; an earlier run's are replaced.
  const std::string pose_topic = "/nav/pose";
  const std::string dr_topic = "/nav/dead_reckoning";
  const std::string graph_topic = "/slam/graph";
  const std::string landmarks_topic = "/slam/landmarks";
  LogOutput out(inv, writer_options(inv.options));
  {
    LogInput in(path);
    FilteredReader reader(in, {}, /*use_index=*/true,
                          {[&](const log::Metadata& m) { out.pass_metadata(m); },
                           [&](auto name, auto type, auto lt, auto ct, auto data) {
                             out.pass_attachment(name, type, lt, ct, data);
                           }});
    log::MessageView m;
    while (reader.next(m)) {
      if (m.channel && (m.channel->topic == pose_topic || m.channel->topic == dr_topic ||
                        m.channel->topic == graph_topic || m.channel->topic == landmarks_topic))
        continue;
      out.write(m);
    }
    // A damaged input keeps what came before the damage; the run says where, and exits 4.
    if (const auto damage = reader.damage())
      summary.skipped(path, damage->offset, damage->what, std::max<uint64_t>(1, reader.damaged_chunks()));
    out.add_input(reader.input_digest());
  }
  msg::ProtoWriter writer(out.writer());
  const uint16_t pose_channel = writer.channel<NavState>(pose_topic);
  const uint16_t dr_channel = writer.channel<NavState>(dr_topic);
  const auto& poses = mission.graph.poses();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const uint64_t stamp = poses[i].stamp_ns.value_or(0);
    NavState m = nav_state(stamp, poses[i].T_world_body, "slam");
    if (i < report.pose_covariances.size()) {
      const Eigen::MatrixXd& c = report.pose_covariances[i].covariance;
      for (Eigen::Index r = 0; r < c.rows(); ++r)
        for (Eigen::Index k = 0; k < c.cols(); ++k) m.add_pose_covariance(c(r, k));
    }
    writer.write(pose_channel, stamp, stamp, m);
  }
  for (const auto& [stamp, T] : mission.dead_reckoning) {
    writer.write(dr_channel, stamp, stamp, nav_state(stamp, T, "dead_reckoning"));
  }
  // The solved factor graph once, stamped with the last keyframe.
  const uint64_t last = poses.empty() ? 0 : poses.back().stamp_ns.value_or(0);
  writer.write(writer.channel<auvkit::PoseGraph>(graph_topic), last, last,
               to_graph_message(mission.graph, report, last));
  // The solved landmarks, once, stamped with the last keyframe (ids = their graph keys).
  if (!mission.landmark_info.empty()) {
    LandmarkMap map;
    map.set_stamp_ns(last);
    map.set_frame_id("world");
    map.set_sensor("slam");
    const auto& lms = mission.graph.landmarks();
    for (std::size_t i = 0; i < lms.size(); ++i) {
      const auto& info = mission.landmark_info[i];
      auto* l = map.add_landmarks();
      l->set_id(static_cast<uint64_t>(lms[i].id));
      l->set_class_name(info.class_name);
      l->mutable_position_m()->set_x(lms[i].p_world_m.x());
      l->mutable_position_m()->set_y(lms[i].p_world_m.y());
      l->mutable_position_m()->set_z(lms[i].p_world_m.z());
      if (i < report.landmark_covariances.size()) {
        const Eigen::Matrix3d& c = report.landmark_covariances[i].covariance;
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k) l->add_covariance(c(r, k));
      }
      l->set_observation_count(static_cast<uint32_t>(info.sightings));
      l->set_first_seen_ns(info.first_seen_ns);
      l->set_last_seen_ns(info.last_seen_ns);
      l->set_track_id(info.track_id.value_or(0));
    }
    writer.write(writer.channel<LandmarkMap>(landmarks_topic), last, last, map);
  }
  if (inv.options.has("landmarks_csv"))
    write_text(inv.options.get_string("landmarks_csv"), landmarks_csv(mission.graph, report));
  if (inv.options.has("tum"))
    posegraph::write_tum(mission.graph, std::filesystem::path(inv.options.get_string("tum")));
  summary.set("poses_written", poses.size());
  summary.set("landmarks_written", mission.graph.landmarks().size());
  summary.set("dead_reckoning_written", mission.dead_reckoning.size());
  out.finish(summary);
  return core::report(inv, summary, /*data_on_stdout=*/inv.output == "-");
}

}  // namespace

std::vector<core::Subcommand> slam_batch_subcommands() {
  return {{solve_spec(), run_solve},
          {evaluate_spec(), run_evaluate},
          {convert_spec(), run_convert},
          {mission_spec(), run_mission}};
}

int slam_batch_main(int argc, char** argv) {
  return core::run_subcommands(
      "slam-batch", "pose-graph SLAM: solve, evaluate and convert pose graphs; fuse a mission's navigation",
      slam_batch_subcommands(), argc, argv);
}

}  // namespace auvkit::tools
