#include "cdpr/estimation_service/estimation_service.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "cdpr/estimation/forward_kinematics.hpp"
#include "cdpr/estimation/payload_estimator.hpp"
#include "cdpr/estimation/state_variable_filter.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/service_host.hpp"

namespace cdpr::estimation_service {

namespace dds = runtime::dds;

namespace {

constexpr dds::WaitSet::Token kStateToken = 1;
constexpr dds::WaitSet::Token kStopToken = 2;
constexpr std::uint64_t kStaleCycles = 5;        // docs/design/architecture.md "Topics and QoS": 5 drive cycles
constexpr std::int32_t kHistoryDepth = 64;       // DriveState / CableTension samples kept between takes
constexpr std::size_t kBatch = 16;               // samples per take
constexpr std::size_t kTensionRing = 32;         // CableTension samples remembered by cycle

KinematicModel parse_model(const std::string& text) {
  if (text == "points" || text == "I") return KinematicModel::kPoints;
  if (text == "pulleys" || text == "II") return KinematicModel::kPulleys;
  throw std::invalid_argument("--model: '" + text + "', expected points or pulleys");
}

PayloadSource parse_source(const std::string& text) {
  if (text == "sensors") return PayloadSource::kSensors;
  if (text == "torques") return PayloadSource::kTorques;
  if (text == "raw-torques") return PayloadSource::kRawTorques;
  throw std::invalid_argument("--source: '" + text + "', expected sensors, torques or raw-torques");
}

Pose pose_of(const cdpr_PlatformSetpoint& s) {
  Pose pose;
  pose.position = Vec3(s.position[0], s.position[1], s.position[2]);
  const Eigen::Quaterniond q(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]);
  pose.rotation = q.normalized().toRotationMatrix();
  return pose;
}

// Why the published payload estimate is not valid beyond what PayloadEstimator checks.
enum class InputIssue {
  kNone,
  kSensorFault,        // a force sensor reports SENSOR_FAULT
  kSensorOutOfRange,   // a force sensor reports SENSOR_OUT_OF_RANGE (value clamped)
  kSensorAbsent,       // a force sensor reports SENSOR_ABSENT
  kTensionsStale,      // no CableTension within 5 cycles of the DriveState
  kDriveFault,         // a drive reports a fault (torque sources)
  kDrivesNotHolding,   // STO, disabled or braked drives: the torques do not carry the load
  kNoPose,             // forward kinematics invalid and no fresh PlatformSetpoint
};

const char* issue_text(InputIssue issue) {
  switch (issue) {
    case InputIssue::kNone: return "none";
    case InputIssue::kSensorFault: return "force sensor fault";
    case InputIssue::kSensorOutOfRange: return "force sensor out of range";
    case InputIssue::kSensorAbsent: return "force sensor absent";
    case InputIssue::kTensionsStale: return "no fresh CableTension (force sensors)";
    case InputIssue::kDriveFault: return "drive fault";
    case InputIssue::kDrivesNotHolding: return "drives not holding the load (STO, disabled or braked)";
    case InputIssue::kNoPose: return "no pose (forward kinematics invalid, no fresh PlatformSetpoint)";
  }
  return "unknown";
}

enum class PoseChoice { kNone, kForwardKinematics, kSetpoint };

const char* choice_text(PoseChoice choice) {
  switch (choice) {
    case PoseChoice::kNone: return "none";
    case PoseChoice::kForwardKinematics: return "forward kinematics";
    case PoseChoice::kSetpoint: return "PlatformSetpoint";
  }
  return "unknown";
}

cdpr_PoseFailure failure_of(ForwardKinematicsStatus status) {
  switch (status) {
    case ForwardKinematicsStatus::kConverged:
    case ForwardKinematicsStatus::kConvergedSlackExcluded: return cdpr_POSE_FAILURE_NONE;
    case ForwardKinematicsStatus::kNoConvergence: return cdpr_POSE_FAILURE_NOT_CONVERGED;
    case ForwardKinematicsStatus::kSingular: return cdpr_POSE_FAILURE_SINGULAR;
    case ForwardKinematicsStatus::kTooFewCables:
    case ForwardKinematicsStatus::kGeometryFailure: return cdpr_POSE_FAILURE_NO_INPUT;
  }
  return cdpr_POSE_FAILURE_NO_INPUT;
}

// The cell with the motor friction removed: a torque estimator on it gives the raw (N/r_w) tau.
constexpr double kMaxResidualWithoutSensors = 5e-3;  // [m] PoseEstimate validity, cells without force sensors

CellModel without_friction(CellModel cell) {
  for (DriveParameters& d : cell.drives) {
    d.coulomb_friction = 0.0;
    d.viscous_friction = 0.0;
  }
  return cell;
}

// Keeps the twist of larger linear norm (the validity check looks at the linear part).
const Twist& larger(const Twist& a, const Twist& b) { return a.head<3>().norm() >= b.head<3>().norm() ? a : b; }

}  // namespace

