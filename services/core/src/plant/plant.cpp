#include "cdpr/plant/plant.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr {

namespace {

bool geometry_failed(GeometryStatus status) {
  return status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate;
}

// Throws "cell <name>: <what> = <value> <unit>, expected <range>" unless `ok`.
void require(bool ok, const CellModel& cell, const std::string& what, double value,
             const char* unit, const char* expected) {
  if (ok) {
    return;
  }
  std::ostringstream message;
  message << "cell " << cell.name << ": " << what << " = " << value << (unit[0] ? " " : "") << unit
          << ", expected " << expected;
  throw std::invalid_argument(message.str());
}

double sign_of(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// phidot = J_l(phi)^-1 omega for R = exp([phi]x) R_n, series to O(|phi|^3) (phi = O(h)).
Vec3 chart_rate(const Vec3& phi, const Vec3& omega) {
  const Vec3 c = phi.cross(omega);
  return omega - 0.5 * c + (1.0 / 12.0) * phi.cross(c);
}

Pose compose(const Pose& a, const Pose& b) {  // a * b
  Pose out;
  out.position = a.position + a.rotation * b.position;
  out.rotation = a.rotation * b.rotation;
  return out;
}

Pose inverse_compose(const Pose& a, const Pose& b) {  // a^-1 * b
  Pose out;
  out.position = a.rotation.transpose() * (b.position - a.position);
  out.rotation = a.rotation.transpose() * b.rotation;
  return out;
}

// State vector layout.
constexpr int kP = 0;
constexpr int kPhi = 3;
constexpr int kV = 6;
constexpr int kQ = 12;
constexpr int kQd = 20;

}  // namespace

const char* to_string(StepResult result) {
  switch (result) {
    case StepResult::kOk: return "ok";
    case StepResult::kGeometryError: return "inverse geometric model failed";
    case StepResult::kNonFinite: return "state not finite";
  }
  return "unknown";
}

PlantInitialState initial_state(const EquilibriumState& equilibrium, const MassProperties& payload,
                                bool brakes_engaged) {
  PlantInitialState s;
  s.pose = equilibrium.pose;
  s.motor_angles = equilibrium.motor_angles;
  s.payload = payload;
  s.brakes_engaged = brakes_engaged;
  return s;
}

Plant::Plant(const CellModel& cell, const PlantOptions& options)
    : cell_(cell), model_(options.physics_model.value_or(cell.kinematic_model)), options_(options) {
  const double rate = cell_.control.rate;
  require(std::isfinite(rate) && rate > 0.0, cell_, "control.rate", rate, "Hz", "> 0");
  substeps_ = cell_.simulation.substeps;
  require(substeps_ >= 1 && substeps_ <= 10000, cell_, "simulation.substeps", substeps_, "",
          "1 .. 10000");
  period_ = 1.0 / rate;
  h_ = period_ / substeps_;
  require(cell_.platform.mass > 0.0, cell_, "platform.mass", cell_.platform.mass, "kg", "> 0");
  require(cell_.simulation.encoder_resolution >= 0.0, cell_, "simulation.encoder_resolution",
          cell_.simulation.encoder_resolution, "rad", ">= 0");
  require(cell_.simulation.torque_noise_sigma >= 0.0, cell_, "simulation.torque_noise_sigma",
          cell_.simulation.torque_noise_sigma, "N·m", ">= 0");
  require(cell_.simulation.contact_tolerance >= 0.0, cell_, "simulation.contact_tolerance",
          cell_.simulation.contact_tolerance, "m", ">= 0");
  require(cell_.stop.brake_delay >= 0.0, cell_, "stop.brake_delay", cell_.stop.brake_delay, "s",
          ">= 0");
  require(options_.stick_speed >= 0.0, cell_, "plant option stick_speed", options_.stick_speed,
          "rad/s", ">= 0");
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const std::string cable = "cable " + std::to_string(i + 1) + ": ";
    const std::string drive = "drive " + std::to_string(i + 1) + ": ";
    const CableParameters& c = cell_.cables[u];
    const DriveParameters& d = cell_.drives[u];
    require(c.axial_stiffness() > 0.0, cell_, cable + "E S", c.axial_stiffness(), "N", "> 0");
    require(c.dead_length >= 0.0, cell_, cable + "dead_length", c.dead_length, "m", ">= 0");
    require(c.damping >= 0.0, cell_, cable + "damping", c.damping, "N·s/m", ">= 0");
    require(d.length_per_radian() > 0.0, cell_, drive + "winch_radius / gear_ratio",
            d.length_per_radian(), "m/rad", "> 0");
    require(d.inertia > 0.0, cell_, drive + "inertia", d.inertia, "kg·m^2", "> 0");
    require(d.torque_limit > 0.0, cell_, drive + "torque_limit", d.torque_limit, "N·m", "> 0");
    require(d.coulomb_friction >= 0.0, cell_, drive + "coulomb_friction", d.coulomb_friction,
            "N·m", ">= 0");
    require(d.viscous_friction >= 0.0, cell_, drive + "viscous_friction", d.viscous_friction,
            "N·m·s/rad", ">= 0");
    rho_(i) = d.length_per_radian();
    es_(i) = c.axial_stiffness();
    dead_(i) = c.dead_length;
    damping_(i) = c.damping;
    inertia_q_(i) = d.inertia;
    fc_(i) = d.coulomb_friction;
    fv_(i) = d.viscous_friction;
    torque_limit_(i) = d.torque_limit;
  }
  magnet_count_ = static_cast<int>(cell_.magnets.size());
  require(magnet_count_ <= kMaxMagnets, cell_, "magnets (count)", magnet_count_, "",
          "<= 16 (kMaxMagnets)");
  for (std::size_t j = 0; j < cell_.plates.size(); ++j) {
    const Plate& plate = cell_.plates[j];
    const std::string name = "plate " + plate.id + ": ";
    require(plate.mass >= 0.0, cell_, name + "mass", plate.mass, "kg", ">= 0");
    require((plate.size.array() > 0.0).all(), cell_, name + "size (smallest)", plate.size.minCoeff(),
            "m", "> 0");
  }

