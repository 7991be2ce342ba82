#include "sim/worldgen/worldgen.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "eval/mesh_io.h"
#include "geo/rotation.h"

namespace auvkit::sim {
namespace {

using Eigen::Vector3d;

std::filesystem::path resolve(const std::string& file, const std::filesystem::path& dir) {
  const std::filesystem::path p(file);
  return p.is_absolute() ? p : dir / p;
}

// [n, e] or [n, e, d]; nullopt depth when only two are given.
struct Position {
  double north_m = 0.0, east_m = 0.0;
  std::optional<double> down_m;
};
Position read_position(Config& c, const std::string& key, bool required) {
  if (!c.has(key)) {
    if (required) c.fail(key, "required position [north, east] or [north, east, down] is missing");
    return {};
  }
  const auto v = c.numbers(key, {});
  if (v.size() != 2 && v.size() != 3) c.fail(key, "must be [north, east] or [north, east, down] (metres)");
  Position p{v[0], v[1], std::nullopt};
  if (v.size() == 3) p.down_m = v[2];
  return p;
}

Eigen::Quaterniond read_attitude(Config& c, double default_roll_deg = 0.0) {
  return geo::from_roll_pitch_yaw(geo::deg_to_rad(c.number("roll_deg", default_roll_deg)),
                                  geo::deg_to_rad(c.number("pitch_deg", 0.0)),
                                  geo::deg_to_rad(c.number("yaw_deg", 0.0)));
}

std::array<double, 2> range_or(Config& c, const std::string& key, std::array<double, 2> fallback, double min_value) {
  const auto v = c.numbers(key, {fallback[0], fallback[1]});
  if (v.size() != 2 || v[0] < min_value || v[1] < v[0]) {
    c.fail(key, "must be [min, max] with " + std::to_string(min_value) + " <= min <= max");
  }
  return {v[0], v[1]};
}

ObjectShape parse_shape(const std::string& s) {
  static const std::map<std::string, ObjectShape> kShapes = {
      {"sphere", ObjectShape::kSphere}, {"cylinder", ObjectShape::kCylinder}, {"box", ObjectShape::kBox},
      {"debris", ObjectShape::kDebris}, {"wreck", ObjectShape::kWreck},       {"mesh", ObjectShape::kMesh}};
  return kShapes.at(s);
}
const std::vector<std::string> kShapeNames = {"sphere", "cylinder", "box", "debris", "wreck", "mesh"};

// Diameter from radius_m, diameter_m or size_m[index]; fallback when none is given.
double read_diameter(Config& c, double fallback, int size_index) {
  if (c.has("radius_m")) return 2 * c.number("radius_m", {.min = 0.0, .min_exclusive = true});
  if (c.has("diameter_m")) return c.number("diameter_m", {.min = 0.0, .min_exclusive = true});
  if (c.has("size_m")) {
    const Vector3d s = c.vector3("size_m", Vector3d::Ones());
    if (s.minCoeff() <= 0) c.fail("size_m", "must be > 0 in every axis");
    return s[size_index];
  }
  return fallback;
}

Vector3d read_size(Config& c, const Vector3d& fallback) {
  const Vector3d s = c.vector3("size_m", fallback);
  if (s.minCoeff() <= 0) c.fail("size_m", "must be > 0 in every axis");
  return s;
}

// The object's mesh in its own frame from its shape keys.
eval::TriangleMesh object_mesh(Config& c, ObjectShape shape, uint64_t id, uint64_t seed,
                               const std::filesystem::path& dir) {
  switch (shape) {
    case ObjectShape::kSphere: return make_sphere_mesh(read_diameter(c, 1.0, 0) / 2);
    case ObjectShape::kCylinder: {
      // A typical cylindrical mine: 0.53 m diameter, 2 m long.
      const double d = read_diameter(c, 0.53, 1);
      const double length = c.has("size_m") ? c.vector3("size_m", Vector3d::Ones()).x()
                                            : c.number("length_m", 2.0, {.min = 0.0, .min_exclusive = true});
      return make_cylinder_mesh(d / 2, length);
    }
    case ObjectShape::kBox: return make_box_mesh(read_size(c, Vector3d::Ones()));
    case ObjectShape::kDebris: {
      Rng rng = Rng::stream(seed, "world/debris/" + std::to_string(id));
      return make_debris_mesh(read_size(c, Vector3d(3, 3, 0.5)), rng);
    }
    case ObjectShape::kWreck: {
      const double length = c.number("length_m", 30.0, {.min = 0.0, .min_exclusive = true});
      return make_wreck_mesh(read_size(c, Vector3d(length, length / 5, length / 6)));
    }
    case ObjectShape::kMesh: {
      const auto path = resolve(c.string("file"), dir);
      const double scale = c.number("scale", 1.0, {.min = 0.0, .min_exclusive = true});
      eval::TriangleMesh m = eval::load_mesh(path.string());
      for (auto& v : m.vertices_m) v *= scale;
      centre_mesh(m);
      return m;
    }
  }
  return {};
}

// Velocity: "drift": true follows the current; "velocity_mps": [n, e] or [n, e, d]; otherwise fixed.
Vector3d read_velocity(Config& c, const Vector3d& current_mps) {
  const bool drift = c.boolean("drift", false);
  if (drift && c.has("velocity_mps")) c.fail("velocity_mps", "give either drift: true or velocity_mps, not both");
  if (drift) return current_mps;
  if (!c.has("velocity_mps")) return Vector3d::Zero();
  const auto v = c.numbers("velocity_mps", {});
  if (v.size() != 2 && v.size() != 3) c.fail("velocity_mps", "must be [north, east] or [north, east, down] (m/s)");
  return {v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

}  // namespace

void rest_on_seabed(WorldObject& o, const Seabed& seabed, double burial_m) {
  // z_centre = min over vertices v of (seabed depth under v - v_z): no vertex below the seabed, one on it.
  double z = std::numeric_limits<double>::infinity();
  for (const auto& v : o.mesh.vertices_m) {
    const Vector3d w = o.orientation * v;
    z = std::min(z, seabed.depth_at(o.position_m.x() + w.x(), o.position_m.y() + w.y()) - w.z());
  }
  o.position_m.z() = (std::isfinite(z) ? z : seabed.depth_at(o.position_m.x(), o.position_m.y())) + burial_m;
}

std::vector<WorldObject> build_objects(Config& world, const Seabed& seabed, const Vector3d& current_mps,
                                       uint64_t seed, const std::filesystem::path& dir) {
  std::vector<WorldObject> objects;
  std::set<uint64_t> ids;
  auto objects_config = world.children("objects");
  for (std::size_t i = 0; i < objects_config.size(); ++i) {
    Config& c = objects_config[i];
    WorldObject o;
    o.id = static_cast<uint64_t>(c.integer("id", static_cast<int64_t>(i + 1), {.min = 1}));
    if (!ids.insert(o.id).second) c.fail("id", "duplicate object id " + std::to_string(o.id));
    o.shape = parse_shape(c.choice("shape", "sphere", kShapeNames));
    o.class_name = c.string("class", o.shape == ObjectShape::kWreck ? "wreck" : o.shape == ObjectShape::kDebris ? "debris" : "object");
    const Position p = read_position(c, "position_m", true);
    // A wreck lies heeled over on the seabed unless told otherwise.
    o.orientation = read_attitude(c, o.shape == ObjectShape::kWreck ? 15.0 : 0.0);
    o.reflectivity = static_cast<float>(c.number("reflectivity", 0.5, {.min = 0.0, .max = 1.0}));
    o.velocity_mps = read_velocity(c, current_mps);
    const double burial = c.number("burial_m", 0.0, {.min = 0.0});
    o.mesh = object_mesh(c, o.shape, o.id, seed, dir);
    if (o.mesh.triangles.empty()) c.fail("shape", "the object has no triangles");
    c.finish();
    o.size_m = mesh_extent(o.mesh);
    o.position_m = Vector3d(p.north_m, p.east_m, p.down_m.value_or(0.0));
    if (!p.down_m) rest_on_seabed(o, seabed, burial);
    objects.push_back(std::move(o));
  }

  if (auto rc = world.optional_child("random_objects")) {
    if (!rc->has("count")) rc->fail("count", "required number is missing");
    const auto count = rc->integer("count", 0, {.min = 0, .max = 100000});
    Rng rng = Rng::stream(seed, "world/objects");
    std::vector<std::string> classes = {"mine_like"};
    if (const auto* raw = rc->raw("classes")) {
      classes.clear();
      if (!raw->is_array() || raw->empty()) rc->fail("classes", "must be a non-empty array of strings");
      for (const auto& e : *raw) {
        if (!e.is_string()) rc->fail("classes", "must be a non-empty array of strings");
        classes.push_back(e.get<std::string>());
      }
    }
    std::vector<ObjectShape> shapes = {ObjectShape::kSphere, ObjectShape::kCylinder, ObjectShape::kBox};
    if (const auto* raw = rc->raw("shapes")) {
      shapes.clear();
      if (!raw->is_array() || raw->empty()) rc->fail("shapes", "must be a non-empty array of shape names");
      for (const auto& e : *raw) {
        const std::string s = e.is_string() ? e.get<std::string>() : "";
        if (s != "sphere" && s != "cylinder" && s != "box" && s != "debris") {
          rc->fail("shapes", "each must be one of sphere, cylinder, box, debris; got " + e.dump());
        }
        shapes.push_back(parse_shape(s));
      }
    }
    const auto radius = range_or(*rc, "radius_m", {0.2, 0.6}, 1e-3);
    const auto length = range_or(*rc, "length_m", {1.0, 2.5}, 1e-3);
    const auto edge = range_or(*rc, "box_size_m", {0.5, 1.5}, 1e-3);
    const auto refl = range_or(*rc, "reflectivity", {0.4, 0.7}, 0.0);
    const double separation = rc->number("min_separation_m", 5.0, {.min = 0.0});
    const bool drift = rc->boolean("drift", false);
    // Default region: the seabed grid less a 5 % margin.
    const double n0 = seabed.origin_north_m, e0 = seabed.origin_east_m;
    const double n1 = n0 + seabed.cell_m * (seabed.columns - 1), e1 = e0 + seabed.cell_m * (seabed.rows - 1);
    std::array<double, 4> region = {n0 + 0.05 * (n1 - n0), e0 + 0.05 * (e1 - e0), n1 - 0.05 * (n1 - n0), e1 - 0.05 * (e1 - e0)};
    if (auto gc = rc->optional_child("region")) {
      const auto lo = gc->numbers("min_m", {region[0], region[1]});
      const auto hi = gc->numbers("max_m", {region[2], region[3]});
      if (lo.size() != 2 || hi.size() != 2 || lo[0] > hi[0] || lo[1] > hi[1]) {
        gc->fail("max_m", "min_m and max_m must be [north, east] with min <= max");
      }
      gc->finish();
      region = {lo[0], lo[1], hi[0], hi[1]};
    }
    rc->finish();
    uint64_t next_id = ids.empty() ? 1 : *ids.rbegin() + 1;
    for (int64_t k = 0; k < count; ++k) {
      WorldObject o;
      o.id = next_id++;
      o.class_name = classes[rng.below(classes.size())];
      o.shape = shapes[rng.below(shapes.size())];
      // Rejection sampling against every object placed so far (hand-placed ones included).
      bool placed = false;
      for (int attempt = 0; attempt < 1000 && !placed; ++attempt) {
        o.position_m = Vector3d(rng.uniform(region[0], region[2]), rng.uniform(region[1], region[3]), 0.0);
        placed = std::all_of(objects.begin(), objects.end(), [&](const WorldObject& other) {
          return (other.position_m.head<2>() - o.position_m.head<2>()).norm() >= separation;
        });
      }
      if (!placed) {
        rc->fail("min_separation_m", "could not place object " + std::to_string(k + 1) + " of " + std::to_string(count) +
                                         " at least " + std::to_string(separation) + " m from the others; lower it or enlarge the region");
      }
      o.orientation = geo::from_roll_pitch_yaw(0.0, 0.0, rng.uniform(-M_PI, M_PI));
      o.reflectivity = static_cast<float>(rng.uniform(refl[0], refl[1]));
      const double r = rng.uniform(radius[0], radius[1]);
      switch (o.shape) {
        case ObjectShape::kSphere: o.mesh = make_sphere_mesh(r); break;
        case ObjectShape::kCylinder: o.mesh = make_cylinder_mesh(r, rng.uniform(length[0], length[1])); break;
        case ObjectShape::kBox: {
          const Vector3d s(rng.uniform(edge[0], edge[1]), rng.uniform(edge[0], edge[1]), rng.uniform(edge[0], edge[1]));
          o.mesh = make_box_mesh(s);
          break;
        }
        default: {
          Rng shape_rng = Rng::stream(seed, "world/debris/" + std::to_string(o.id));
          o.mesh = make_debris_mesh(Vector3d(3, 3, 0.5), shape_rng);
        }
      }
      o.size_m = mesh_extent(o.mesh);
      o.velocity_mps = drift ? current_mps : Vector3d::Zero();
      rest_on_seabed(o, seabed);
      objects.push_back(std::move(o));
    }
  }
  return objects;
}

std::vector<Structure> build_structures(Config& world, const std::filesystem::path& dir) {
  std::vector<Structure> out;
  auto configs = world.children("structures");
  for (std::size_t i = 0; i < configs.size(); ++i) {
    Config& c = configs[i];
    const std::string name = c.string("name", "structure" + std::to_string(i + 1));
    const Position p = read_position(c, "position_m", false);
    const Vector3d position(p.north_m, p.east_m, p.down_m.value_or(0.0));
    const Eigen::Quaterniond q = read_attitude(c);
    const auto reflectivity = static_cast<float>(c.number("reflectivity", 0.8, {.min = 0.0, .max = 1.0}));
    std::vector<NamedMesh> parts;
    if (c.has("procedural")) {
      c.choice("procedural", "stern", {"stern"});
      if (c.has("file")) c.fail("file", "give either file or procedural, not both");
      SternOptions o;
      const NumberRule positive{.min = 0.0, .min_exclusive = true};
      o.hull_length_m = c.number("hull_length_m", o.hull_length_m, positive);
      o.beam_m = c.number("beam_m", o.beam_m, positive);
      o.draft_m = c.number("draft_m", o.draft_m, positive);
      o.freeboard_m = c.number("freeboard_m", o.freeboard_m, positive);
      o.propeller_diameter_m = c.number("propeller_diameter_m", o.propeller_diameter_m, positive);
      o.blades = static_cast<int>(c.integer("blades", o.blades, {.min = 2, .max = 9}));
      o.pitch_ratio = c.number("pitch_ratio", o.pitch_ratio, positive);
      o.blade_thickness_m = c.number("blade_thickness_m", o.blade_thickness_m, positive);
      o.hub_diameter_m = c.number("hub_diameter_m", o.hub_diameter_m, positive);
      o.hub_length_m = c.number("hub_length_m", o.hub_length_m, positive);
      o.shaft_diameter_m = c.number("shaft_diameter_m", o.shaft_diameter_m, positive);
      o.shaft_length_m = c.number("shaft_length_m", o.shaft_length_m, positive);
      o.rudder_height_m = c.number("rudder_height_m", o.rudder_height_m, positive);
      o.rudder_chord_m = c.number("rudder_chord_m", o.rudder_chord_m, positive);
      o.rudder_thickness_ratio = c.number("rudder_thickness_ratio", o.rudder_thickness_ratio, {.min = 0.01, .max = 0.4});
      o.rudder_gap_m = c.number("rudder_gap_m", o.rudder_gap_m, {.min = 0.0});
      if (o.hub_diameter_m >= o.propeller_diameter_m) c.fail("hub_diameter_m", "must be smaller than propeller_diameter_m");
      if (o.shaft_depth_m() - o.propeller_diameter_m / 2 <= 0) {
        c.fail("propeller_diameter_m", "the propeller would break the surface: draft_m - 1.05 * propeller_diameter_m must be > 0");
      }
      for (auto& part : make_stern_parts(o)) parts.push_back({name + "/" + part.part, std::move(part.mesh)});
    } else {
      const auto path = resolve(c.string("file"), dir);
      const double scale = c.number("scale", 1.0, {.min = 0.0, .min_exclusive = true});
      eval::TriangleMesh m = eval::load_mesh(path.string());
      for (auto& v : m.vertices_m) v *= scale;
      parts.push_back({name, std::move(m)});
    }
    c.finish();
    for (auto& part : parts) {
      Structure s;
      s.name = std::move(part.part);
      s.reflectivity = reflectivity;
      s.mesh = std::move(part.mesh);
      for (auto& v : s.mesh.vertices_m) v = q * v + position;
      out.push_back(std::move(s));
    }
  }
  return out;
}

World build_world(Config& c, uint64_t seed, const std::filesystem::path& dir) {
  World w;
  if (auto oc = c.optional_child("origin")) {
    w.origin_latitude_deg = oc->number("latitude_deg", 0.0, {.min = -90.0, .max = 90.0});
    w.origin_longitude_deg = oc->number("longitude_deg", 0.0, {.min = -360.0, .max = 360.0});
    oc->finish();
  }
  w.current_mps = c.vector3("current_mps", Vector3d::Zero());
  w.sound_speed_mps = c.number("sound_speed_mps", 1500.0, {.min = 1300.0, .max = 1700.0});
  if (auto sc = c.optional_child("seabed")) {
    w.seabed = build_seabed(*sc, seed, dir);
  } else {
    static const nlohmann::json kEmptyObject = nlohmann::json::object();
    Config defaults(kEmptyObject, c.file(), c.path().empty() ? "seabed" : c.path() + ".seabed");
    w.seabed = build_seabed(defaults, seed, dir);
  }
  w.objects = build_objects(c, w.seabed, w.current_mps, seed, dir);
  w.structures = build_structures(c, dir);
  c.finish();
  return w;
}

}  // namespace auvkit::sim