const char* to_string(PayloadSource source) {
  switch (source) {
    case PayloadSource::kSensors: return "sensors";
    case PayloadSource::kTorques: return "torques";
    case PayloadSource::kRawTorques: return "raw-torques";
  }
  return "unknown";
}

void add_estimation_options(CLI::App& app, EstimationServiceOptions& options) {
  runtime::add_service_options(app, options.service);
  app.add_option("--model", options.model, "payload model: points (I) or pulleys (II) (default: the cell's)");
  app.add_option("--source", options.source,
                 "payload tensions: sensors, torques (minus friction and inertia) or raw-torques (default: the cell's)");
  app.add_option("--calibration", options.calibration_file, "calibration file (pre-tensions, home motor angles, friction)");
}

void validate_overrides(const EstimationServiceOptions& options) {
  if (options.model) (void)parse_model(*options.model);
  if (options.source) (void)parse_source(*options.source);
  if (!(options.max_pose_residual > 0.0)) {
    throw std::invalid_argument("max_pose_residual: " + std::to_string(options.max_pose_residual) + " m, expected > 0");
  }
  if (!(options.pose_motion_filter_cutoff > 0.0)) {
    throw std::invalid_argument("pose_motion_filter_cutoff: " + std::to_string(options.pose_motion_filter_cutoff) +
                                " Hz, expected > 0");
  }
  if (!(options.dynamics_filter_cutoff > 0.0)) {
    throw std::invalid_argument("dynamics_filter_cutoff: " + std::to_string(options.dynamics_filter_cutoff) +
                                " Hz, expected > 0");
  }
}

KinematicModel payload_model(const EstimationServiceOptions& options, const CellModel& cell) {
  return options.model ? parse_model(*options.model) : cell.estimation.model;
}

PayloadSource payload_source(const EstimationServiceOptions& options, const CellModel& cell) {
  if (!options.source) {
    return cell.estimation.source == TensionSource::kForceSensors && cell.force_sensors.present ? PayloadSource::kSensors
                                                                                                : PayloadSource::kTorques;
  }
  const PayloadSource source = parse_source(*options.source);
  if (source == PayloadSource::kSensors && !cell.force_sensors.present) {
    throw std::invalid_argument("--source: 'sensors', but cell " + cell.name + " has no force sensors");
  }
  return source;
}

struct EstimationService::Impl {
  explicit Impl(EstimationServiceOptions opts);
  int run();
  void drain_side_topics();
  void on_state(const cdpr_DriveState& state);
  [[nodiscard]] const cdpr_CableTension* tension_for(std::uint64_t cycle) const;
  void report(InputIssue issue, int cable, PayloadValidity validity, std::uint64_t cycle);

  EstimationServiceOptions options;
  CellModel cell;
  CellModel raw_cell;  // cell without friction (raw-torque source); must outlive `payload`
  KinematicModel model;
  PayloadSource source;
  ForwardKinematics fk;
  PayloadEstimator payload;
  StateVariableFilter pose_motion_filter;  // velocity / acceleration of the FK position
  runtime::ServiceHost host;
  dds::Reader<cdpr_DriveState> state_reader;
  dds::Reader<cdpr_CableTension> tension_reader;
  dds::Reader<cdpr_PlatformSetpoint> setpoint_reader;
  dds::Writer<cdpr_PayloadEstimate> payload_writer;
  dds::Writer<cdpr_PoseEstimate> pose_writer;
  dds::WaitSet waitset;
  std::chrono::nanoseconds period;
  double period_s;
  double dynamics_gain;  // exponential smoothing gain of the measured twist / acceleration