  brake_delay_substeps_ = static_cast<int>(std::ceil(cell_.stop.brake_delay / h_ - 1e-9));
  contact_depth_ = cell_.simulation.contact_tolerance > 0.0 ? cell_.simulation.contact_tolerance
                                                            : 0.005;
  const double magnets = std::max(1, magnet_count_);
  const double omega = 0.1 / h_;  // [rad/s] contact frequency of the empty platform
  contact_omega_ = omega;
  contact_k_ = options_.contact_stiffness > 0.0
                   ? options_.contact_stiffness
                   : cell_.platform.mass * omega * omega / magnets;
  contact_c_ = options_.contact_damping >= 0.0
                   ? options_.contact_damping
                   : 2.0 * 0.7 * std::sqrt(contact_k_ * magnets * cell_.platform.mass) / magnets;

  stop_k_ = cell_.platform.mass * omega * omega;
  stop_c_ = 2.0 * 0.7 * std::sqrt(stop_k_ * cell_.platform.mass);
  require(options_.home_stop_friction >= 0.0, cell_, "home_stop_friction (option)", options_.home_stop_friction,
          "", ">= 0");
  require(options_.home_stop_radius > 0.0, cell_, "home_stop_radius (option)", options_.home_stop_radius, "m",
          "> 0");

  s_home_ = cdpr::home_unstrained_lengths(cell_, model_);
  geometry_.reset(cell_);
  plates_.resize(cell_.plates.size());
  const EquilibriumStatus status = reset_at_home();
  if (status == EquilibriumStatus::kGeometryError) {
    throw std::invalid_argument("cell " + cell_.name + ": home pose: " + to_string(status));
  }
}

EquilibriumStatus Plant::equilibrium(const Pose& pose, const MassProperties& payload,
                                     const CableVector& tensions, EquilibriumState& out,
                                     const EquilibriumOptions& options) const {
  return cdpr::equilibrium(cell_, model_, pose, combine(cell_.platform, payload), tensions, out,
                           options);
}

