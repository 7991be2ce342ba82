#include "tools/auv_eval.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>

#include "auvkit/detection.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/track.pb.h"
#include "auvkit/truth.pb.h"
#include "core/error.h"
#include "eval/proto_adapters.h"
#include "eval/tracking.h"
#include "msg/proto_io.h"
#include "tools/log_io.h"
#include "tools/log_reader.h"

namespace auvkit::tools {
namespace {

using core::ExitCode;
using core::Invocation;
using core::OptionType;

constexpr const char* kTool = "auv-eval";

// "^<topic>$" with the regular-expression characters escaped: the trajectory topics are exact names.
std::string exact_topic(const std::string& topic) {
  std::string r = "^";
  for (char c : topic) {
    if (std::string_view("\\^$.|?*+()[]{}").find(c) != std::string_view::npos) r += '\\';
    r += c;
  }
  return r + "$";
}

// Calls on_message for every message on the topics matching `regex`; a message that does not parse, or
// that the adapters reject, is counted as skipped. Returns the number of messages seen on those topics.
template <class F>
uint64_t for_each_message(const std::string& path, const std::string& regex, core::RunSummary& summary,
                          F&& on_message) {
  LogInput input(path);
  MessageFilter filter;
  filter.topics = {regex};
  FilteredReader reader(input, filter, /*use_index=*/true);
  uint64_t seen = 0;
  log::MessageView m;
  while (reader.next(m)) {
    ++seen;
    try {
      on_message(m);
    } catch (const core::InputError& e) {
      summary.skipped(path, m.offset, m.channel->topic + ": " + e.what());
    }
  }
  if (auto d = reader.damage())
    summary.skipped(path, d->offset, d->what, std::max<uint64_t>(1, reader.damaged_chunks()));
  return seen;
}

// "1s,10m" -> RPE deltas; "" or "none" -> none.
std::vector<eval::RpeOptions> parse_rpe_deltas(const std::string& text) {
  std::vector<eval::RpeOptions> out;
  if (text.empty() || text == "none") return out;
  const std::string rule =
      "rpe_delta = " + text + ", must be a comma-separated list of N s or N m (1s,10m) or none";
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    std::string part = text.substr(start, comma - start);
    if (part.size() < 2) throw core::UsageError(rule);
    eval::RpeOptions o;
    const char unit = part.back();
    if (unit == 's')
      o.unit = eval::RpeUnit::kSeconds;
    else if (unit == 'm')
      o.unit = eval::RpeUnit::kMetres;
    else
      throw core::UsageError(rule);
    part.pop_back();
    size_t used = 0;
    try {
      o.delta = std::stod(part, &used);
    } catch (const std::exception&) {
      throw core::UsageError(rule);
    }
    if (used != part.size() || !(o.delta > 0) || !std::isfinite(o.delta)) throw core::UsageError(rule);
    out.push_back(o);
    start = comma + 1;
  }
  return out;
}

double optional_double(const core::OptionValues& v, const std::string& key, double fallback) {
  const std::string text = v.get_string(key);
  if (text.empty()) return fallback;
  size_t used = 0;
  double x = 0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(x))
    throw core::UsageError(key + " = " + text + ", must be a number");
  return x;
}

// Prints the table (or nothing with --json: the figures go into the summary) and reports.
ExitCode finish(const Invocation& inv, core::RunSummary& summary, const std::string& table) {
  if (!inv.json) std::cout << table;
  return core::report(inv, summary, /*data_on_stdout=*/false);
}