  // Work data (sized once).
  CableVector home_lengths = CableVector::Zero();  // [m] IGM of the FK model at the home pose
  CableVector length_per_rad = CableVector::Zero();  // [m/rad] r_w / N
  CableGeometry geometry;  // at the pose used for the payload (measured twist)
  std::array<cdpr_DriveState, kBatch> state_batch{};
  std::array<cdpr_CableTension, kBatch> tension_batch{};
  std::array<cdpr_CableTension, kTensionRing> tension_ring{};
  std::array<bool, kTensionRing> tension_ring_set{};
  cdpr_PlatformSetpoint setpoint{};
  bool have_setpoint = false;
  ForwardKinematicsInput fk_in;
  ForwardKinematicsOutput fk_out;
  bool fk_has_solution = false;  // warm start available
  PayloadInput payload_in;
  PayloadOutput payload_out;
  Twist twist_filtered = Twist::Zero();        // [m/s, rad/s]
  Twist acceleration_filtered = Twist::Zero(); // [m/s^2, rad/s^2]
  bool have_twist = false;
  std::optional<std::uint64_t> previous_cycle;  // of the last DriveState processed
  StateVariableFilterOutput pose_motion;       // of the FK position: [m], [m/s], [m/s^2]
  Twist pose_twist = Twist::Zero();            // [m/s, rad/s] vertical velocity of the FK pose, rest 0
  Twist pose_acceleration = Twist::Zero();     // [m/s^2, rad/s^2] vertical acceleration of the FK pose, rest 0
  bool had_issue = true;  // restart the tension filter when the inputs come back
  bool had_tensions = false;  // usable force-sensor tensions seen (the elastic correction applied)
  cdpr_PayloadEstimate payload_msg{};
  cdpr_PoseEstimate pose_msg{};

  // Logged once per change.
  InputIssue last_issue = InputIssue::kNone;
  int last_cable = -2;
  PayloadValidity last_validity = PayloadValidity::kValid;
  bool reported = false;
  PoseChoice last_choice = PoseChoice::kForwardKinematics;
  bool pose_reported = false;
  cdpr_PoseFailure last_failure = cdpr_POSE_FAILURE_NONE;
};

namespace {

PayloadEstimatorOptions estimator_options(const CellModel& cell, KinematicModel model, PayloadSource source) {
  PayloadEstimatorOptions o = PayloadEstimatorOptions::from_cell(cell);
  o.model = model;
  o.tensions.source = source == PayloadSource::kSensors ? TensionSource::kForceSensors : TensionSource::kMotorTorques;
  o.tensions.inertia_compensation = source == PayloadSource::kTorques;
  return o;
}

dds::Qos deep(dds::Qos qos) {
  qos.keep_last(kHistoryDepth);
  return qos;
}

}  // namespace