EquilibriumStatus Plant::reset_at_home(const MassProperties& payload) {
  CableGeometry geometry;
  geometry.reset(cell_);
  if (geometry_failed(compute_cable_geometry(cell_, model_, cell_.home, geometry))) {
    return EquilibriumStatus::kGeometryError;
  }
  CableVector tensions;
  const EquilibriumStatus tda = minimum_norm_tensions(
      geometry, cell_.home, combine(cell_.platform, payload), cell_.calibration_tensions, tensions);
  EquilibriumState eq;
  const EquilibriumStatus status = equilibrium(cell_.home, payload, tensions, eq);
  if (status == EquilibriumStatus::kGeometryError) {
    return status;
  }
  reset(initial_state(eq, payload, true));
  return tda != EquilibriumStatus::kOk ? tda : status;
}

void Plant::reset(const PlantInitialState& initial) {
  pose_ = initial.pose;
  twist_ = initial.twist;
  q_ = initial.motor_angles;
  qdot_ = initial.motor_speeds;
  payload_ = initial.payload;
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    brake_engaged_[u] = initial.brakes_engaged;
    brake_counter_[u] = initial.brakes_engaged ? brake_delay_substeps_ + 1 : 0;
    broken_[u] = false;
    sensor_was_stuck_[u] = false;
    locked_[u] = initial.brakes_engaged;
    saturated_[u] = false;
    if (initial.brakes_engaged) {
      qdot_(i) = 0.0;
    }
  }
  for (std::size_t j = 0; j < plates_.size(); ++j) {
    plates_[j] = PlateState{};
    plates_[j].pose.position = cell_.plates[j].position;
    plates_[j].absent = j < 32 && ((initial.absent_plates >> j) & 1u) != 0;
  }
  attached_plate_ = -1;
  last_placed_plate_ = -1;
  last_place_pose_ = Pose{};
  const double stroke = cell_.tool_axis.present ? cell_.tool_axis.stroke : 0.0;
  tool_position_ = std::clamp(initial.tool_axis_position, 0.0, stroke);
  tool_target_ = tool_position_;
  push_was_active_ = false;
  push_start_ = 0.0;
  push_ = PushFault{};
  jet_.setZero();
  jet_ramp_ = WaterJetRamp(cell_.water_jet);
  tau_.setZero();
  magnets_hold_ = true;
  magnets_on_ = MagnetFlags{};
  friction_sign_.setZero();
  rng_.seed(cell_.simulation.seed);
  normal_.reset();
  time_ = 0.0;
  cycle_ = 0;
  geometry_.reset(cell_);
  update_body();

  pack_state();
  rotation_n_ = pose_.rotation;
  compute_forces(y_, rotation_n_, time_, geometry_, forces_);
  tension_ = forces_.tension;
  sensor_last_ = tension_;
}

void Plant::pack_state() {
  y_.segment<3>(kP) = pose_.position;
  y_.segment<3>(kPhi).setZero();
  y_.segment<6>(kV) = twist_;
  y_.segment<8>(kQ) = q_;
  y_.segment<8>(kQd) = qdot_;
}

void Plant::update_body() {
  MassProperties body = combine(cell_.platform, payload_);
  if (attached_plate_ >= 0) {
    const Plate& spec = cell_.plates[static_cast<std::size_t>(attached_plate_)];
    const PlateState& plate = plates_[static_cast<std::size_t>(attached_plate_)];
    MassProperties plate_body;
    plate_body.mass = spec.mass;
    const Vec3 com_plate = Vec3(0.0, 0.0, -0.5 * spec.size.z()) + spec.center_of_mass_offset;
    plate_body.center_of_mass = plate.relative.position + plate.relative.rotation * com_plate;
    plate_body.inertia_at_com = plate.relative.rotation * box_inertia(spec.mass, spec.size) *
                                plate.relative.rotation.transpose();
    body = combine(body, plate_body);
  }
  body_ = body;
}

Wrench Plant::push_wrench(double t, const Mat3& rotation) const {
  Wrench w = Wrench::Zero();
  if (!push_.active) {
    return w;
  }
  const double elapsed = t - push_start_;
  if (elapsed < 0.0 || (push_.duration > 0.0 && elapsed >= push_.duration)) {
    return w;
  }
  const double norm = push_.direction.norm();
  if (!(norm > 1e-12)) {
    return w;
  }
  double magnitude = push_.ramp_rate * elapsed;
  if (push_.max_force > 0.0) {
    magnitude = std::min(magnitude, push_.max_force);
  }
  const Vec3 force = (magnitude / norm) * push_.direction;
  w.head<3>() = force;
  w.tail<3>() = (rotation * push_.point_platform).cross(force);
  return w;
}