// -------------------------------------------------------------------------------------- trajectory
core::Subcommand trajectory_command() {
  core::ToolSpec s;
  s.name = "auv-eval trajectory";
  s.purpose = "trajectory accuracy: ATE and RPE of an estimated trajectory against the true one";
  s.usage = "[options] EST.auv [TRUTH.auv]";
  s.min_inputs = 1;
  s.max_inputs = 2;
  s.writes_output = false;
  s.binary_output = false;
  s.details =
      "Reads the poses on --topic from EST.auv and the true poses on --truth-topic from TRUTH.auv (or from\n"
      "EST.auv when TRUTH is omitted). Topics are exact names carrying auvkit.NavState (/nav/pose,\n"
      "/truth/pose), auvkit.PoseWithCovariance or auvkit.Trajectory (/slam/trajectory, /truth/trajectory).\n"
      "Each estimate is associated with the truth (interpolated by default), the estimate aligned "
      "(--align),\n"
      "then ATE and the RPE over each --rpe-delta are printed as a table, or with --json as JSON.\n"
      "Exit 3 when a file is missing, has no pose on the topic, or no pose associates.";
  auto& t = s.options;
  t.add({.key = "topic",
         .flag = "topic",
         .short_flag = 't',
         .default_value = "/nav/pose",
         .help = "estimated poses (exact topic name)",
         .unit = "TOPIC"});
  t.add({.key = "truth_topic",
         .flag = "truth-topic",
         .default_value = "/truth/pose",
         .help = "true poses (exact topic name)",
         .unit = "TOPIC"});
  t.add({.key = "align",
         .flag = "align",
         .type = OptionType::kChoice,
         .default_value = "none",
         .help = "alignment of the estimate before ATE (docs/metrics.md)",
         .choices = {"none", "origin", "se3", "sim3", "4dof"}});
  t.add({.key = "align_pairs",
         .flag = "align-pairs",
         .type = OptionType::kInt,
         .default_value = "0",
         .help = "align on the first N associated pairs only (0 = all)",
         .min = 0});
  t.add({.key = "association",
         .flag = "association",
         .type = OptionType::kChoice,
         .default_value = "interpolate",
         .help = "how each estimate finds its true pose",
         .choices = {"interpolate", "nearest"}});
  t.add({.key = "max_time_difference",
         .flag = "max-dt",
         .type = OptionType::kDouble,
         .default_value = "0.02",
         .help = "nearest: largest time difference to a true pose",
         .unit = "s",
         .min = 0});
  t.add({.key = "max_interpolation_gap",
         .flag = "max-gap",
         .type = OptionType::kDouble,
         .default_value = "1",
         .help = "interpolate: largest gap between the bracketing true poses",
         .unit = "s",
         .min = 0});
  t.add({.key = "rpe_delta",
         .flag = "rpe-delta",
         .default_value = "1s",
         .help = "RPE deltas, comma-separated, N s (time) or N m (distance travelled), or none",
         .unit = "LIST"});
  s.examples = {
      "auv-eval trajectory mission.auv",
      "auv-eval trajectory slam.auv truth.auv --topic /slam/trajectory --align se3 --rpe-delta 1s,10m",
      "auv-eval trajectory dr.auv truth.auv --align 4dof --json | jq .result.ate.translation_m.rmse"};
  return {s, [](Invocation& inv) {
            const std::string est_path = inv.inputs[0];
            const std::string truth_path = inv.inputs.size() > 1 ? inv.inputs[1] : inv.inputs[0];
            const std::string topic = inv.options.get_string("topic");
            const std::string truth_topic = inv.options.get_string("truth_topic");
            eval::TrajectoryEvalOptions o;
            o.alignment = eval::parse_alignment(inv.options.get_string("align"));
            o.alignment_pairs = static_cast<std::size_t>(inv.options.get_int("align_pairs"));
            o.association.method = eval::parse_association_method(inv.options.get_string("association"));
            o.association.max_time_difference_ns =
                static_cast<uint64_t>(std::llround(inv.options.get_double("max_time_difference") * 1e9));
            o.association.max_interpolation_gap_ns =
                static_cast<uint64_t>(std::llround(inv.options.get_double("max_interpolation_gap") * 1e9));
            o.rpe = parse_rpe_deltas(inv.options.get_string("rpe_delta"));
            o.validate();

            core::RunSummary summary("auv-eval trajectory");
            const auto estimate = read_trajectory(est_path, topic, summary);
            const auto truth = read_trajectory(truth_path, truth_topic, summary);
            const auto result = eval::evaluate_trajectory(estimate, truth, o);
            summary.set("estimate", est_path + ":" + topic);
            summary.set("truth", truth_path + ":" + truth_topic);
            summary.set("associated", result.associated);
            summary.set("ate_rmse_m", result.ate.translation_m.rmse);
            summary.set("result", result.to_json());
            return finish(inv, summary, result.brief());
          }};
}

