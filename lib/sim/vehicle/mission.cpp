#include "sim/vehicle/mission.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

#include "eval/mesh_tree.h"
#include "geo/rotation.h"

namespace auvkit::sim {

std::string to_string(WaypointKind kind) {
  switch (kind) {
    case WaypointKind::kTransit: return "transit";
    case WaypointKind::kLineStart: return "line_start";
    case WaypointKind::kLineEnd: return "line_end";
    case WaypointKind::kHullRelative: return "hull_relative";
  }
  return "transit";
}

namespace {

constexpr NumberRule kPositive{.min = 0.0, .min_exclusive = true};

// The vertical reference: "depth_m" (default `depth_fallback`) or "altitude_m" above the seabed, not both.
struct Vertical {
  double depth_m = 10.0;
  double altitude_m = std::numeric_limits<double>::quiet_NaN();
};

Vertical read_vertical(Config& c, const World& world, double depth_fallback) {
  Vertical v;
  if (c.has("altitude_m")) {
    if (c.has("depth_m")) c.fail("altitude_m", "give either depth_m or altitude_m, not both");
    v.altitude_m = c.number("altitude_m", kPositive);
    if (world.seabed.depth_m.empty()) c.fail("altitude_m", "altitude needs a seabed in the world, and it has none");
  } else {
    v.depth_m = c.number("depth_m", depth_fallback, {.min = 0.0});
  }
  return v;
}

Eigen::Vector2d read_point2(Config& c, const std::string& key, const Eigen::Vector2d& fallback) {
  std::vector<double> v = c.numbers(key, {fallback.x(), fallback.y()});
  if (v.size() != 2) c.fail(key, "must be [north_m, east_m]");
  return {v[0], v[1]};
}

std::vector<double> read_depths(Config& c) {
  std::vector<double> d;
  if (c.has("depths_m")) {
    if (c.has("depth_m")) c.fail("depths_m", "give either depth_m or depths_m, not both");
    d = c.numbers("depths_m", {});
    if (d.empty()) c.fail("depths_m", "must list at least one depth");
    for (double x : d)
      if (x < 0.0) c.fail("depths_m", "depths must be >= 0");
  } else {
    d = {c.number("depth_m", 10.0, {.min = 0.0})};
  }
  return d;
}

PlanWaypoint at(double n, double e, double d, double speed, WaypointKind kind, const Vertical& v, const World& world) {
  PlanWaypoint w;
  w.position_m = {n, e, d};
  w.speed_mps = speed;
  w.kind = kind;
  if (v.altitude_m == v.altitude_m) {
    w.altitude_m = v.altitude_m;
    w.position_m.z() = std::max(0.0, world.seabed.depth_at(n, e) - v.altitude_m);
  }
  return w;
}

// Line-of-sight waypoints look along their leg; the first one along the first leg.
void fill_leg_yaws(std::vector<PlanWaypoint>& plan) {
  double yaw = 0.0;
  for (std::size_t i = 1; i < plan.size(); ++i) {
    const Eigen::Vector3d d = plan[i].position_m - plan[i - 1].position_m;
    if (d.head<2>().norm() > 1e-6) yaw = std::atan2(d.y(), d.x());
    if (i == 1 && !plan[0].hold_yaw) plan[0].yaw_rad = yaw;
    if (!plan[i].hold_yaw) plan[i].yaw_rad = yaw;
  }
}

MissionPlan lawnmower(Config& c, const World& world) {
  const Eigen::Vector2d origin = read_point2(c, "origin_m", Eigen::Vector2d::Zero());
  const double heading = geo::deg_to_rad(c.number("heading_deg", 0.0));
  const double length = c.number("line_length_m", 100.0, kPositive);
  const double spacing = c.number("line_spacing_m", 20.0, kPositive);
  const int64_t count = c.integer("line_count", 4, {.min = 1, .max = 10000});
  const double speed = c.number("speed_mps", 1.5, kPositive);
  const double side = c.choice("first_turn", "starboard", {"starboard", "port"}) == "starboard" ? 1.0 : -1.0;
  const Vertical v = read_vertical(c, world, 10.0);
  const Eigen::Vector2d t(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d n = side * Eigen::Vector2d(-t.y(), t.x());
  MissionPlan plan;
  plan.type = "lawnmower";
  for (int64_t k = 0; k < count; ++k) {
    const Eigen::Vector2d base = origin + static_cast<double>(k) * spacing * n;
    const bool forward = k % 2 == 0;
    const Eigen::Vector2d a = forward ? base : base + length * t;
    const Eigen::Vector2d b = forward ? base + length * t : base;
    plan.waypoints.push_back(at(a.x(), a.y(), v.depth_m, speed, WaypointKind::kLineStart, v, world));
    plan.waypoints.push_back(at(b.x(), b.y(), v.depth_m, speed, WaypointKind::kLineEnd, v, world));
  }
  fill_leg_yaws(plan.waypoints);
  return plan;
}

MissionPlan waypoints(Config& c, const World&) {
  const double speed = c.number("speed_mps", 1.0, kPositive);
  const nlohmann::json* list = c.raw("waypoints");
  if (list == nullptr || !list->is_array() || list->size() < 2)
    c.fail("waypoints", "must be an array of at least 2 waypoints ([n, e, d] or objects)");
  MissionPlan plan;
  plan.type = "waypoints";
  for (std::size_t i = 0; i < list->size(); ++i) {
    const nlohmann::json& e = (*list)[i];
    const std::string key = "waypoints[" + std::to_string(i) + "]";
    PlanWaypoint w;
    w.speed_mps = speed;
    if (e.is_array()) {
      if (e.size() != 3) c.fail(key, "must be [north_m, east_m, depth_m]");
      for (int j = 0; j < 3; ++j) {
        if (!e[static_cast<std::size_t>(j)].is_number()) c.fail(key, "must be [north_m, east_m, depth_m] numbers");
        w.position_m[j] = e[static_cast<std::size_t>(j)].get<double>();
      }
    } else if (e.is_object()) {
      Config o(e, c.file(), c.path().empty() ? key : c.path() + "." + key);
      w.position_m = o.vector3("position_m", Eigen::Vector3d::Zero());
      if (!o.has("position_m")) o.fail("position_m", "required [north_m, east_m, depth_m] is missing");
      w.speed_mps = o.number("speed_mps", speed, kPositive);
      if (o.has("heading_deg")) {
        w.hold_yaw = true;
        w.yaw_rad = geo::wrap_pi(geo::deg_to_rad(o.number("heading_deg")));
      }
      const std::string kind = o.choice("kind", "transit", {"transit", "line_start", "line_end", "hull_relative"});
      for (WaypointKind k : {WaypointKind::kTransit, WaypointKind::kLineStart, WaypointKind::kLineEnd,
                             WaypointKind::kHullRelative})
        if (to_string(k) == kind) w.kind = k;
      o.finish();
    } else {
      c.fail(key, "must be [north_m, east_m, depth_m] or an object with position_m");
    }
    if (w.position_m.z() < 0.0) c.fail(key, "depth must be >= 0");
    plan.waypoints.push_back(w);
  }
  fill_leg_yaws(plan.waypoints);
  return plan;
}

MissionPlan box(Config& c, const World& world) {
  const Eigen::Vector2d center = read_point2(c, "center_m", Eigen::Vector2d::Zero());
  const double heading = geo::deg_to_rad(c.number("heading_deg", 0.0));
  const double length = c.number("length_m", 20.0, kPositive);
  const double width = c.number("width_m", 10.0, kPositive);
  const double speed = c.number("speed_mps", 1.0, kPositive);
  const std::vector<double> depths = read_depths(c);
  (void)world;
  const Eigen::Vector2d t(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d n(-t.y(), t.x());  // starboard of the heading
  // Clockwise seen from above: the centre stays on the starboard side.
  const std::array<Eigen::Vector2d, 4> corners = {
      center - 0.5 * length * t - 0.5 * width * n, center + 0.5 * length * t - 0.5 * width * n,
      center + 0.5 * length * t + 0.5 * width * n, center - 0.5 * length * t + 0.5 * width * n};
  MissionPlan plan;
  plan.type = "box";
  for (double d : depths) {
    for (int k = 0; k <= 4; ++k) {
      const Eigen::Vector2d& p = corners[static_cast<std::size_t>(k % 4)];
      PlanWaypoint w;
      w.position_m = {p.x(), p.y(), d};
      w.speed_mps = speed;
      w.kind = k == 0 ? WaypointKind::kLineStart : WaypointKind::kLineEnd;
      plan.waypoints.push_back(w);
    }
  }
  fill_leg_yaws(plan.waypoints);
  return plan;
}

// Outward horizontal normal n (from the hull to the vehicle) -> the heading that points the chosen side of
// the vehicle at the hull: bow: x_body = -n; starboard: y_body = -n; port: y_body = n, with
// x_body = (cos yaw, sin yaw), y_body = (-sin yaw, cos yaw).
double facing_yaw(const Eigen::Vector2d& n, const std::string& facing) {
  if (facing == "starboard") return std::atan2(n.x(), -n.y());
  if (facing == "port") return std::atan2(-n.x(), n.y());
  return std::atan2(-n.y(), -n.x());
}

MissionPlan hull_strips(Config& c, const World& world) {
  const std::string name = c.string("structure");
  const Structure* structure = nullptr;
  std::string names;
  for (const Structure& s : world.structures) {
    if (s.name == name) structure = &s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  if (structure == nullptr)
    c.fail("structure", "no structure named \"" + name + "\" in the world (it has: " + (names.empty() ? "none" : names) + ")");
  if (structure->mesh.triangles.empty()) c.fail("structure", "structure \"" + name + "\" has an empty mesh");
  const double standoff = c.number("standoff_m", 1.5, {.min = 0.3, .max = 10.0});
  const std::vector<double> depths = read_depths(c);
  const std::string side = c.choice("side", "both", {"both", "port", "starboard"});
  const std::string facing = c.choice("facing", "bow", {"bow", "starboard", "port"});
  const double spacing = c.number("spacing_m", 1.0, {.min = 0.1});
  const double speed = c.number("speed_mps", 0.3, kPositive);
  const double transit_speed = c.number("transit_speed_mps", 0.5, kPositive);
  std::optional<double> hull_heading;
  if (c.has("hull_heading_deg")) hull_heading = geo::deg_to_rad(c.number("hull_heading_deg"));

  const auto& verts = structure->mesh.vertices_m;
  // The hull's long axis: the principal axis of its vertices in the horizontal plane (or as given).
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& v : verts) centroid += v.head<2>();
  centroid /= static_cast<double>(verts.size());
  Eigen::Vector2d axis;
  if (hull_heading) {
    axis = {std::cos(*hull_heading), std::sin(*hull_heading)};
  } else {
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& v : verts) cov += (v.head<2>() - centroid) * (v.head<2>() - centroid).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    axis = eig.eigenvectors().col(1);  // largest eigenvalue
    if (axis.x() < -1e-9 || (std::abs(axis.x()) <= 1e-9 && axis.y() < 0.0)) axis = -axis;
  }
  const Eigen::Vector2d lateral(-axis.y(), axis.x());  // starboard of the bow direction
  double s_min = 1e300, s_max = -1e300, l_max = 0.0;
  for (const auto& v : verts) {
    const Eigen::Vector2d r = v.head<2>() - centroid;
    s_min = std::min(s_min, r.dot(axis));
    s_max = std::max(s_max, r.dot(axis));
    l_max = std::max(l_max, std::abs(r.dot(lateral)));
  }
  const eval::MeshTree tree(structure->mesh);
  const int samples = std::max(2, static_cast<int>(std::ceil((s_max - s_min) / spacing)) + 1);

  // One strip: points at the standoff from the hull at depth d on one side, from s_min to s_max (or back).
  auto strip = [&](double d, double sign, bool forward) {
    std::vector<PlanWaypoint> out;
    for (int k = 0; k < samples; ++k) {
      const int kk = forward ? k : samples - 1 - k;
      const double s = s_min + (s_max - s_min) * kk / (samples - 1);
      Eigen::Vector2d x = centroid + s * axis + sign * (l_max + standoff) * lateral;
      Eigen::Vector2d normal = sign * lateral;
      // Project onto the offset surface: x <- nearest(x) + standoff * n_horizontal, a few times.
      for (int it = 0; it < 8; ++it) {
        const auto near = tree.nearest(Eigen::Vector3d(x.x(), x.y(), d));
        Eigen::Vector2d off = x - near.point_m.head<2>();
        if (off.norm() > 1e-6) normal = off.normalized();
        x = near.point_m.head<2>() + standoff * normal;
      }
      const auto check = tree.nearest(Eigen::Vector3d(x.x(), x.y(), d));
      if (std::abs(check.distance_m - standoff) > 0.1 * standoff) continue;  // no hull at this depth here
      PlanWaypoint w;
      w.position_m = {x.x(), x.y(), d};
      w.hold_yaw = true;
      w.yaw_rad = facing_yaw(normal, facing);
      w.speed_mps = speed;
      w.kind = WaypointKind::kHullRelative;
      out.push_back(w);
    }
    if (out.size() < 2)
      c.fail("depths_m", "no hull side within the standoff at depth " + std::to_string(d) + " m (the structure spans " +
                             "depths its mesh has)");
    out.front().kind = WaypointKind::kLineStart;
    out.front().speed_mps = transit_speed;
    out.back().kind = WaypointKind::kLineEnd;
    return out;
  };

  std::vector<double> signs;
  if (side != "starboard") signs.push_back(-1.0);
  if (side != "port") signs.push_back(1.0);
  MissionPlan plan;
  plan.type = "hull_strips";
  bool forward = true;
  for (std::size_t si = 0; si < signs.size(); ++si) {
    std::vector<double> order = depths;
    if (si % 2 == 1) std::reverse(order.begin(), order.end());  // the other side starts where this one ended
    if (si > 0) {
      // Around the end of the hull to the other side, clear of it, at the last strip's depth.
      const PlanWaypoint last = plan.waypoints.back();
      const double s_end = forward ? s_min : s_max;  // `forward` is already flipped for the next strip
      const double beyond = s_end + (forward ? -1.0 : 1.0) * (standoff + 2.0);
      for (double sign : {signs[si - 1], signs[si]}) {
        PlanWaypoint w = last;
        const Eigen::Vector2d x = centroid + beyond * axis + sign * (l_max + standoff) * lateral;
        w.position_m = {x.x(), x.y(), last.position_m.z()};
        w.kind = WaypointKind::kTransit;
        w.speed_mps = transit_speed;
        w.yaw_rad = facing_yaw(sign * lateral, facing);
        plan.waypoints.push_back(w);
      }
    }
    for (double d : order) {
      std::vector<PlanWaypoint> s = strip(d, signs[si], forward);
      plan.waypoints.insert(plan.waypoints.end(), s.begin(), s.end());
      forward = !forward;
    }
  }
  return plan;
}

}  // namespace

MissionPlan build_mission_plan(Config& mission, const World& world) {
  const std::string type = mission.choice("type", "lawnmower", {"lawnmower", "waypoints", "hull_strips", "box"});
  MissionPlan plan;
  if (type == "lawnmower") plan = lawnmower(mission, world);
  else if (type == "waypoints") plan = waypoints(mission, world);
  else if (type == "hull_strips") plan = hull_strips(mission, world);
  else plan = box(mission, world);
  mission.finish();
  return plan;
}

double plan_length_m(const std::vector<PlanWaypoint>& plan) {
  double len = 0.0;
  for (std::size_t i = 1; i < plan.size(); ++i) len += (plan[i].position_m - plan[i - 1].position_m).norm();
  return len;
}

double plan_duration_s(const std::vector<PlanWaypoint>& plan) {
  double t = 0.0;
  for (std::size_t i = 1; i < plan.size(); ++i) t += (plan[i].position_m - plan[i - 1].position_m).norm() / plan[i].speed_mps;
  return t;
}

}  // namespace auvkit::sim