void Plant::compute_forces(const StateVector& y, const Mat3& rotation_n, double t,
                           CableGeometry& geometry, Forces& f) const {
  Pose pose;
  pose.position = y.segment<3>(kP);
  pose.rotation = rotation_exp(y.segment<3>(kPhi)) * rotation_n;
  const Twist v = y.segment<6>(kV);
  f.status = compute_cable_geometry(cell_, model_, pose, geometry);
  if (geometry_failed(f.status)) {
    return;
  }
  const CableVector ldot = -geometry.W.transpose() * v;  // [m/s]
  f.elastic_energy = 0.0;
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double s = s_home_(i) - rho_(i) * (y(kQ + i) - cell_.home_motor_angles(i));
    const double g = dead_(i) + geometry.length(i);
    f.unstrained(i) = s;
    const bool taut = !broken_[u] && g > s;
    f.slack[u] = !taut;
    if (taut) {
      const double elastic = es_(i) * (g - s) / s;
      f.elastic_energy += 0.5 * elastic * (g - s);
      f.tension(i) = std::max(0.0, elastic + damping_(i) * (ldot(i) + rho_(i) * y(kQd + i)));
    } else {
      f.tension(i) = 0.0;
    }
  }
  f.cable.noalias() = geometry.W * f.tension;

  f.push = push_wrench(t, pose.rotation);
  f.external = jet_ + f.push;
  f.contact = false;
  f.contact_energy = 0.0;
  if (options_.plate_contact && magnet_count_ > 0) {
    for (std::size_t j = 0; j < plates_.size(); ++j) {
      const PlateState& plate = plates_[j];
      if (plate.carried || plate.absent) {
        continue;
      }
      const Vec3 half = 0.5 * cell_.plates[j].size;
      const Vec3 normal = plate.pose.rotation.col(2);
      for (int k = 0; k < magnet_count_; ++k) {
        const Vec3 r = pose.rotation * cell_.magnets[static_cast<std::size_t>(k)].position_platform;
        const Vec3 local = plate.pose.rotation.transpose() * (pose.position + r - plate.pose.position);
        if (std::abs(local.x()) > half.x() || std::abs(local.y()) > half.y() || local.z() >= 0.0 ||
            local.z() < -contact_depth_) {
          continue;
        }
        const double depth = -local.z();                                   // [m]
        const double depth_rate = -normal.dot(v.head<3>() + v.tail<3>().cross(r));  // [m/s]
        const double push = std::max(0.0, contact_k_ * depth + contact_c_ * depth_rate);
        f.contact_energy += 0.5 * contact_k_ * depth * depth;
        if (push > 0.0) {
          const Vec3 force = push * normal;
          f.external.head<3>() += force;
          f.external.tail<3>() += r.cross(force);
          f.contact = true;
        }
      }
    }
  }
  f.stand = false;
  if (options_.plate_contact && attached_plate_ >= 0) {
    add_stand(pose, v, f);
  }
  f.home_stop = false;
  if (options_.home_stops) {
    add_home_stop(pose, v, f);
  }
  compute_platform_dynamics(body_, pose, v, f.dynamics);
}

void Plant::add_stand(const Pose& pose, const Twist& v, Forces& f) const {
  const auto j = static_cast<std::size_t>(attached_plate_);
  const Plate& spec = cell_.plates[j];
  const PlateState& plate = plates_[j];
  // Four corner springs share the platform + plate at the contact frequency, damping ratio 0.7.
  const double mass = body_.mass;
  const double k = mass * contact_omega_ * contact_omega_ / 4.0;      // [N/m] per corner
  const double c = 2.0 * 0.7 * mass * contact_omega_ / 4.0;           // [N·s/m] per corner
  const Vec3 half = 0.5 * spec.size;
  const Mat3 plate_rotation = pose.rotation * plate.relative.rotation;  // F_b
  const Vec3 plate_origin = pose.rotation * plate.relative.position;    // from P, F_b
  for (int corner = 0; corner < 4; ++corner) {
    const Vec3 local((corner & 1) ? half.x() : -half.x(), (corner & 2) ? half.y() : -half.y(), 0.0);
    const Vec3 r = plate_origin + plate_rotation * local;            // from P, F_b
    const Vec3 at = pose.position + r - spec.position;               // from the stand's centre
    const double depth = -at.z();                                    // [m] below the stand
    if (std::abs(at.x()) > half.x() + kStandCapture || std::abs(at.y()) > half.y() + kStandCapture ||
        depth <= 0.0 || depth > spec.size.z()) {
      continue;
    }
    const double depth_rate = -(v(2) + v.tail<3>().cross(r).z());    // [m/s]
    const double push = std::max(0.0, k * depth + c * depth_rate);   // [N] along +z
    f.contact_energy += 0.5 * k * depth * depth;
    if (push > 0.0) {
      const Vec3 force(0.0, 0.0, push);
      f.external.head<3>() += force;
      f.external.tail<3>() += r.cross(force);
      f.stand = true;
    }
  }
}