EstimationService::Impl::Impl(EstimationServiceOptions opts)
    : options(std::move(opts)),
      cell([&] {
        validate_overrides(options);
        CellModel c = runtime::load_cell(options.service.cell_file);
        if (!options.calibration_file.empty()) runtime::load_calibration(options.calibration_file, c);
        return c;
      }()),
      raw_cell(without_friction(cell)),
      model(payload_model(options, cell)),
      source(payload_source(options, cell)),
      fk(cell),
      payload(source == PayloadSource::kRawTorques ? raw_cell : cell, estimator_options(cell, model, source)),
      pose_motion_filter(StateVariableFilterOptions{.cutoff = options.pose_motion_filter_cutoff,
                                                    .damping = 0.7,
                                                    .period = 1.0 / cell.control.rate}),
      host(runtime::ServiceHostSettings{.name = "estimation", .options = options.service, .cell_name = cell.name,
                                        .rate_hz = cell.control.rate}),
      state_reader(host.subscriber(), deep(dds::qos_for(dds::TopicTraits<cdpr_DriveState>::kind, cell.control.rate))),
      tension_reader(host.subscriber(),
                     deep(dds::qos_for(dds::TopicTraits<cdpr_CableTension>::kind, cell.control.rate))),
      setpoint_reader(host.make_reader<cdpr_PlatformSetpoint>()),
      payload_writer(host.make_writer<cdpr_PayloadEstimate>()),
      pose_writer(host.make_writer<cdpr_PoseEstimate>()),
      waitset(host.participant()),
      period(std::chrono::nanoseconds(std::llround(1e9 / cell.control.rate))),
      period_s(1.0 / cell.control.rate),
      dynamics_gain(1.0 - std::exp(-2.0 * std::numbers::pi * options.dynamics_filter_cutoff / cell.control.rate)) {
  waitset.attach(state_reader, kStateToken);
  waitset.attach(host.stop_guard(), kStopToken);
  geometry.reset(cell);
  {
    CableGeometry home;
    home.reset(cell);
    const GeometryStatus status = compute_cable_geometry(cell, fk.options().model, cell.home, home);
    if (status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate) {
      throw std::invalid_argument("cell " + cell.name + ": the inverse geometric model fails at the home pose");
    }
    home_lengths = home.length;
  }
  length_per_rad = length_per_radian(cell);
  payload_msg.model = model == KinematicModel::kPoints ? cdpr_PAYLOAD_MODEL_POINTS : cdpr_PAYLOAD_MODEL_PULLEYS;
  payload_msg.source = source == PayloadSource::kSensors   ? cdpr_TENSION_SOURCE_SENSORS
                       : source == PayloadSource::kTorques ? cdpr_TENSION_SOURCE_TORQUES
                                                           : cdpr_TENSION_SOURCE_RAW_TORQUES;
  spdlog::info("estimation: cell {} at {} Hz, payload model {} ({}), tensions from {}, forward kinematics IGM {}{}",
               cell.name, cell.control.rate, model == KinematicModel::kPoints ? "I" : "II",
               model == KinematicModel::kPoints ? "points" : "pulleys", to_string(source),
               fk.options().model == KinematicModel::kPulleys ? "II" : "I",
               cell.force_sensors.present ? " with elastic correction from the force sensors" : "");
}

void EstimationService::Impl::drain_side_topics() {
  for (;;) {
    const dds::TakeResult result = tension_reader.take_all(tension_batch);
    for (std::size_t i = 0; i < result.count; ++i) {
      const std::size_t slot = tension_batch[i].cycle % kTensionRing;
      tension_ring[slot] = tension_batch[i];
      tension_ring_set[slot] = true;
    }
    if (result.count < tension_batch.size()) break;
  }
  cdpr_PlatformSetpoint s{};
  if (setpoint_reader.take_latest(s).count > 0) {
    setpoint = s;
    have_setpoint = true;
  }
}

const cdpr_CableTension* EstimationService::Impl::tension_for(std::uint64_t cycle) const {
  // The sample of this cycle, else the newest one not older than the deadline.
  const cdpr_CableTension* best = nullptr;
  for (std::size_t k = 0; k < kTensionRing; ++k) {
    if (!tension_ring_set[k]) continue;
    const cdpr_CableTension& t = tension_ring[k];
    if (t.cycle > cycle || cycle - t.cycle > kStaleCycles) continue;
    if (best == nullptr || t.cycle > best->cycle) best = &t;
  }
  return best;
}

void EstimationService::Impl::report(InputIssue issue, int cable, PayloadValidity validity, std::uint64_t cycle) {
  if (reported && issue == last_issue && cable == last_cable && validity == last_validity) return;
  const bool valid = issue == InputIssue::kNone && validity == PayloadValidity::kValid;
  if (valid) {
    spdlog::info("estimation: payload estimate valid at cycle {} ({:.1f} kg)", cycle, payload_out.estimate.mass);
  } else if (issue != InputIssue::kNone) {
    if (cable >= 0) {
      spdlog::warn("estimation: payload estimate not valid at cycle {}: {} (cable {})", cycle, issue_text(issue),
                   cable + 1);
    } else {
      spdlog::warn("estimation: payload estimate not valid at cycle {}: {}", cycle, issue_text(issue));
    }
  } else {
    spdlog::warn("estimation: payload estimate not valid at cycle {}: {}", cycle, to_string(validity));
  }
  reported = true;
  last_issue = issue;
  last_cable = cable;
  last_validity = validity;
}