// -------------------------------------------------------------------------------------- detections
core::Subcommand detections_command() {
  core::ToolSpec s;
  s.name = "auv-eval detections";
  s.purpose = "detection accuracy: precision, recall, F1 and localization of detections against true objects";
  s.usage = "[options] DET.auv [TRUTH.auv]";
  s.min_inputs = 1;
  s.max_inputs = 2;
  s.writes_output = false;
  s.binary_output = false;
  s.details =
      "Pools every detection with a world position (auvkit.Detections on the topics matching --topic) and\n"
      "matches it one-to-one with the true objects (auvkit.TruthObjects on --truth-topic of TRUTH.auv, or "
      "of\n"
      "DET.auv when TRUTH is omitted; the union over messages by id) within --radius. The detections should\n"
      "be a deduplicated set (the objects a survey found): an object detected in several pings counts once\n"
      "as a true positive and the other detections as false positives. Per-class figures unless\n"
      "--per-class=false. Exit 3 when a file is missing or has no such messages.";
  auto& t = s.options;
  t.add({.key = "topic",
         .flag = "topic",
         .short_flag = 't',
         .default_value = "^/detect/",
         .help = "detections: topics matching this regular expression",
         .unit = "REGEX"});
  t.add({.key = "truth_topic",
         .flag = "truth-topic",
         .default_value = "/truth/objects",
         .help = "true objects (exact topic name)",
         .unit = "TOPIC"});
  t.add({.key = "radius",
         .flag = "radius",
         .short_flag = 'r',
         .type = OptionType::kDouble,
         .default_value = "2",
         .help = "matching radius",
         .unit = "m",
         .min = 0});
  t.add({.key = "assignment",
         .flag = "assignment",
         .type = OptionType::kChoice,
         .default_value = "hungarian",
         .help = "one-to-one matching: optimal (hungarian) or closest pairs first (greedy)",
         .choices = {"hungarian", "greedy"}});
  t.add({.key = "distance",
         .flag = "distance",
         .type = OptionType::kChoice,
         .default_value = "horizontal",
         .help = "distance between a detection and an object: horizontal (north, east) or 3d",
         .choices = {"horizontal", "3d"}});
  t.add({.key = "min_score",
         .flag = "min-score",
         .help = "discard detections with a lower score first (default: keep all)",
         .unit = "SCORE"});
  t.add({.key = "area",
         .flag = "area",
         .help = "surveyed area, for the false alarms per km^2 (default: unknown)",
         .unit = "m2"});
  t.add({.key = "per_class",
         .flag = "per-class",
         .type = OptionType::kBool,
         .default_value = "true",
         .help = "also match and report per class (default true)"});
  s.examples = {"auv-eval detections mission.auv --radius 2",
                "auv-eval detections found.auv truth.auv --topic '^/detect/sss$' --area 250000 --json"};
  return {s, [](Invocation& inv) {
            const std::string det_path = inv.inputs[0];
            const std::string truth_path = inv.inputs.size() > 1 ? inv.inputs[1] : inv.inputs[0];
            const std::string topic = inv.options.get_string("topic");
            const std::string truth_topic = inv.options.get_string("truth_topic");
            eval::DetectionEvalOptions o;
            o.matching_radius_m = inv.options.get_double("radius");
            o.assignment = eval::parse_assignment_method(inv.options.get_string("assignment"));
            o.distance = eval::parse_distance_mode(inv.options.get_string("distance"));
            o.min_score = optional_double(inv.options, "min_score", o.min_score);
            o.surveyed_area_m2 = optional_double(inv.options, "area", o.surveyed_area_m2);
            o.per_class = inv.options.get_bool("per_class");
            o.validate();

            core::RunSummary summary("auv-eval detections");
            const auto detections = read_detections(det_path, topic, summary);
            const auto truth = read_truth_objects(truth_path, truth_topic, summary);
            const auto result = eval::evaluate_detections(detections, truth, o);
            summary.set("detections", det_path + ":" + topic);
            summary.set("truth", truth_path + ":" + truth_topic);
            summary.set("precision", result.overall.to_json()["precision"]);
            summary.set("recall", result.overall.to_json()["recall"]);
            summary.set("result", result.to_json());
            return finish(inv, summary, result.brief());
          }};
}