void Plant::add_home_stop(const Pose& pose, const Twist& v, Forces& f) const {
  const Vec3 e = pose.position - cell_.home.position;  // [m] F_b
  const double depth = -e.z();
  if (!(depth > 0.0) || depth > kHomeStopDepth || e.head<2>().norm() > kHomeStopCapture) {
    return;
  }
  f.contact_energy += 0.5 * stop_k_ * depth * depth;
  const double normal = std::max(0.0, stop_k_ * depth - stop_c_ * v(2));  // [N]
  if (!(normal > 0.0)) {
    return;
  }
  const double r2 = options_.home_stop_radius * options_.home_stop_radius;
  Vec3 force(0.0, 0.0, normal);
  Eigen::Vector2d lateral = -stop_k_ * e.head<2>() - stop_c_ * v.head<2>();
  const double lateral_limit = options_.home_stop_friction * normal;
  if (lateral.norm() > lateral_limit) {
    lateral *= lateral_limit / lateral.norm();
  }
  force.head<2>() = lateral;
  const Vec3 tilt = rotation_log(pose.rotation * cell_.home.rotation.transpose());  // [rad] F_b
  Vec3 moment = -stop_k_ * r2 * tilt - stop_c_ * r2 * v.tail<3>();
  const double moment_limit = lateral_limit * options_.home_stop_radius;
  if (moment.norm() > moment_limit) {
    moment *= moment_limit / moment.norm();
  }
  f.contact_energy += 0.5 * stop_k_ * (e.head<2>().squaredNorm() + r2 * tilt.squaredNorm());
  f.external.head<3>() += force;
  f.external.tail<3>() += moment;
  f.home_stop = true;
}

void Plant::derivative(const StateVector& y, const Forces& f, StateVector& dy) const {
  const Vec3 omega = y.segment<3>(kV + 3);
  dy.segment<3>(kP) = y.segment<3>(kV);
  dy.segment<3>(kPhi) = chart_rate(y.segment<3>(kPhi), omega);
  dy.segment<6>(kV) = platform_acceleration(f.dynamics, f.cable, f.external);
  for (int i = 0; i < kCableCount; ++i) {
    if (locked_[static_cast<std::size_t>(i)]) {
      dy(kQ + i) = 0.0;
      dy(kQd + i) = 0.0;
      continue;
    }
    const double qd = y(kQd + i);
    dy(kQ + i) = qd;
    dy(kQd + i) = (tau_(i) - rho_(i) * f.tension(i) - fv_(i) * qd - fc_(i) * friction_sign_(i)) /
                  inertia_q_(i);
  }
}

void Plant::update_brakes(bool demand) {
  for (std::size_t i = 0; i < brake_engaged_.size(); ++i) {
    if (demand) {
      brake_counter_[i] = std::min(brake_counter_[i] + 1, brake_delay_substeps_ + 1);
      brake_engaged_[i] = brake_counter_[i] > brake_delay_substeps_;
    } else {
      brake_counter_[i] = 0;
      brake_engaged_[i] = false;
    }
  }
}

bool Plant::decide_motor_modes() {
  bool zeroed = false;
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    double& qd = y_(kQd + i);
    friction_sign_(i) = 0.0;
    if (brake_engaged_[u]) {
      locked_[u] = true;
    } else {
      const double net = tau_(i) - rho_(i) * forces_.tension(i);  // [N·m] drive side of friction
      const bool at_rest = std::abs(qd) <= options_.stick_speed;
      locked_[u] = fc_(i) > 0.0 && at_rest && std::abs(net) <= fc_(i);
      if (!locked_[u] && fc_(i) > 0.0) {
        friction_sign_(i) = at_rest ? sign_of(net) : sign_of(qd);
      }
    }
    if (locked_[u] && qd != 0.0) {
      qd = 0.0;
      zeroed = true;
    }
  }
  return zeroed;
}