void EstimationService::Impl::on_state(const cdpr_DriveState& s) {
  const std::int64_t t0 = runtime::monotonic_now_ns();
  const bool setpoint_fresh =
      have_setpoint && (s.cycle < setpoint.cycle || s.cycle - setpoint.cycle <= kStaleCycles);

  // Force sensors of this cycle.
  const cdpr_CableTension* tension = cell.force_sensors.present ? tension_for(s.cycle) : nullptr;
  InputIssue sensor_issue = cell.force_sensors.present && tension == nullptr ? InputIssue::kTensionsStale : InputIssue::kNone;
  int sensor_cable = -1;
  if (tension != nullptr) {
    for (int i = 0; i < kCableCount && sensor_issue == InputIssue::kNone; ++i) {
      switch (tension->sensor_status[i]) {
        case cdpr_SENSOR_OK: break;
        case cdpr_SENSOR_ABSENT: sensor_issue = InputIssue::kSensorAbsent; break;
        case cdpr_SENSOR_OUT_OF_RANGE: sensor_issue = InputIssue::kSensorOutOfRange; break;
        case cdpr_SENSOR_FAULT: sensor_issue = InputIssue::kSensorFault; break;
      }
      if (sensor_issue != InputIssue::kNone) sensor_cable = i;
    }
  }
  const bool sensors_ok = tension != nullptr && sensor_issue == InputIssue::kNone;

  // Drives.
  bool encoder_fault = false;
  InputIssue drive_issue = s.sto ? InputIssue::kDrivesNotHolding : InputIssue::kNone;
  int drive_cable = -1;
  for (int i = 0; i < kCableCount; ++i) {
    if ((s.drive_fault[i] & cdpr_DRIVE_FAULT_ENCODER) != 0U) encoder_fault = true;
    if (drive_issue != InputIssue::kNone) continue;
    if (s.drive_fault[i] != 0U) {
      drive_issue = InputIssue::kDriveFault;
      drive_cable = i;
    } else if (!s.enabled[i] || s.brake_engaged[i]) {
      drive_issue = InputIssue::kDrivesNotHolding;
      drive_cable = i;
    }
  }

  // Forward kinematics from the encoders, warm-started.
  const CableVector q = Eigen::Map<const CableVector>(s.q);
  const CableVector qdot = Eigen::Map<const CableVector>(s.qdot);
  fk_in.lengths = home_lengths - length_per_rad.cwiseProduct(q - cell.home_motor_angles);
  if (sensors_ok) {
    fk_in.tensions = Eigen::Map<const CableVector>(tension->t);
  } else {
    fk_in.tensions.reset();
  }
  if (!fk_has_solution) {
    fk_in.guess = setpoint_fresh ? pose_of(setpoint) : cell.home;
  } else {
    fk_in.guess.reset();
  }
  cdpr_PoseFailure failure = cdpr_POSE_FAILURE_NO_INPUT;
  if (!encoder_fault) {
    const ForwardKinematicsStatus fk_status = fk.solve(fk_in, fk_out);
    failure = failure_of(fk_status);
    if (fk_out.converged()) {
      fk_has_solution = true;
      // Without force sensors there is no elastic correction: the encoder lengths then carry the
      // cable stretch between the calibration tensions and the present ones (ROWC: about 2 mm RMS).
      const double max_residual = cell.force_sensors.present ? options.max_pose_residual
                                                             : std::max(options.max_pose_residual, kMaxResidualWithoutSensors);
      if (fk_out.residual > max_residual) failure = cdpr_POSE_FAILURE_RESIDUAL_TOO_LARGE;
    } else if (setpoint_fresh) {
      fk_has_solution = false;  // next solve starts from the setpoint
    }
  }
  // With force sensors the pose is valid only once it has had the elastic correction: until the
  // first usable CableTension (discovery at the start) the uncorrected pose of ROMP is up to ~45 mm
  // above the platform, and its jump onto the corrected one would read as a 2 m/s motion to
  // cdpr-safety's speed check.
  if (sensors_ok) had_tensions = true;
  if (cell.force_sensors.present && !had_tensions && failure == cdpr_POSE_FAILURE_NONE) {
    failure = cdpr_POSE_FAILURE_NO_INPUT;
  }
  const bool pose_valid = failure == cdpr_POSE_FAILURE_NONE;
  if (failure != last_failure) {
    if (pose_valid) {
      spdlog::info("estimation: forward kinematics valid again at cycle {} (residual {:.2e} m)", s.cycle,
                   fk_out.residual);
    } else {
      spdlog::warn("estimation: forward kinematics not valid at cycle {}: {} (residual {:.2e} m)", s.cycle,
                   encoder_fault                                   ? "encoder fault"
                   : cell.force_sensors.present && !had_tensions ? "no force-sensor tensions yet (elastic correction)"
                                                                  : to_string(fk_out.status),
                   fk_out.residual);
    }
    last_failure = failure;
  }
  pose_msg.cycle = s.cycle;
  for (int a = 0; a < 3; ++a) pose_msg.position[a] = fk_out.pose.position(a);
  const Eigen::Quaterniond quaternion(fk_out.pose.rotation);
  pose_msg.orientation[cdpr_QUATERNION_W] = quaternion.w();
  pose_msg.orientation[cdpr_QUATERNION_X] = quaternion.x();
  pose_msg.orientation[cdpr_QUATERNION_Y] = quaternion.y();
  pose_msg.orientation[cdpr_QUATERNION_Z] = quaternion.z();
  pose_msg.residual = fk_out.residual;
  pose_msg.iterations = static_cast<std::uint32_t>(fk_out.iterations);
  pose_msg.valid = pose_valid;
  pose_msg.failure = failure;
  (void)pose_writer.write(pose_msg);

  // The pose of the payload estimate.
  const PoseChoice choice = pose_valid       ? PoseChoice::kForwardKinematics
                            : setpoint_fresh ? PoseChoice::kSetpoint
                                             : PoseChoice::kNone;
  if (!pose_reported || choice != last_choice) {
    spdlog::info("estimation: payload estimated at the pose of {} from cycle {}", choice_text(choice), s.cycle);
    last_choice = choice;
    pose_reported = true;
  }
  payload_in.cycle = s.cycle;
  payload_in.pose = choice == PoseChoice::kSetpoint ? pose_of(setpoint) : fk_out.pose;

  // The measured dynamics are differentiated per cycle: after skipped cycles (DriveStates lost
  // while this service lagged) they restart instead of seeing a jump as one period's change.
  if (previous_cycle && s.cycle != *previous_cycle + 1) {
    have_twist = false;
    pose_motion_filter.reset();
  }
  previous_cycle = s.cycle;
  // Measured dynamics: W^T v = (r_w / N) qdot by least squares, filtered, and its derivative.
  const GeometryStatus gs = compute_cable_geometry(cell, fk.options().model, payload_in.pose, geometry);
  if (gs != GeometryStatus::kInsideSheave && gs != GeometryStatus::kDegenerate) {
    const Mat6 normal = geometry.W * geometry.W.transpose();
    const Twist rhs = geometry.W * length_per_rad.cwiseProduct(qdot);
    const Twist v = normal.ldlt().solve(rhs);
    if (!have_twist) {
      twist_filtered = v;
      acceleration_filtered.setZero();
      have_twist = true;
    } else {
      const Twist previous = twist_filtered;
      twist_filtered += dynamics_gain * (v - twist_filtered);
      acceleration_filtered += dynamics_gain * ((twist_filtered - previous) / period_s - acceleration_filtered);
    }
  }
  // Measured vertical dynamics from the FK pose: with the elastic correction it shows the platform
  // moving on the elastic cables while the motors stand still (ROMP after a plate drop: a 2.6 Hz
  // bounce of +-25 mm, up to ~7 m/s^2, that the motor speeds do not see). Only the component along
  // gravity (z of F_b) is used: it corrupts the mass directly ((W t)_z = m (g0 + a_z), relative
  // error a_z / g0). A horizontal elastic sway leaves (W t)_z alone and moves the centre of mass
  // only through the inertial moment about P (error a_h h / g0 for a centre of mass at height h:
  // millimetres); ROMP with the off-axis M2 sways like that at +-0.8 m/s^2, 1.9 Hz, for seconds
  // after the start with the motors still, and the estimate stays right (1 %, 1 cm).
  if (pose_valid) {
    pose_motion_filter.update(fk_out.pose.position, pose_motion);
    pose_twist(2) = pose_motion.velocity.z();
    pose_acceleration(2) = pose_motion.acceleration.z();
  } else {
    pose_motion_filter.reset();
    pose_twist.setZero();
    pose_acceleration.setZero();
  }
  const Twist zero = Twist::Zero();
  const Twist setpoint_twist = setpoint_fresh ? Twist(Eigen::Map<const Twist>(setpoint.twist)) : zero;
  const Twist setpoint_acceleration = setpoint_fresh ? Twist(Eigen::Map<const Twist>(setpoint.acceleration)) : zero;
  payload_in.twist = larger(larger(twist_filtered, pose_twist), setpoint_twist);
  payload_in.acceleration = larger(larger(acceleration_filtered, pose_acceleration), setpoint_acceleration);

  // Tensions of the configured source.
  const bool torque_source = source != PayloadSource::kSensors;
  InputIssue issue = torque_source ? drive_issue : sensor_issue;
  int issue_cable = torque_source ? drive_cable : sensor_cable;
  if (issue == InputIssue::kNone && choice == PoseChoice::kNone) issue = InputIssue::kNoPose;
  const bool inputs_ok = torque_source ? drive_issue == InputIssue::kNone : sensors_ok;
  if (inputs_ok && had_issue) payload.reset();  // bumpless restart of the tension filter
  had_issue = !inputs_ok;
  if (!torque_source && sensors_ok) {
    payload_in.measured_tensions = Eigen::Map<const CableVector>(tension->t);
  } else {
    payload_in.measured_tensions.reset();
  }
  if (torque_source && inputs_ok) {
    payload_in.motor_torques = Eigen::Map<const CableVector>(s.torque_measured);
  } else {
    payload_in.motor_torques.reset();
  }
  payload_in.motor_speeds = qdot;
  const PayloadValidity validity = payload.update(payload_in, payload_out);
  if (issue != InputIssue::kNone) issue_cable = issue == InputIssue::kNoPose ? -1 : issue_cable;
  report(issue, issue_cable, validity, s.cycle);

  payload_msg.cycle = s.cycle;
  payload_msg.mass = payload_out.estimate.mass;
  payload_msg.payload_mass = payload_out.estimate.mass - cell.platform.mass;
  for (int a = 0; a < 3; ++a) payload_msg.center_of_mass[a] = payload_out.estimate.center_of_mass(a);
  payload_msg.valid = issue == InputIssue::kNone && validity == PayloadValidity::kValid;
  (void)payload_writer.write(payload_msg);

  const std::int64_t compute_ns = runtime::monotonic_now_ns() - t0;
  host.statistics().record_against(std::chrono::nanoseconds(compute_ns), period);
  host.set_last_cycle(s.cycle);
}

int EstimationService::Impl::run() {
  host.set_state(runtime::LifecycleState::ready);
  std::array<dds::WaitSet::Token, 2> fired{};
  bool active = false;
  while (!host.stop_requested()) {
    (void)waitset.wait(std::chrono::milliseconds(100), fired);
    for (;;) {
      drain_side_topics();
      const dds::TakeResult result = state_reader.take_all(state_batch);
      for (std::size_t i = 0; i < result.count; ++i) on_state(state_batch[i]);
      if (result.count > 0 && !active) {
        host.set_state(runtime::LifecycleState::active);
        active = true;
      }
      if (result.count < state_batch.size()) break;
    }
  }
  host.set_state(runtime::LifecycleState::stopping);
  return host.finish();
}

EstimationService::EstimationService(EstimationServiceOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
EstimationService::~EstimationService() = default;
int EstimationService::run() { return impl_->run(); }

}  // namespace cdpr::estimation_service