// ---------------------------------------------------------------------------------------- tracking
core::Subcommand tracking_command() {
  core::ToolSpec s;
  s.name = "auv-eval tracking";
  s.purpose = "tracking accuracy: OSPA, GOSPA and CLEAR MOT (MOTA, MOTP, identity switches) of tracks";
  s.usage = "[options] TRACKS.auv [TRUTH.auv]";
  s.min_inputs = 1;
  s.max_inputs = 2;
  s.writes_output = false;
  s.binary_output = false;
  s.details =
      "Each auvkit.Tracks message on --topic is one frame: its confirmed tracks (all but deleted ones with\n"
      "--all-statuses) against the true objects of the auvkit.TruthObjects message on --truth-topic nearest\n"
      "in time (TRUTH.auv, or TRACKS.auv when TRUTH is omitted); truth is not interpolated, so it should be\n"
      "written at the tracker's rate (auv-sim writes it at every sensor time). Exit 3 when a file is "
      "missing\n"
      "or has no such messages.";
  auto& t = s.options;
  t.add({.key = "topic",
         .flag = "topic",
         .short_flag = 't',
         .default_value = "/track",
         .help = "tracks (exact topic name)",
         .unit = "TOPIC"});
  t.add({.key = "truth_topic",
         .flag = "truth-topic",
         .default_value = "/truth/objects",
         .help = "true objects (exact topic name)",
         .unit = "TOPIC"});
  t.add({.key = "cutoff",
         .flag = "cutoff",
         .type = OptionType::kDouble,
         .default_value = "5",
         .help = "OSPA and GOSPA cutoff c",
         .unit = "m",
         .min = 0});
  t.add({.key = "order",
         .flag = "order",
         .type = OptionType::kDouble,
         .default_value = "1",
         .help = "OSPA and GOSPA order p (>= 1)",
         .min = 1});
  t.add({.key = "gate",
         .flag = "gate",
         .type = OptionType::kDouble,
         .default_value = "2",
         .help = "CLEAR MOT gating distance T",
         .unit = "m",
         .min = 0});
  t.add({.key = "distance",
         .flag = "distance",
         .type = OptionType::kChoice,
         .default_value = "3d",
         .help = "distance between a track and an object: 3d or horizontal (north, east)",
         .choices = {"3d", "horizontal"}});
  t.add({.key = "all_statuses",
         .flag = "all-statuses",
         .type = OptionType::kBool,
         .default_value = "false",
         .help = "also score tentative tracks (default: confirmed only)"});
  s.examples = {"auv-eval tracking mission.auv", "auv-eval tracking tracks.auv truth.auv --gate 3 --json"};
  return {s, [](Invocation& inv) {
            const std::string track_path = inv.inputs[0];
            const std::string truth_path = inv.inputs.size() > 1 ? inv.inputs[1] : inv.inputs[0];
            const std::string topic = inv.options.get_string("topic");
            const std::string truth_topic = inv.options.get_string("truth_topic");
            eval::TrackingEvalOptions o;
            const auto distance = eval::parse_distance_mode(inv.options.get_string("distance"));
            o.ospa.cutoff_m = o.gospa.cutoff_m = inv.options.get_double("cutoff");
            o.ospa.order = o.gospa.order = inv.options.get_double("order");
            o.mot.gate_m = inv.options.get_double("gate");
            o.ospa.distance = o.gospa.distance = o.mot.distance = distance;
            o.validate();

            core::RunSummary summary("auv-eval tracking");
            auto frames = read_track_frames(track_path, topic, inv.options.get_bool("all_statuses"), summary);
            const auto truth = read_truth_snapshots(truth_path, truth_topic, summary);
            for (auto& f : frames) {
              // The truth snapshot nearest in time (the earlier one on a tie).
              auto it = truth.lower_bound(f.stamp_ns);
              if (it == truth.end() ||
                  (it != truth.begin() && f.stamp_ns - std::prev(it)->first <= it->first - f.stamp_ns))
                it = std::prev(it);
              f.truth = it->second;
            }
            const auto result = eval::evaluate_tracking(frames, o);
            summary.set("tracks", track_path + ":" + topic);
            summary.set("truth", truth_path + ":" + truth_topic);
            summary.set("frames", frames.size());
            summary.set("mota", result.mot.to_json()["mota"]);
            summary.set("result", result.to_json());
            return finish(inv, summary, result.brief());
          }};
}

}  // namespace

