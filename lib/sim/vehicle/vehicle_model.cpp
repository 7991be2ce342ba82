#include "sim/vehicle/vehicle_model.h"

#include <algorithm>
#include <cmath>

namespace auvkit::sim {

Matrix6d HydroParams::rigid_body_mass() const {
  Matrix6d M = Matrix6d::Zero();
  const Eigen::Matrix3d S = skew(r_g_m);
  M.topLeftCorner<3, 3>() = mass_kg * Eigen::Matrix3d::Identity();
  M.topRightCorner<3, 3>() = -mass_kg * S;
  M.bottomLeftCorner<3, 3>() = mass_kg * S;
  M.bottomRightCorner<3, 3>() = Eigen::Matrix3d(inertia_kgm2.asDiagonal()) - mass_kg * S * S;
  return M;
}

Matrix6d HydroParams::mass_matrix() const {
  Matrix6d M = rigid_body_mass();
  M.diagonal() += added_mass;
  return M;
}

double Thruster::clamp(double f_n) const { return std::clamp(f_n, -max_reverse_n, max_forward_n); }

VehicleModel girona500_preset() {
  VehicleModel m;
  m.preset = "girona500";
  auto thruster = [](const char* name, Eigen::Vector3d p, Eigen::Vector3d d) {
    Thruster t;
    t.name = name;
    t.position_m = p;
    t.direction = d;
    return t;
  };
  m.thrusters = {
      thruster("surge_port", {-0.5, -0.4, 0.0}, Eigen::Vector3d::UnitX()),
      thruster("surge_starboard", {-0.5, 0.4, 0.0}, Eigen::Vector3d::UnitX()),
      thruster("heave_bow", {0.55, 0.0, 0.0}, Eigen::Vector3d::UnitZ()),
      thruster("heave_stern", {-0.55, 0.0, 0.0}, Eigen::Vector3d::UnitZ()),
      thruster("sway", {0.0, 0.0, 0.0}, Eigen::Vector3d::UnitY()),
  };
  return m;
}

std::vector<std::string> vehicle_presets() { return {"girona500"}; }

namespace {

Vector6d read_vector6(Config& c, const std::string& key, const Vector6d& fallback) {
  std::vector<double> d(fallback.data(), fallback.data() + 6);
  d = c.numbers(key, d);
  if (d.size() != 6) c.fail(key, "must be an array of 6 numbers [surge, sway, heave, roll, pitch, yaw]");
  Vector6d v;
  for (int i = 0; i < 6; ++i) {
    if (d[i] < 0.0) c.fail(key, "must be >= 0 (magnitudes), got " + std::to_string(d[i]) + " at index " + std::to_string(i));
    v[i] = d[i];
  }
  return v;
}

Eigen::Vector3d read_positive3(Config& c, const std::string& key, const Eigen::Vector3d& fallback) {
  Eigen::Vector3d v = c.vector3(key, fallback);
  if ((v.array() <= 0.0).any()) c.fail(key, "every element must be > 0");
  return v;
}

}  // namespace

VehicleModel read_vehicle_model(Config& c) {
  std::string preset = c.choice("preset", "girona500", vehicle_presets());
  VehicleModel m = girona500_preset();
  m.preset = preset;
  HydroParams& h = m.hydro;
  m.rate_hz = c.number("rate_hz", m.rate_hz, {.min = 50.0, .max = 2000.0});
  h.mass_kg = c.number("mass_kg", h.mass_kg, {.min = 0.0, .min_exclusive = true});
  h.inertia_kgm2 = read_positive3(c, "inertia_kgm2", h.inertia_kgm2);
  h.r_g_m = c.vector3("cg_m", h.r_g_m);
  h.r_b_m = c.vector3("cb_m", h.r_b_m);
  h.added_mass = read_vector6(c, "added_mass", h.added_mass);
  h.damping_linear = read_vector6(c, "damping_linear", h.damping_linear);
  h.damping_quadratic = read_vector6(c, "damping_quadratic", h.damping_quadratic);
  h.net_buoyancy_n = c.number("net_buoyancy_n", h.net_buoyancy_n);
  h.height_m = c.number("height_m", h.height_m, {.min = 0.0, .min_exclusive = true});
  if (c.has("thrusters")) {
    std::vector<Config> list = c.children("thrusters");
    if (list.empty()) c.fail("thrusters", "must list at least one thruster");
    m.thrusters.clear();
    for (std::size_t i = 0; i < list.size(); ++i) {
      Config& t = list[i];
      Thruster th;
      th.name = t.string("name", "thruster" + std::to_string(i));
      th.position_m = t.vector3("position_m", th.position_m);
      Eigen::Vector3d d = t.vector3("direction", th.direction);
      if (d.norm() < 1e-9) t.fail("direction", "must not be zero");
      th.direction = d.normalized();
      th.max_forward_n = t.number("max_forward_n", th.max_forward_n, {.min = 0.0, .min_exclusive = true});
      th.max_reverse_n = t.number("max_reverse_n", th.max_reverse_n, {.min = 0.0});
      th.time_constant_s = t.number("time_constant_s", th.time_constant_s, {.min = 0.0});
      t.finish();
      m.thrusters.push_back(th);
    }
  }
  return m;
}

Vector6d coriolis_times(const Matrix6d& M, const Vector6d& nu) {
  const Eigen::Vector3d v1 = nu.head<3>();
  const Eigen::Vector3d v2 = nu.tail<3>();
  const Eigen::Vector3d a1 = M.topLeftCorner<3, 3>() * v1 + M.topRightCorner<3, 3>() * v2;
  const Eigen::Vector3d a2 = M.bottomLeftCorner<3, 3>() * v1 + M.bottomRightCorner<3, 3>() * v2;
  // C nu = [ -S(a1) v2 ; -S(a1) v1 - S(a2) v2 ]
  Vector6d out;
  out.head<3>() = -a1.cross(v2);
  out.tail<3>() = -a1.cross(v1) - a2.cross(v2);
  return out;
}

Vector6d restoring(const HydroParams& h, double z_m, const Eigen::Quaterniond& q) {
  const double W = h.weight_n();
  const double submerged = std::clamp((z_m + 0.5 * h.height_m) / h.height_m, 0.0, 1.0);
  const double B = h.buoyancy_n() * submerged;
  const Eigen::Matrix3d Rt = q.toRotationMatrix().transpose();
  const Eigen::Vector3d f_g = Rt * Eigen::Vector3d(0.0, 0.0, W);
  const Eigen::Vector3d f_b = Rt * Eigen::Vector3d(0.0, 0.0, -B);
  Vector6d g;
  g.head<3>() = -(f_g + f_b);
  g.tail<3>() = -(h.r_g_m.cross(f_g) + h.r_b_m.cross(f_b));
  return g;
}

Plant::Plant(const HydroParams& hydro) { set_hydro(hydro); }

void Plant::set_hydro(const HydroParams& hydro) {
  hydro_ = hydro;
  M_rb_ = hydro.rigid_body_mass();
  M_a_ = Matrix6d(hydro.added_mass.asDiagonal());
  M_inv_ = (M_rb_ + M_a_).inverse();
}

PlantDerivative Plant::derivative(const PlantState& x, const Vector6d& tau, const Eigen::Vector3d& current_world) const {
  const Eigen::Matrix3d R = x.q.toRotationMatrix();
  const Eigen::Vector3d v_c_body = R.transpose() * current_world;
  const Eigen::Vector3d omega = x.nu.tail<3>();
  Vector6d nu_r = x.nu;
  nu_r.head<3>() -= v_c_body;
  Vector6d nu_c_dot = Vector6d::Zero();
  nu_c_dot.head<3>() = -omega.cross(v_c_body);

  Vector6d damping = hydro_.damping_linear.cwiseProduct(nu_r) +
                     hydro_.damping_quadratic.cwiseProduct(nu_r.cwiseAbs()).cwiseProduct(nu_r);
  Vector6d rhs = tau - coriolis_times(M_rb_, x.nu) - coriolis_times(M_a_, nu_r) - damping -
                 restoring(hydro_, x.p_m.z(), x.q) + M_a_ * nu_c_dot;
  PlantDerivative d;
  d.nu_dot = M_inv_ * rhs;
  d.p_dot = R * x.nu.head<3>();
  // q' = 1/2 q (x) (0, omega)
  const Eigen::Quaterniond w(0.0, omega.x(), omega.y(), omega.z());
  const Eigen::Quaterniond qd = x.q * w;
  d.q_dot = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
  return d;
}

namespace {
PlantState advance(const PlantState& x, const PlantDerivative& d, double h) {
  PlantState y;
  y.p_m = x.p_m + h * d.p_dot;
  y.q = Eigen::Quaterniond(x.q.w() + h * d.q_dot[0], x.q.x() + h * d.q_dot[1], x.q.y() + h * d.q_dot[2],
                           x.q.z() + h * d.q_dot[3]);
  y.nu = x.nu + h * d.nu_dot;
  return y;
}
}  // namespace

void Plant::step(PlantState& x, const Vector6d& tau, const Eigen::Vector3d& current, double dt) const {
  const PlantDerivative k1 = derivative(x, tau, current);
  const PlantDerivative k2 = derivative(advance(x, k1, 0.5 * dt), tau, current);
  const PlantDerivative k3 = derivative(advance(x, k2, 0.5 * dt), tau, current);
  const PlantDerivative k4 = derivative(advance(x, k3, dt), tau, current);
  PlantDerivative sum;
  sum.p_dot = k1.p_dot + 2.0 * k2.p_dot + 2.0 * k3.p_dot + k4.p_dot;
  sum.q_dot = k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot;
  sum.nu_dot = k1.nu_dot + 2.0 * k2.nu_dot + 2.0 * k3.nu_dot + k4.nu_dot;
  x = advance(x, sum, dt / 6.0);
  x.q.normalize();
}

double Plant::energy_j(const PlantState& x) const {
  const double kinetic = 0.5 * x.nu.dot((M_rb_ + M_a_) * x.nu);
  const Eigen::Matrix3d R = x.q.toRotationMatrix();
  const double z_g = x.p_m.z() + (R * hydro_.r_g_m).z();
  const double z_b = x.p_m.z() + (R * hydro_.r_b_m).z();
  return kinetic + hydro_.buoyancy_n() * z_b - hydro_.weight_n() * z_g;
}

ThrustAllocator::ThrustAllocator(std::vector<Thruster> thrusters, const Vector6d& dof_priorities)
    : thrusters_(std::move(thrusters)) {
  const int n = static_cast<int>(thrusters_.size());
  B_.resize(6, n);
  Vector6d capacity = Vector6d::Zero();
  for (int i = 0; i < n; ++i) {
    const Thruster& t = thrusters_[static_cast<std::size_t>(i)];
    B_.col(i).head<3>() = t.direction;
    B_.col(i).tail<3>() = t.position_m.cross(t.direction);
    capacity += B_.col(i).cwiseAbs() * t.max_forward_n;
  }
  for (int d = 0; d < 6; ++d) weights_[d] = dof_priorities[d] / std::pow(std::max(capacity[d], 1.0), 2);
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
  P_all_ = solve(all);
}

bool ThrustAllocator::actuated(int dof) const { return B_.row(dof).norm() > 1e-9; }

Eigen::MatrixXd ThrustAllocator::solve(const std::vector<int>& free) const {
  const int k = static_cast<int>(free.size());
  Eigen::MatrixXd Bf(6, k);
  for (int j = 0; j < k; ++j) Bf.col(j) = B_.col(free[static_cast<std::size_t>(j)]);
  const Eigen::MatrixXd BtW = Bf.transpose() * weights_.asDiagonal();
  // eps keeps the normal matrix invertible when the free thrusters cannot act on some weighted DOF.
  Eigen::MatrixXd N = BtW * Bf;
  N.diagonal().array() += 1e-12 * N.diagonal().maxCoeff() + 1e-300;
  return N.ldlt().solve(BtW);
}

Eigen::VectorXd ThrustAllocator::allocate(const Vector6d& tau) const {
  const int n = static_cast<int>(thrusters_.size());
  Eigen::VectorXd f = P_all_ * tau;
  std::vector<bool> fixed(static_cast<std::size_t>(n), false);
  for (int round = 0; round < n; ++round) {
    // The free thruster furthest beyond its limit, relative to the limit.
    int worst = -1;
    double worst_excess = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (fixed[ui]) continue;
      const Thruster& t = thrusters_[ui];
      const double limit = f[i] >= 0.0 ? t.max_forward_n : t.max_reverse_n;
      const double excess = (std::abs(f[i]) - limit) / std::max(limit, 1e-9);
      if (excess > worst_excess) {
        worst_excess = excess;
        worst = i;
      }
    }
    if (worst < 0) break;
    f[worst] = thrusters_[static_cast<std::size_t>(worst)].clamp(f[worst]);
    fixed[static_cast<std::size_t>(worst)] = true;
    std::vector<int> free;
    Vector6d rest = tau;
    for (int i = 0; i < n; ++i) {
      if (fixed[static_cast<std::size_t>(i)]) rest -= B_.col(i) * f[i];
      else free.push_back(i);
    }
    if (free.empty()) break;
    const Eigen::VectorXd ff = solve(free) * rest;
    for (std::size_t j = 0; j < free.size(); ++j) f[free[j]] = ff[static_cast<Eigen::Index>(j)];
  }
  for (int i = 0; i < n; ++i) f[i] = thrusters_[static_cast<std::size_t>(i)].clamp(f[i]);
  return f;
}

ThrusterBank::ThrusterBank(const std::vector<Thruster>& thrusters)
    : time_constant_s_(static_cast<Eigen::Index>(thrusters.size())),
      thrust_n_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(thrusters.size()))) {
  for (std::size_t i = 0; i < thrusters.size(); ++i) time_constant_s_[static_cast<Eigen::Index>(i)] = thrusters[i].time_constant_s;
}

void ThrusterBank::update(const Eigen::VectorXd& command_n, double dt_s) {
  for (Eigen::Index i = 0; i < thrust_n_.size(); ++i) {
    const double T = time_constant_s_[i];
    const double alpha = T > 0.0 ? 1.0 - std::exp(-dt_s / T) : 1.0;
    thrust_n_[i] += alpha * (command_n[i] - thrust_n_[i]);
  }
}

}  // namespace auvkit::sim