StepResult Plant::substep_rk4(double t) {
  const StateVector y_start = y_;
  compute_forces(y_, rotation_n_, t, geometry_, forces_);
  if (geometry_failed(forces_.status)) {
    return StepResult::kGeometryError;
  }
  if (decide_motor_modes()) {
    compute_forces(y_, rotation_n_, t, geometry_, forces_);
  }
  derivative(y_, forces_, k1_);

  stage_ = y_ + (0.5 * h_) * k1_;
  compute_forces(stage_, rotation_n_, t + 0.5 * h_, geometry_, forces_);
  if (geometry_failed(forces_.status)) {
    y_ = y_start;
    return StepResult::kGeometryError;
  }
  derivative(stage_, forces_, k2_);

  stage_ = y_ + (0.5 * h_) * k2_;
  compute_forces(stage_, rotation_n_, t + 0.5 * h_, geometry_, forces_);
  if (geometry_failed(forces_.status)) {
    y_ = y_start;
    return StepResult::kGeometryError;
  }
  derivative(stage_, forces_, k3_);

  stage_ = y_ + h_ * k3_;
  compute_forces(stage_, rotation_n_, t + h_, geometry_, forces_);
  if (geometry_failed(forces_.status)) {
    y_ = y_start;
    return StepResult::kGeometryError;
  }
  derivative(stage_, forces_, k4_);

  stage_ = y_ + (h_ / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  if (!stage_.allFinite()) {
    y_ = y_start;
    return StepResult::kNonFinite;
  }
  // A sliding motor whose speed crossed zero has stopped: friction cannot reverse the motion.
  for (int i = 0; i < kCableCount; ++i) {
    if (friction_sign_(i) != 0.0 && stage_(kQd + i) * friction_sign_(i) < 0.0) {
      stage_(kQd + i) = 0.0;
    }
  }
  // Back to the state: new rotation, re-orthonormalised, and a fresh chart.
  Eigen::Quaterniond orientation(Mat3(rotation_exp(stage_.segment<3>(kPhi)) * rotation_n_));
  orientation.normalize();
  pose_.rotation = orientation.toRotationMatrix();
  pose_.position = stage_.segment<3>(kP);
  twist_ = stage_.segment<6>(kV);
  q_ = stage_.segment<8>(kQ);
  qdot_ = stage_.segment<8>(kQd);
  rotation_n_ = pose_.rotation;
  pack_state();
  return StepResult::kOk;
}

double Plant::capacity(std::uint32_t mask) const {
  double sum = 0.0;
  for (int k = 0; k < magnet_count_; ++k) {
    if ((mask >> k) & 1u) {
      sum += cell_.magnets[static_cast<std::size_t>(k)].capacity;
    }
  }
  return sum;
}

std::uint32_t Plant::magnets_over_plate(const PlantIo& io, const PlateState& plate,
                                        const Plate& spec) const {
  std::uint32_t mask = 0;
  const Vec3 half = 0.5 * spec.size;
  const double tolerance = cell_.simulation.contact_tolerance;
  for (int k = 0; k < magnet_count_; ++k) {
    if (!io.magnets[static_cast<std::size_t>(k)]) {
      continue;
    }
    const Vec3 m = pose_.position +
                   pose_.rotation * cell_.magnets[static_cast<std::size_t>(k)].position_platform;
    const Vec3 local = plate.pose.rotation.transpose() * (m - plate.pose.position);
    if (std::abs(local.x()) <= half.x() && std::abs(local.y()) <= half.y() &&
        std::abs(local.z()) <= tolerance) {
      mask |= 1u << k;
    }
  }
  return mask;
}

void Plant::release_plate(PlateEvent event, PlantTruth& truth) {
  PlateState& plate = plates_[static_cast<std::size_t>(attached_plate_)];
  plate.pose = compose(pose_, plate.relative);
  plate.carried = false;
  plate.holding_magnets = 0;
  last_placed_plate_ = attached_plate_;
  last_place_pose_ = plate.pose;
  truth.plate_event = event;
  truth.event_plate = attached_plate_;
  attached_plate_ = -1;
  update_body();
}

void Plant::update_plates(const PlantIo& io, PlantTruth& truth) {
  if (attached_plate_ >= 0) {
    PlateState& plate = plates_[static_cast<std::size_t>(attached_plate_)];
    const double mass = cell_.plates[static_cast<std::size_t>(attached_plate_)].mass;
    std::uint32_t energised = 0;
    for (int k = 0; k < magnet_count_; ++k) {
      if (io.magnets[static_cast<std::size_t>(k)]) {
        energised |= 1u << k;
      }
    }
    const std::uint32_t holding = plate.holding_magnets & energised;
    if (!magnets_hold_) {
      release_plate(PlateEvent::kDropped, truth);
    } else if (holding == 0 || capacity(holding) < mass) {
      release_plate(PlateEvent::kReleased, truth);
    } else {
      plate.pose = compose(pose_, plate.relative);
    }
    return;
  }
  if (!magnets_hold_) {
    return;
  }
  bool any = false;
  for (int k = 0; k < magnet_count_; ++k) {
    any = any || io.magnets[static_cast<std::size_t>(k)];
  }
  if (!any) {
    return;
  }
  for (std::size_t j = 0; j < plates_.size(); ++j) {
    PlateState& plate = plates_[j];
    if (plate.absent) {
      continue;
    }
    const Plate& spec = cell_.plates[j];
    const std::uint32_t mask = magnets_over_plate(io, plate, spec);
    if (mask == 0) {
      continue;
    }
    truth.event_plate = static_cast<int>(j);
    if (capacity(mask) < spec.mass) {
      truth.plate_event = PlateEvent::kTooHeavy;
      continue;
    }
    plate.carried = true;
    plate.holding_magnets = mask;
    plate.relative = inverse_compose(pose_, plate.pose);
    attached_plate_ = static_cast<int>(j);
    truth.plate_event = PlateEvent::kPicked;
    update_body();
    return;
  }
}

void Plant::update_tool_axis(const PlantIo& io) {
  if (!cell_.tool_axis.present) {
    return;
  }
  tool_target_ = std::clamp(io.tool_axis_target, 0.0, cell_.tool_axis.stroke);
  const double speed = cell_.tool_axis.speed_limit;
  if (speed > 0.0) {
    const double max_step = speed * h_;
    tool_position_ += std::clamp(tool_target_ - tool_position_, -max_step, max_step);
  } else {
    tool_position_ = tool_target_;
  }
}

StepResult Plant::step(const PlantInput& input, PlantOutput& output) {
  const Twist twist_start = twist_;
  // Drives: torque per motor for the whole period (zero-order hold).
  const bool demand_brake = input.sto || input.brake || !input.enable;
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double command = input.torque(i);
    if (input.sto && cell_.stop.torque_until_braked && !brake_engaged_[u] && !input.faults.motor_fault[u]) {
      // The drive's stop sequence: its last torque stays on until its brake holds.
    } else if (!input.enable || input.sto || input.faults.motor_fault[u] || !std::isfinite(command)) {
      tau_(i) = 0.0;
      saturated_[u] = false;
    } else {
      tau_(i) = std::clamp(command, -torque_limit_(i), torque_limit_(i));
      saturated_[u] = std::abs(command) > torque_limit_(i);
    }
    if (input.faults.cable_break[u]) {
      broken_[u] = true;
    }
  }
  // Peripherals and faults.
  // A safe torque off also cuts the jet at once (the safety chain de-energises the pump valve):
  // a braked platform must not be pushed while its reaction decays.
  if (input.sto) jet_ramp_.reset();
  jet_ = jet_ramp_.update(cell_.water_jet.present && input.io.water_jet && !input.sto, period_);
  if (input.faults.push.active && !push_was_active_) {
    push_start_ = time_;
  }
  push_was_active_ = input.faults.push.active;
  push_ = input.faults.push;
  magnets_hold_ = !input.faults.plate_drop;
  magnets_on_ = input.io.magnets;
  for (int k = magnet_count_; k < kMaxMagnets; ++k) {
    magnets_on_[static_cast<std::size_t>(k)] = false;
  }

  PlantTruth& truth = output.truth;
  truth.plate_event = PlateEvent::kNone;
  truth.event_plate = -1;
  StepResult result = StepResult::kOk;
  for (int n = 0; n < substeps_; ++n) {
    const double t = time_ + n * h_;
    update_brakes(demand_brake);
    result = substep_rk4(t);
    if (result != StepResult::kOk) {
      break;
    }
    update_plates(input.io, truth);
    update_tool_axis(input.io);
  }
  time_ += period_;
  ++cycle_;
  // Forces at the end of the period (the sampling instant of the sensors).
  compute_forces(y_, rotation_n_, time_, geometry_, forces_);
  tension_ = forces_.tension;
  fill_output(input, twist_start, output);
  return result;
}