eval::Trajectory read_trajectory(const std::string& path, const std::string& topic,
                                 core::RunSummary& summary) {
  // By stamp: a later Trajectory message's pose replaces an earlier one (re-published, refined segments).
  std::map<uint64_t, eval::StampedPose> poses;
  ::auvkit::NavState nav;
  ::auvkit::PoseWithCovariance pwc;
  ::auvkit::Trajectory traj;
  uint64_t other_types = 0;
  const uint64_t seen = for_each_message(path, exact_topic(topic), summary, [&](const log::MessageView& m) {
    if (msg::parse(m, nav)) {
      const auto p = eval::stamped_pose_from(nav);
      poses[p.stamp_ns] = p;
    } else if (msg::parse(m, pwc)) {
      const auto p = eval::stamped_pose_from(pwc);
      poses[p.stamp_ns] = p;
    } else if (msg::parse(m, traj)) {
      for (const auto& p : eval::trajectory_from(traj)) poses[p.stamp_ns] = p;
    } else {
      ++other_types;
    }
  });
  if (seen == 0)
    throw core::InputError(path, std::nullopt, std::string(kTool) + ": no message on topic " + topic);
  if (poses.empty()) {
    throw core::InputError(path, std::nullopt,
                           std::string(kTool) + ": no pose on topic " + topic +
                               " (expected auvkit.NavState, auvkit.PoseWithCovariance or auvkit.Trajectory)");
  }
  eval::Trajectory out;
  out.reserve(poses.size());
  for (auto& [stamp, p] : poses) out.push_back(p);
  return out;
}

std::vector<eval::ObjectPoint> read_detections(const std::string& path, const std::string& topic_regex,
                                               core::RunSummary& summary) {
  std::vector<eval::ObjectPoint> out;
  ::auvkit::Detections d;
  uint64_t messages = 0;
  for_each_message(path, topic_regex, summary, [&](const log::MessageView& m) {
    if (!msg::parse(m, d)) return;  // features, annotations: not detections
    ++messages;
    for (auto& o : eval::objects_from(d)) out.push_back(std::move(o));
  });
  if (messages == 0) {
    throw core::InputError(
        path, std::nullopt,
        std::string(kTool) + ": no auvkit.Detections message on topics matching " + topic_regex);
  }
  return out;
}

std::vector<eval::ObjectPoint> read_truth_objects(const std::string& path, const std::string& topic,
                                                  core::RunSummary& summary) {
  std::map<uint64_t, eval::ObjectPoint> by_id;
  ::auvkit::TruthObjects t;
  uint64_t messages = 0;
  for_each_message(path, exact_topic(topic), summary, [&](const log::MessageView& m) {
    if (!msg::parse(m, t)) return;
    ++messages;
    for (auto& o : eval::objects_from(t)) by_id[o.id] = std::move(o);
  });
  if (messages == 0) {
    throw core::InputError(path, std::nullopt,
                           std::string(kTool) + ": no auvkit.TruthObjects message on topic " + topic);
  }
  std::vector<eval::ObjectPoint> out;
  out.reserve(by_id.size());
  for (auto& [id, o] : by_id) out.push_back(std::move(o));
  return out;
}

std::vector<eval::TrackingFrame> read_track_frames(const std::string& path, const std::string& topic,
                                                   bool all_statuses, core::RunSummary& summary) {
  std::vector<eval::TrackingFrame> frames;
  ::auvkit::Tracks msg;
  for_each_message(path, exact_topic(topic), summary, [&](const log::MessageView& m) {
    if (!msg::parse(m, msg)) return;
    eval::TrackingFrame f;
    f.stamp_ns = msg.stamp_ns() != 0 ? msg.stamp_ns() : m.log_time;
    f.estimates = eval::objects_from(msg, all_statuses);
    frames.push_back(std::move(f));
  });
  if (frames.empty()) {
    throw core::InputError(path, std::nullopt,
                           std::string(kTool) + ": no auvkit.Tracks message on topic " + topic);
  }
  std::stable_sort(frames.begin(), frames.end(),
                   [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  return frames;
}

std::map<uint64_t, std::vector<eval::ObjectPoint>> read_truth_snapshots(const std::string& path,
                                                                        const std::string& topic,
                                                                        core::RunSummary& summary) {
  std::map<uint64_t, std::vector<eval::ObjectPoint>> out;
  ::auvkit::TruthObjects msg;
  for_each_message(path, exact_topic(topic), summary, [&](const log::MessageView& m) {
    if (!msg::parse(m, msg)) return;
    out[msg.stamp_ns() != 0 ? msg.stamp_ns() : m.log_time] = eval::objects_from(msg);
  });
  if (out.empty()) {
    throw core::InputError(path, std::nullopt,
                           std::string(kTool) + ": no auvkit.TruthObjects message on topic " + topic);
  }
  return out;
}

std::vector<core::Subcommand> auv_eval_commands() {
  return {trajectory_command(), detections_command(), tracking_command()};
}

int auv_eval_main(int argc, char** argv) {
  return core::run_subcommands(
      kTool, "measure auvkit products against ground truth (trajectories, detections, tracks)",
      auv_eval_commands(), argc, argv);
}

}  // namespace auvkit::tools
