#include "sim/simulator.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <cmath>
#include <fstream>
#include <sstream>

#include "auvkit/mesh.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/plan.pb.h"
#include "auvkit/truth.pb.h"
#include "core/error.h"
#include "decode/xtf_writer.h"
#include "geo/geodetic.h"
#include "core/time.h"
#include "foxglove/Grid.pb.h"
#include "geo/rotation.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "sim/config.h"
#include "sim/embree/embree_caster.h"
#include "sim/vehicle/vehicle_sim.h"
#include "sim/worldgen/worldgen.h"

namespace auvkit::sim {
namespace {

constexpr double kDefaultMaxDurationS = 4 * 3600.0;
// 2026-06-01T00:00:00Z: a fixed default start, so that a scenario without one is still reproducible.
constexpr uint64_t kDefaultStartNs = 1780272000ull * 1000000000ull;

geo::SensorMounting read_mounting(Config& c) {
  geo::SensorMounting m;
  m.lever_arm_body_m = c.vector3("lever_arm_m", Eigen::Vector3d::Zero());
  const double roll = c.number("roll_deg", 0.0, {.min = -180, .max = 180});
  const double pitch = c.number("pitch_deg", 0.0, {.min = -90, .max = 90});
  const double yaw = c.number("yaw_deg", 0.0, {.min = -360, .max = 360});
  m.q_body_sensor = geo::from_roll_pitch_yaw(geo::deg_to_rad(roll), geo::deg_to_rad(pitch), geo::deg_to_rad(yaw));
  c.finish();
  return m;
}

void set_vector(foxglove::Vector3* out, const Eigen::Vector3d& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void set_quaternion(foxglove::Quaternion* out, const Eigen::Quaterniond& q) {
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
  out->set_w(q.w());
}

void set_timestamp(google::protobuf::Timestamp* out, uint64_t stamp_ns) {
  out->set_seconds(static_cast<int64_t>(stamp_ns / 1000000000ull));
  out->set_nanos(static_cast<int32_t>(stamp_ns % 1000000000ull));
}

NavState truth_pose(const VehicleTruth& t) {
  NavState s;
  s.set_stamp_ns(t.stamp_ns);
  s.set_frame_id("world");
  s.set_sensor("truth");
  s.set_child_frame_id("body");
  set_vector(s.mutable_position_m(), t.T_world_body.p_m);
  set_quaternion(s.mutable_orientation(), t.T_world_body.q);
  set_vector(s.mutable_velocity_body_mps(), t.velocity_body_mps);
  set_vector(s.mutable_angular_velocity_body_radps(), t.angular_velocity_body_radps);
  return s;
}

TruthObjects truth_objects(const World& world, double t_s, uint64_t stamp_ns) {
  TruthObjects out;
  out.set_stamp_ns(stamp_ns);
  out.set_frame_id("world");
  out.set_sensor("truth");
  for (const auto& o : world.objects) {
    auto* t = out.add_objects();
    t->set_id(o.id);
    t->set_class_name(o.class_name);
    t->set_shape(static_cast<TruthObject::Shape>(static_cast<int>(o.shape) + 1));
    set_vector(t->mutable_position_m(), o.position_at(t_s));
    set_quaternion(t->mutable_orientation(), o.orientation);
    set_vector(t->mutable_velocity_mps(), o.velocity_mps);
    set_vector(t->mutable_size_m(), o.size_m);
    t->set_radius_m(o.horizontal_radius_m());
    t->set_moving(o.moving());
  }
  return out;
}

static_assert(std::endian::native == std::endian::little, "foxglove.Grid data is little-endian; add byte swapping");

// The seabed as a foxglove.Grid whose cell centres are the seabed's nodes (depth_m and backscatter as
// float32 fields), as auv-eval grid reads it.
foxglove::Grid seabed_grid(const Seabed& s, uint64_t stamp_ns) {
  foxglove::Grid g;
  set_timestamp(g.mutable_timestamp(), stamp_ns);
  g.set_frame_id("world");
  set_vector(g.mutable_pose()->mutable_position(),
             {s.origin_north_m - 0.5 * s.cell_m, s.origin_east_m - 0.5 * s.cell_m, 0.0});
  set_quaternion(g.mutable_pose()->mutable_orientation(), Eigen::Quaterniond::Identity());
  g.set_column_count(static_cast<uint32_t>(s.columns));
  g.mutable_cell_size()->set_x(s.cell_m);
  g.mutable_cell_size()->set_y(s.cell_m);
  g.set_cell_stride(8);
  g.set_row_stride(static_cast<uint32_t>(8 * s.columns));
  auto* depth = g.add_fields();
  depth->set_name("depth_m");
  depth->set_offset(0);
  depth->set_type(foxglove::PackedElementField::FLOAT32);
  auto* bs = g.add_fields();
  bs->set_name("backscatter");
  bs->set_offset(4);
  bs->set_type(foxglove::PackedElementField::FLOAT32);
  std::string data(8 * s.rows * s.columns, '\0');
  for (std::size_t i = 0; i < s.rows * s.columns; ++i) {
    const float d = s.depth_m[i];
    const float b = i < s.backscatter.size() ? s.backscatter[i] : 0.0f;
    std::memcpy(&data[8 * i], &d, 4);  // Grid data is little-endian, as this host (static_assert above)
    std::memcpy(&data[8 * i + 4], &b, 4);
  }
  g.set_data(std::move(data));
  return g;
}

Mesh truth_mesh(const Structure& s, uint64_t stamp_ns) {
  Mesh m;
  m.set_stamp_ns(stamp_ns);
  m.set_frame_id("world");
  m.set_sensor("truth");
  m.set_name(s.name);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& v : s.mesh.vertices_m) {
    for (int i = 0; i < 3; ++i) m.add_positions_m(static_cast<float>(v[i]));
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  for (const auto& t : s.mesh.triangles) {
    for (int i = 0; i < 3; ++i) m.add_triangles(t[i]);
  }
  m.set_vertex_count(s.mesh.vertices_m.size());
  m.set_triangle_count(s.mesh.triangles.size());
  if (!s.mesh.vertices_m.empty()) {
    set_vector(m.mutable_bounds_min_m(), lo);
    set_vector(m.mutable_bounds_max_m(), hi);
  }
  m.set_watertight(eval::check_watertight(eval::weld_vertices(s.mesh, 0.0)).watertight);
  return m;
}

// The vehicle's plan as an auvkit.CoveragePlan (/plan/mission), for auv-eval coverage and the viewers.
CoveragePlan mission_plan(const VehicleSimulation& v, const std::string& vehicle, const std::string& name,
                          uint64_t stamp_ns) {
  CoveragePlan p;
  p.set_stamp_ns(stamp_ns);
  p.set_frame_id("world");
  p.set_sensor("sim." + v.mission_type());
  p.set_name(name);
  p.set_vehicle(vehicle);
  uint64_t id = 0;
  for (const auto& w : v.plan()) {
    auto* o = p.add_waypoints();
    o->set_id(id++);
    switch (w.kind) {
      case WaypointKind::kTransit: o->set_kind(Waypoint::KIND_TRANSIT); break;
      case WaypointKind::kLineStart: o->set_kind(Waypoint::KIND_LINE_START); break;
      case WaypointKind::kLineEnd: o->set_kind(Waypoint::KIND_LINE_END); break;
      case WaypointKind::kHullRelative: o->set_kind(Waypoint::KIND_HULL_RELATIVE); break;
    }
    set_vector(o->mutable_position_m(), w.position_m);
    o->set_yaw_rad(w.yaw_rad);
    o->set_speed_mps(w.speed_mps);
  }
  p.set_path_length_m(plan_length_m(v.plan()));
  p.set_duration_s(plan_duration_s(v.plan()));
  return p;
}

// Counts what goes out, on its way to the file.
class CountingSink final : public msg::MessageSink {
 public:
  CountingSink(msg::ProtoWriter& writer, SimulationStats& stats) : writer_(writer), stats_(stats) {}
  void write(std::string_view topic, uint64_t t, const google::protobuf::Message& m) override {
    writer_.write(topic, t, m);
    ++stats_.messages;
    auto it = stats_.messages_by_topic.find(topic);
    if (it == stats_.messages_by_topic.end()) it = stats_.messages_by_topic.emplace(std::string(topic), 0).first;
    ++it->second;
  }

 private:
  msg::ProtoWriter& writer_;
  SimulationStats& stats_;
};

// Copies one side-scan's pings into an XTF file on their way to the .auv, with the sonar's true
// navigation (the XTF decoder's round trip against truth).
class XtfTap final : public msg::MessageSink {
 public:
  XtfTap(msg::MessageSink& next, core::ByteSink& xtf, const Sensor& sonar, const World& world)
      : next_(next),
        xtf_sink_(xtf),
        topic_("/sonar/sss/" + sonar.name()),
        sonar_(sonar),
        frame_(geo::GeodeticPoint{world.origin_latitude_deg, world.origin_longitude_deg, 0.0}) {}
  void set_truth(const VehicleTruth* truth) { truth_ = truth; }
  uint64_t pings() const { return writer_ ? writer_->pings_written() : 0; }

  void write(std::string_view topic, uint64_t t, const google::protobuf::Message& m) override {
    next_.write(topic, t, m);
    if (topic != topic_ || m.GetDescriptor() != SidescanPing::descriptor() || truth_ == nullptr) return;
    const auto& ping = static_cast<const SidescanPing&>(m);
    if (!writer_) writer_ = std::make_unique<decode::XtfWriter>(xtf_sink_, decode::xtf_setup_for(ping, "auv-sim"));
    const geo::Pose3 T_world_sonar = sonar_.sensor_pose(*truth_);
    const geo::GeodeticPoint where = frame_.to_geodetic(T_world_sonar.p_m);
    const auto rpy = geo::roll_pitch_yaw(truth_->T_world_body.q);
    decode::XtfNavigation nav;
    nav.latitude_deg = where.lat_deg;
    nav.longitude_deg = where.lon_deg;
    nav.depth_m = T_world_sonar.p_m.z();
    if (ping.has_altitude_m()) nav.altitude_m = ping.altitude_m();
    nav.roll_rad = rpy.roll_rad;
    nav.pitch_rad = rpy.pitch_rad;
    nav.heading_rad = rpy.yaw_rad;
    nav.speed_mps = truth_->velocity_world_mps().head<2>().norm();
    writer_->write_ping(ping, nav);
  }

 private:
  msg::MessageSink& next_;
  core::ByteSink& xtf_sink_;
  std::string topic_;
  const Sensor& sonar_;
  geo::LocalFrame frame_;
  const VehicleTruth* truth_ = nullptr;
  std::unique_ptr<decode::XtfWriter> writer_;
};

}  // namespace

Simulator::Simulator(const nlohmann::json& scenario, const std::string& file, const ScenarioOverrides& overrides)
    : file_(file) {
  Config c(scenario, file, "");
  name_ = c.string("name", std::filesystem::path(file).stem().string());
  description_ = c.string("description", "");
  seed_ = static_cast<uint64_t>(c.integer("seed", 1, {.min = 0}));
  if (overrides.seed) seed_ = *overrides.seed;
  const std::string start = c.string("start_time", "");
  start_ns_ = kDefaultStartNs;
  if (!start.empty()) {
    try {
      start_ns_ = core::parse_time_ns(start);
    } catch (const std::exception& e) {
      c.fail("start_time", std::string("not a time: ") + e.what());
    }
  }
  if (overrides.start_time_ns) start_ns_ = *overrides.start_time_ns;
  duration_given_ = c.has("duration_s") || overrides.duration_s.has_value();
  duration_s_ = c.number("duration_s", 0.0, {.min = 0.0, .min_exclusive = true});
  if (overrides.duration_s) duration_s_ = *overrides.duration_s;
  max_duration_s_ = c.number("max_duration_s", kDefaultMaxDurationS, {.min = 0.0, .min_exclusive = true});

  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  {
    Config w = c.child("world");
    world_ = std::make_unique<World>(build_world(w, seed_, dir));
  }
  {
    Config v = c.child("vehicle");
    Config m = c.child("mission");
    vehicle_name_ = v.string("name", "auv");
    vehicle_ = std::make_unique<VehicleSimulation>(v, m, *world_);
  }
  if (!duration_given_) duration_s_ = std::min(max_duration_s_, vehicle_->planned_duration_s() * 1.5 + 60.0);

  if (auto t = c.optional_child("truth")) {
    truth_pose_rate_hz_ = t->number("pose_rate_hz", 0.0, {.min = 0.0});
    truth_objects_rate_hz_ = t->number("objects_rate_hz", 1.0, {.min = 0.0, .min_exclusive = true});
    write_seabed_ = t->boolean("seabed", true);
    write_meshes_ = t->boolean("meshes", true);
    t->finish();
  }

  std::vector<std::string> names;
  for (auto& s : c.children("sensors")) {
    std::vector<std::string> types;
    for (const auto& t : sensor_types()) types.push_back(t.type);
    const std::string type = s.choice("type", "", types);
    const SensorType* info = nullptr;
    for (const auto& t : sensor_types()) {
      if (t.type == type) info = &t;
    }
    const std::string name = s.string("name", type);
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      s.fail("name", "\"" + name + "\" is already the name of another sensor (names must be unique)");
    }
    names.push_back(name);
    const double rate = s.number("rate_hz", info->default_rate_hz, {.min = 0.0, .min_exclusive = true});
    geo::SensorMounting mounting;
    if (auto m = s.optional_child("mounting")) mounting = read_mounting(*m);
    SensorBuildContext build{.seed = seed_, .world = world_.get()};
    sensors_.push_back(info->make(s, name, mounting, rate, build));
  }
  c.finish();
  caster_ = make_embree_caster(*world_);
}

Simulator::~Simulator() = default;

SimulationStats Simulator::run(log::McapWriter& mcap, const RunOptions& options) {
  SimulationStats stats;
  msg::ProtoWriter writer(mcap);
  CountingSink counting(writer, stats);
  std::unique_ptr<XtfTap> xtf;
  if (options.xtf) {
    const Sensor* sonar = nullptr;
    std::string sidescans;
    for (const auto& s : sensors_) {
      if (s->topics().empty() || s->topics().front().rfind("/sonar/sss/", 0) != 0) continue;
      sidescans += (sidescans.empty() ? "" : ", ") + s->name();
      if (!sonar && (options.xtf_sensor.empty() || options.xtf_sensor == s->name())) sonar = s.get();
    }
    if (!sonar) {
      throw core::UsageError("--xtf: the scenario has no side-scan" +
                             (options.xtf_sensor.empty() ? std::string() : " named \"" + options.xtf_sensor + "\"") +
                             " (side-scans: " + (sidescans.empty() ? "none" : sidescans) + ")");
    }
    xtf = std::make_unique<XtfTap>(counting, *options.xtf, *sonar, *world_);
  }
  msg::MessageSink& out = xtf ? static_cast<msg::MessageSink&>(*xtf) : counting;

  msg::MissionMetadata mission;
  mission.origin_lat_deg = world_->origin_latitude_deg;
  mission.origin_lon_deg = world_->origin_longitude_deg;
  mission.vehicle = vehicle_name_;
  mission.mission = name_;
  mission.extra["simulator"] = "auv-sim";
  mission.extra["scenario"] = std::filesystem::path(file_).filename().string();
  mission.extra["seed"] = std::to_string(seed_);
  if (!description_.empty()) mission.extra["description"] = description_;
  mcap.write_metadata(msg::kMissionRecord, mission.to_metadata());
  for (const auto& s : sensors_) {
    msg::SensorMounting m;
    m.sensor = s->name();
    m.frame_id = s->name();
    m.x_m = s->mounting().lever_arm_body_m.x();
    m.y_m = s->mounting().lever_arm_body_m.y();
    m.z_m = s->mounting().lever_arm_body_m.z();
    const auto rpy = geo::roll_pitch_yaw(s->mounting().q_body_sensor);
    m.roll_rad = rpy.roll_rad;
    m.pitch_rad = rpy.pitch_rad;
    m.yaw_rad = rpy.yaw_rad;
    mcap.write_metadata(m.record_name(), m.to_metadata());
  }

  // What is fixed: the seabed, the structures, the plan.
  if (write_seabed_ && world_->seabed.rows > 0) out.write("/truth/seabed", start_ns_, seabed_grid(world_->seabed, start_ns_));
  if (write_meshes_) {
    for (const auto& s : world_->structures) out.write("/truth/mesh", start_ns_, truth_mesh(s, start_ns_));
  }
  out.write("/plan/mission", start_ns_, mission_plan(*vehicle_, vehicle_name_, name_, start_ns_));

  const double dt = vehicle_->dt_s();
  std::vector<double> next_sample(sensors_.size(), 0.0);
  double next_objects = 0.0;
  double next_pose = 0.0;
  double sum_xt2 = 0.0;
  uint64_t xt_count = 0;
  const auto total_steps = static_cast<uint64_t>(std::ceil(duration_s_ / dt));
  for (uint64_t step = 0; step <= total_steps; ++step) {
    const double t = vehicle_->time_s();
    const uint64_t stamp = start_ns_ + static_cast<uint64_t>(std::llround(t * 1e9));
    const VehicleTruth truth = vehicle_->truth(start_ns_);
    if (xtf) xtf->set_truth(&truth);
    bool any = false;
    for (std::size_t i = 0; i < sensors_.size(); ++i) {
      if (t + 0.5 * dt < next_sample[i]) continue;
      if (!any) caster_->set_time(t);
      any = true;
      sensors_[i]->sample(SensorContext{truth, *world_, *caster_, out});
      // The next multiple of the period: no drift, no bursts after a slow step.
      next_sample[i] = (std::floor((t + 0.5 * dt) / sensors_[i]->period_s()) + 1.0) * sensors_[i]->period_s();
    }
    if (truth_pose_rate_hz_ > 0 && t + 0.5 * dt >= next_pose) {
      any = true;
      next_pose = (std::floor((t + 0.5 * dt) * truth_pose_rate_hz_) + 1.0) / truth_pose_rate_hz_;
    }
    if (any) out.write("/truth/pose", stamp, truth_pose(truth));
    if (!world_->objects.empty() && t + 0.5 * dt >= next_objects) {
      out.write("/truth/objects", stamp, truth_objects(*world_, t, stamp));
      next_objects = (std::floor((t + 0.5 * dt) * truth_objects_rate_hz_) + 1.0) / truth_objects_rate_hz_;
    }
    const auto err = vehicle_->tracking_error();
    if (err.survey_line) {
      sum_xt2 += err.cross_track_m * err.cross_track_m;
      stats.max_cross_track_m = std::max(stats.max_cross_track_m, std::abs(err.cross_track_m));
      ++xt_count;
    }
    if (step == total_steps) break;
    if (!duration_given_ && vehicle_->mission_complete()) break;
    vehicle_->step();
    ++stats.steps;
    if (options.progress && stats.steps % 2000 == 0) options.progress(vehicle_->time_s(), duration_s_);
  }
  if (xtf) {
    xtf->set_truth(nullptr);
    stats.xtf_pings = xtf->pings();
  }
  stats.simulated_s = vehicle_->time_s();
  stats.mission_complete = vehicle_->mission_complete();
  stats.rms_cross_track_m = xt_count ? std::sqrt(sum_xt2 / static_cast<double>(xt_count)) : 0.0;
  return stats;
}

std::unique_ptr<Simulator> load_scenario(const std::filesystem::path& file, const ScenarioOverrides& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw core::InputError(file.string(), std::nullopt, "cannot open the scenario file");
  std::stringstream text;
  text << in.rdbuf();
  return std::make_unique<Simulator>(parse_scenario_json(text.str(), file.string()), file.string(), overrides);
}

}  // namespace auvkit::sim