void Plant::fill_output(const PlantInput& input, const Twist& twist_start, PlantOutput& out) {
  out.cycle = cycle_;
  out.time = time_;
  const double resolution = cell_.simulation.encoder_resolution;
  const double torque_sigma = cell_.simulation.torque_noise_sigma;
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    out.q(i) = resolution > 0.0 ? resolution * std::round(q_(i) / resolution) : q_(i);
    out.qdot(i) = qdot_(i);
    out.measured_torque(i) = tau_(i) + torque_sigma * normal_(rng_);
    out.brake_engaged[u] = brake_engaged_[u];
    out.torque_saturated[u] = saturated_[u];
    out.drive_fault[u] = input.faults.motor_fault[u];
  }
  out.sto = input.sto;

  if (cell_.force_sensors.present) {
    CableVector& reading = out.sensor_tension.emplace();
    const double range = cell_.force_sensors.range;
    for (int i = 0; i < kCableCount; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const double fault_sigma = input.faults.sensor_noise_sigma(i);
      const double sigma = fault_sigma > 0.0 ? fault_sigma : cell_.force_sensors.noise_sigma;
      const double raw = tension_(i) + sigma * normal_(rng_);
      out.sensor_over_range[u] = range > 0.0 && raw > range;
      const double clipped = range > 0.0 ? std::clamp(raw, 0.0, range) : std::max(0.0, raw);
      if (input.faults.stuck_sensor[u]) {
        reading(i) = sensor_last_(i);  // the reading before the sensor got stuck, held
      } else {
        reading(i) = clipped;
        sensor_last_(i) = clipped;
      }
      sensor_was_stuck_[u] = input.faults.stuck_sensor[u];
    }
  } else {
    out.sensor_tension.reset();
  }

  PlantTruth& t = out.truth;
  t.pose = pose_;
  t.twist = twist_;
  t.acceleration = (twist_ - twist_start) / period_;
  t.tension = tension_;
  t.slack = forces_.slack;
  t.broken = broken_;
  t.length = geometry_.length;
  t.unstrained_length = forces_.unstrained;
  t.motor_angle = q_;
  t.motor_torque = tau_;
  t.geometry = forces_.status;
  t.body = body_;
  t.payload_mass = body_.mass - cell_.platform.mass;
  t.attached_plate = attached_plate_;
  t.last_placed_plate = last_placed_plate_;
  t.last_place_pose = last_place_pose_;
  t.plate_contact = forces_.contact;
  t.home_stop_contact = forces_.home_stop;
  t.external = forces_.external;
  t.push = forces_.push;
  t.magnets = magnets_on_;
  t.water_jet = cell_.water_jet.present && input.io.water_jet && !input.sto;  // an STO cuts the jet
  t.tool_axis_position = tool_position_;
  t.tool_axis_moving = cell_.tool_axis.present && std::abs(tool_target_ - tool_position_) > 1e-12;
}

PlantEnergy Plant::energy() const {
  CableGeometry geometry = geometry_;
  Forces forces = forces_;
  compute_forces(y_, rotation_n_, time_, geometry, forces);
  PlantEnergy e;
  e.platform_kinetic = kinetic_energy(forces.dynamics, twist_);
  e.motor_kinetic = 0.5 * qdot_.dot(inertia_q_.cwiseProduct(qdot_));
  e.gravity = gravity_potential_energy(forces.dynamics, pose_);
  e.elastic = forces.elastic_energy;
  e.contact = forces.contact_energy;
  return e;
}

}  // namespace cdpr
