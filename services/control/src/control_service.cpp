#include "cdpr/control_service/control_service.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "cdpr/control/calibration_torque_mode.hpp"
#include "cdpr/control/stale_setpoint.hpp"
#include "cdpr/estimation/forward_kinematics.hpp"
#include "cdpr/model/pose.hpp"
#include "cdpr/model/water_jet_ramp.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/service_host.hpp"

namespace cdpr::control_service {

namespace dds = runtime::dds;

namespace {

constexpr dds::WaitSet::Token kStopToken = 1;
constexpr std::uint64_t kSetpointStaleCycles = 5;  // docs/design/architecture.md "Topics and QoS": PlatformSetpoint deadline
static_assert(static_cast<int>(CalibrationRefusalCode::kMotionStarted) == cdpr_CALIBRATION_REFUSAL_MOTION_STARTED,
              "CalibrationRefusalCode mirrors idl CalibrationRefusal");
constexpr std::uint64_t kStartTensionWaitCycles = 50;  // [cycles] ROMP: 100 ms for the first CableTension
// After the magnets let a plate go, the feedforward carries the bare platform until an estimate
// taken this long after the release is valid (the estimator's filter still holds the plate then).
constexpr double kReleaseSettleSeconds = 1.0;  // [s]

Architecture parse_architecture(const std::string& text) {
  if (text == "PC1") return Architecture::kPC1;
  if (text == "PC2") return Architecture::kPC2;
  if (text == "PC2+" || text == "PC2_PLUS") return Architecture::kPC2Plus;
  if (text == "PC3") return Architecture::kPC3;
  if (text == "PCE") return Architecture::kPCE;
  if (text == "TC1") return Architecture::kTC1;
  if (text == "TC2") return Architecture::kTC2;
  throw std::invalid_argument("--architecture: '" + text + "', expected PC1, PC2, PC2+, PC3, PCE, TC1 or TC2");
}

ControllerKind parse_controller(const std::string& text) {
  if (text == "PD") return ControllerKind::kPD;
  if (text == "SML") return ControllerKind::kSML;
  throw std::invalid_argument("--controller: '" + text + "', expected PD or SML");
}

TdaMethod parse_tda(const std::string& text) {
  if (text == "pinv") return TdaMethod::kPseudoInverse;
  if (text == "closed-form") return TdaMethod::kClosedForm;
  if (text == "closed-form-improved") return TdaMethod::kClosedFormImproved;
  if (text == "barycenter") return TdaMethod::kBarycenter;
  if (text == "sotda") return TdaMethod::kStiffnessOriented;
  throw std::invalid_argument("--tda: '" + text +
                              "', expected barycenter, sotda, closed-form, closed-form-improved or pinv");
}

Pose pose_of(const cdpr_PlatformSetpoint& s) {
  Pose pose;
  pose.position = Vec3(s.position[0], s.position[1], s.position[2]);
  const Eigen::Quaterniond q(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]);
  pose.rotation = q.normalized().toRotationMatrix();
  return pose;
}

Twist twist_of(const double (&v)[6]) { return Eigen::Map<const Twist>(v); }

}  // namespace

void add_control_options(CLI::App& app, ControlServiceOptions& options) {
  runtime::add_service_options(app, options.service);
  app.add_option("--architecture", options.architecture, "PC1|PC2|PC2+|PC3|PCE|TC1|TC2 (default: the cell's)");
  app.add_option("--controller", options.controller, "PD|SML (default: the cell's)");
  app.add_option("--tda", options.tda, "barycenter|sotda|closed-form|closed-form-improved|pinv (TC1, TC2)");
  app.add_option("--nu", options.nu, "SOTDA intermediate solution nu in [0, 1)");
  app.add_option("--known-mass", options.known_mass, "[kg] total moving mass known to PC2+, PCE, TC1, TC2");
  app.add_option("--pce-mass", options.pce_mass,
                 "PCE: known (on PC2+, the known mass) or estimate (on PC3, the payload estimate); default known");
  app.add_option("--calibration", options.calibration_file, "calibration file (pre-tensions, home motor angles)");
}

void validate_overrides(const ControlServiceOptions& options) {
  if (options.architecture) (void)parse_architecture(*options.architecture);
  if (options.controller) (void)parse_controller(*options.controller);
  if (options.tda) (void)parse_tda(*options.tda);
  if (options.nu && !(*options.nu >= 0.0 && *options.nu < 1.0)) {
    throw std::invalid_argument("--nu: " + std::to_string(*options.nu) + ", expected 0 <= nu < 1");
  }
  if (options.pce_mass && *options.pce_mass != "known" && *options.pce_mass != "estimate") {
    throw std::invalid_argument("--pce-mass: '" + *options.pce_mass + "', expected known or estimate");
  }
  if (options.known_mass && !(*options.known_mass > 0.0)) {
    throw std::invalid_argument("--known-mass: " + std::to_string(*options.known_mass) + " kg, expected > 0");
  }
}

ControlCycleOptions cycle_options(const ControlServiceOptions& options, const CellModel& cell) {
  validate_overrides(options);
  ControlCycleOptions out;
  if (options.architecture) out.architecture = parse_architecture(*options.architecture);
  if (options.controller) out.controller = parse_controller(*options.controller);
  if (options.pce_mass) out.pce_mass_source = *options.pce_mass == "estimate" ? MassSource::kEstimate : MassSource::kKnown;
  if (options.tda || options.nu) {
    TdaSettings tda = cell.control.tda;
    if (options.tda) tda.method = parse_tda(*options.tda);
    if (options.nu) tda.nu = *options.nu;
    out.tda = tda;
  }
  return out;
}

struct ControlService::Impl {
  explicit Impl(ControlServiceOptions opts);
  int run();
  // DriveState listener: runs the cycle on the DDS thread that delivered the sample (no second
  // thread wake-up between the drives' state and the command, see run()).
  void on_state_available();
  void on_state(const cdpr_DriveState& state);
  void take_side_topics();
  void start_from(const cdpr_DriveState& state);
  bool ready_to_start(const cdpr_DriveState& state);
  void publish_status(const ControlOutput& out, std::int64_t compute_ns);
  // Calibration torque mode (calibration_torque_mode.hpp): true when this cycle's torques come
  // from the CalibrationTorque request (the command has been written).
  bool calibration_cycle(const cdpr_DriveState& s, bool safety_allows, std::int64_t t0);
  [[nodiscard]] bool at_home(const cdpr_DriveState& s);

  ControlServiceOptions options;
  // Dispatch: the listener runs cycles only between run()'s start and its end (cycle_mutex held
  // for each cycle; `accepting` flips under it, so no cycle runs once run() returns). Declared
  // before the readers: they outlive the DriveState listener, which may still be called until
  // its reader is deleted.
  std::mutex cycle_mutex;
  bool accepting = false;
  std::atomic<bool> cycled{false};  // a cycle has run (lifecycle ACTIVE)
  CellModel cell;
  ControlCycle cycle;
  ForwardKinematics fk;
  runtime::ServiceHost host;
  dds::Reader<cdpr_DriveState> state_reader;
  dds::Reader<cdpr_PlatformSetpoint> setpoint_reader;
  dds::Reader<cdpr_CableTension> tension_reader;
  dds::Reader<cdpr_PayloadEstimate> payload_reader;
  dds::Reader<cdpr_SafetyState> safety_reader;
  dds::Reader<cdpr_IoState> io_reader;
  dds::Reader<cdpr_CalibrationTorque> calibration_reader;
  dds::Writer<cdpr_DriveCommand> command_writer;
  dds::Writer<cdpr_ControlStatus> status_writer;
  dds::WaitSet waitset;
  std::chrono::nanoseconds period;
  double period_s;  // [s]


  // Latest inputs.
  cdpr_DriveState state{};
  cdpr_PlatformSetpoint setpoint{};
  bool have_setpoint = false;
  cdpr_CableTension tension{};
  bool have_tension = false;
  cdpr_PayloadEstimate payload{};
  bool have_payload = false;
  dds::OwnedSample<cdpr_SafetyState> safety;
  bool have_safety = false;

  // Loop state.
  bool started = false;
  std::uint64_t start_wait_cycles = 0;  // cycles waited for the first CableTension before a start
  bool jet_on = false;                  // IoState: the water jet is on
  bool holding_plate = false;           // IoState: a magnet holds a plate
  std::optional<std::uint64_t> released_cycle;  // drive cycle the magnets let a plate go (override active)
  WaterJetRamp jet_ramp;                // its reaction [N, N·m] (cell.water_jet.ramp)
  bool stale_reported = false;
  Pose hold_pose;
  // The reference of the last cycle with a fresh setpoint, and the cycle it was for: while the
  // setpoint is stale, control comes to rest from it (stale_setpoint.hpp).
  struct Reference {
    Pose pose;
    Twist twist = Twist::Zero();
    std::uint64_t cycle = 0;
  };
  std::optional<Reference> last_reference;
  CalibrationTorqueMode calibration;
  Vec3 calibration_setpoint = Vec3::Zero();  // [m] setpoint position when torque mode began
  ControlInput input;
  ControlOutput output;
  ControlOutput torque_output;  // ControlStatus in torque mode: tau only
  cdpr_DriveCommand command{};
  cdpr_ControlStatus status{};
};

ControlService::Impl::Impl(ControlServiceOptions opts)
    : options(std::move(opts)),
      cell([&] {
        CellModel c = runtime::load_cell(options.service.cell_file);
        if (!options.calibration_file.empty()) runtime::load_calibration(options.calibration_file, c);
        return c;
      }()),
      cycle(cell, cycle_options(options, cell)),
      fk(cell),
      host(runtime::ServiceHostSettings{.name = "control", .options = options.service, .cell_name = cell.name,
                                        .rate_hz = cell.control.rate}),
      state_reader(host.make_reader<cdpr_DriveState>(dds::ReaderCallbacks{
          .on_data_available = [this] { on_state_available(); },
          .on_deadline_missed = {},
          .on_liveliness_changed = {},
          .on_subscription_matched = {},
          .on_incompatible_qos = {}})),
      setpoint_reader(host.make_reader<cdpr_PlatformSetpoint>()),
      tension_reader(host.make_reader<cdpr_CableTension>()),
      payload_reader(host.make_reader<cdpr_PayloadEstimate>()),
      safety_reader(host.make_reader<cdpr_SafetyState>()),
      io_reader(host.make_reader<cdpr_IoState>()),
      calibration_reader(host.make_reader<cdpr_CalibrationTorque>()),
      command_writer(host.make_writer<cdpr_DriveCommand>()),
      status_writer(host.make_writer<cdpr_ControlStatus>()),
      waitset(host.participant()),
      period(std::chrono::nanoseconds(std::llround(1e9 / cell.control.rate))),
      period_s(1.0 / cell.control.rate),
      calibration(CalibrationTorqueLimits::from_cell(cell)) {
  waitset.attach(host.stop_guard(), kStopToken);
  jet_ramp = WaterJetRamp(cell.water_jet);
  if (options.known_mass) {
    MassProperties body = cell.platform;
    body.inertia_at_com *= *options.known_mass / body.mass;
    body.mass = *options.known_mass;
    input.known_mass = body;
  }
  spdlog::info("control: cell {} at {} Hz, {}-{}, IGM {}", cell.name, cell.control.rate,
               architecture_name(cycle.architecture()),
               cycle.controller() == ControllerKind::kPD ? "PD" : "SML",
               cycle.kinematic_model() == KinematicModel::kPulleys ? "pulleys" : "points");
}

void ControlService::Impl::take_side_topics() {
  cdpr_PlatformSetpoint s{};
  if (setpoint_reader.take_latest(s).count > 0) {
    setpoint = s;
    have_setpoint = true;
  }
  cdpr_CableTension t{};
  if (tension_reader.take_latest(t).count > 0) {
    tension = t;
    have_tension = true;
  }
  cdpr_PayloadEstimate p{};
  if (payload_reader.take_latest(p).count > 0) {
    payload = p;
    have_payload = true;
  }
  if (safety_reader.take_latest(safety).count > 0) have_safety = true;
  // The water jet's reaction is a known external wrench while the jet is on (ROWC), building up
  // and decaying as in the plant (water_jet_ramp.hpp; advanced once per cycle in on_state).
  cdpr_IoState io{};
  if (io_reader.take_latest(io).count > 0) {
    jet_on = io.water_jet_on && cell.water_jet.present;
    bool holding = false;
    for (std::size_t k = 0; k < std::min<std::size_t>(io.magnet_count, cdpr_MAX_MAGNETS); ++k) {
      holding = holding || io.magnet_holding[k];
    }
    if (holding_plate && !holding) {
      released_cycle = io.cycle;
      spdlog::info("control: the magnets let the plate go at cycle {}: feedforward on the bare platform until the "
                   "payload estimate settles",
                   io.cycle);
    }
    if (holding) released_cycle.reset();
    holding_plate = holding;
  }
}

// With force sensors the start pose is the forward kinematics with the elastic correction: ROMP's
// cables stretch by up to ~45 mm under the platform's weight, and a start without the tensions
// would hold a pose that far above the platform (a jump, then seconds of ringing on the elastic
// cables). The first CableTension may arrive a few cycles after the first DriveState (discovery):
// the start waits for it, at most kStartTensionWaitCycles, then starts without the correction.
bool ControlService::Impl::ready_to_start(const cdpr_DriveState& s) {
  if (!cell.force_sensors.present) return true;
  const bool fresh = have_tension && s.cycle >= tension.cycle && s.cycle - tension.cycle <= kSetpointStaleCycles;
  if (fresh) {
    start_wait_cycles = 0;
    return true;
  }
  if (++start_wait_cycles <= kStartTensionWaitCycles) return false;
  spdlog::warn("control: no CableTension within {} cycles of the first DriveState: starting without the elastic "
               "correction of the start pose",
               kStartTensionWaitCycles);
  start_wait_cycles = 0;
  return true;
}

void ControlService::Impl::start_from(const cdpr_DriveState& s) {
  // Where the platform is: forward kinematics from the encoders, from the home pose.
  const CableVector q = Eigen::Map<const CableVector>(s.q);
  ForwardKinematicsInput fk_in;
  fk_in.lengths = lengths_from_motor_angles(cell, q, cycle.home_lengths());
  if (have_tension) fk_in.tensions = Eigen::Map<const CableVector>(tension.t);
  fk_in.guess = cell.home;
  ForwardKinematicsOutput fk_out;
  fk.reset();
  const ForwardKinematicsStatus fk_status = fk.solve(fk_in, fk_out);
  hold_pose = fk_out.pose;
  if (fk_status != ForwardKinematicsStatus::kConverged && fk_status != ForwardKinematicsStatus::kConvergedSlackExcluded) {
    spdlog::warn("control: forward kinematics did not converge at start (residual {:.2e} m); holding its best pose",
                 fk_out.residual);
  }
  input.cycle = s.cycle;
  input.q = q;
  input.qdot = Eigen::Map<const CableVector>(s.qdot);
  input.setpoint_pose = hold_pose;
  input.setpoint_twist.setZero();
  input.setpoint_acceleration.setZero();
  if (have_tension) {
    input.measured_tensions = Eigen::Map<const CableVector>(tension.t);
  } else {
    input.measured_tensions.reset();
  }
  cycle.reset(input);
  started = true;
  stale_reported = false;
  last_reference.reset();  // a restart holds the measured pose, not a setpoint from before it
  const Vec3 p = hold_pose.position;
  spdlog::info("control: started at cycle {}, holding ({:.4f}, {:.4f}, {:.4f}) m", s.cycle, p.x(), p.y(), p.z());
}

void ControlService::Impl::on_state(const cdpr_DriveState& s) {
  const std::int64_t t0 = runtime::monotonic_now_ns();
  take_side_topics();
  const bool safety_allows =
      !have_safety || safety->state == cdpr_SAFETY_NORMAL || safety->state == cdpr_SAFETY_STOPPING;

  // After an STO the drives need an enable edge; restart bumplessly from the measured state.
  if (s.sto) {
    command.cycle = s.cycle;
    // enable = false for as long as the drives report STO: a tripped drive leaves the trip on a
    // disable command that arrives while safety allows motion (as the drives see it), and only then
    // reports sto = false; the next cycle restarts from the measured state and enables. Enabling
    // as soon as *this* service sees NORMAL would race the drives' own view of SafetyState.
    command.enable = false;
    for (double& tau : command.torque) tau = 0.0;
    (void)command_writer.write(command);
    started = false;
    jet_ramp.reset();  // the drives' STO cuts the jet at once (water_jet_ramp.hpp)
    (void)calibration.update(1e-9 * static_cast<double>(t0), nullptr, CalibrationCycleState{});  // ends torque mode
    return;
  }
  if (!started && !ready_to_start(s)) {
    // Drives stay disabled (braked) until the start: nothing moves meanwhile.
    command.cycle = s.cycle;
    command.enable = false;
    for (double& tau : command.torque) tau = 0.0;
    (void)command_writer.write(command);
    return;
  }
  if (calibration_cycle(s, safety_allows, t0)) return;
  if (!started) start_from(s);
  input.external_wrench = jet_ramp.update(jet_on, period_s);
  input.stopping = have_safety && safety->state == cdpr_SAFETY_STOPPING;  // the stop reserve is the stop's

  input.cycle = s.cycle;
  input.q = Eigen::Map<const CableVector>(s.q);
  input.qdot = Eigen::Map<const CableVector>(s.qdot);
  if (have_tension && s.cycle - tension.cycle <= kSetpointStaleCycles) {
    input.measured_tensions = Eigen::Map<const CableVector>(tension.t);
  } else {
    input.measured_tensions.reset();
  }
  const bool fresh = have_setpoint && s.cycle >= setpoint.cycle
                         ? s.cycle - setpoint.cycle <= kSetpointStaleCycles
                         : have_setpoint;
  if (fresh) {
    input.setpoint_pose = pose_of(setpoint);
    input.setpoint_twist = twist_of(setpoint.twist);
    input.setpoint_acceleration = twist_of(setpoint.acceleration);
    if (setpoint.cycle != s.cycle) {
      // A setpoint for another cycle (one cycle late, or published ahead) is moved to this cycle
      // along its twist and acceleration: a late sample then costs j dt^3 / 6 instead of v dt.
      const double dt = (static_cast<double>(s.cycle) - static_cast<double>(setpoint.cycle)) * period_s;
      const Twist& v = input.setpoint_twist;
      const Twist& a = input.setpoint_acceleration;
      input.setpoint_pose.position += dt * v.head<3>() + (0.5 * dt * dt) * a.head<3>();
      input.setpoint_pose.rotation =
          rotation_exp(Vec3(dt * v.tail<3>() + (0.5 * dt * dt) * a.tail<3>())) * input.setpoint_pose.rotation;
      input.setpoint_twist += dt * a;
    }
    hold_pose = input.setpoint_pose;
    last_reference = Reference{input.setpoint_pose, input.setpoint_twist, s.cycle};
    stale_reported = false;
  } else if (last_reference && s.cycle >= last_reference->cycle) {
    // Stale: to rest from the last reference along its twist, at the stop deceleration.
    const double elapsed = static_cast<double>(s.cycle - last_reference->cycle) * period_s;
    const StaleSetpointReference stop =
        stop_from(last_reference->pose, last_reference->twist, elapsed, cell.stop.deceleration_limit);
    if (!stale_reported) {
      spdlog::warn("control: PlatformSetpoint stale (last for cycle {}, now {}): coming to rest from the last "
                   "reference ({:.3f} m/s) at {:.1f} m/s^2 and holding",
                   setpoint.cycle, s.cycle, last_reference->twist.head<3>().norm(), cell.stop.deceleration_limit);
      stale_reported = true;
    }
    input.setpoint_pose = stop.pose;
    input.setpoint_twist = stop.twist;
    input.setpoint_acceleration = stop.acceleration;
    hold_pose = stop.pose;
  } else {
    if (have_setpoint && !stale_reported) {
      spdlog::warn("control: PlatformSetpoint stale (last for cycle {}, now {}): holding the last setpoint pose",
                   setpoint.cycle, s.cycle);
      stale_reported = true;
    }
    input.setpoint_pose = hold_pose;
    input.setpoint_twist.setZero();
    input.setpoint_acceleration.setZero();
  }
  if (released_cycle && have_payload && payload.valid &&
      static_cast<double>(payload.cycle) >= static_cast<double>(*released_cycle) + kReleaseSettleSeconds * cell.control.rate) {
    released_cycle.reset();  // the estimate has followed the release
  }
  if (released_cycle) {
    // The plate is gone the moment the magnets let go; the estimate follows within about a second.
    // Meanwhile the feedforward mass of the plate would lift the platform off its stand (ROMP, M2:
    // cable 3 from 107 N to 24 N within 20 ms, below the slack alarm).
    input.payload = PayloadState{cell.platform.mass, cell.platform.center_of_mass, true};
  } else if (have_payload) {
    input.payload = PayloadState{payload.mass, Vec3(payload.center_of_mass[0], payload.center_of_mass[1],
                                                    payload.center_of_mass[2]),
                                 static_cast<bool>(payload.valid)};
  }
  (void)cycle.update(input, output);

  command.cycle = s.cycle;
  command.enable = safety_allows;
  for (int i = 0; i < kCableCount; ++i) command.torque[i] = safety_allows ? output.tau(i) : 0.0;
  (void)command_writer.write(command);
  const std::int64_t compute_ns = runtime::monotonic_now_ns() - t0;
  host.statistics().record_against(std::chrono::nanoseconds(compute_ns), period);
  host.set_last_cycle(s.cycle);
  publish_status(output, compute_ns);
}

bool ControlService::Impl::at_home(const cdpr_DriveState& s) {
  ForwardKinematicsInput fk_in;
  fk_in.lengths = lengths_from_motor_angles(cell, Eigen::Map<const CableVector>(s.q), cycle.home_lengths());
  if (have_tension) fk_in.tensions = Eigen::Map<const CableVector>(tension.t);
  fk_in.guess = cell.home;
  ForwardKinematicsOutput fk_out;
  fk.reset();
  const ForwardKinematicsStatus fk_status = fk.solve(fk_in, fk_out);
  const bool converged =
      fk_status == ForwardKinematicsStatus::kConverged || fk_status == ForwardKinematicsStatus::kConvergedSlackExcluded;
  const double distance = (fk_out.pose.position - cell.home.position).norm();
  const double angle = rotation_log(fk_out.pose.rotation * cell.home.rotation.transpose()).norm();
  const CalibrationTorqueLimits& limits = calibration.limits();
  const bool ok = converged && distance <= limits.home_position_tolerance && angle <= limits.home_orientation_tolerance;
  if (!ok) {
    spdlog::warn("control: calibration refused: the platform is {:.1f} mm and {:.2f} deg from the home pose "
                 "(tolerance {:.0f} mm, {:.1f} deg){}",
                 1e3 * distance, angle * 180.0 / 3.14159265358979, 1e3 * limits.home_position_tolerance,
                 limits.home_orientation_tolerance * 180.0 / 3.14159265358979,
                 converged ? "" : "; forward kinematics did not converge");
  }
  return ok;
}

bool ControlService::Impl::calibration_cycle(const cdpr_DriveState& s, bool safety_allows, std::int64_t t0) {
  // The request timeout guards against a tool that stopped: wall time (CLOCK_MONOTONIC), also in
  // lockstep where the drive clock runs faster than the tool's.
  const double now = 1e-9 * static_cast<double>(t0);
  cdpr_CalibrationTorque sample{};
  CalibrationTorqueRequest request;
  const bool received = calibration_reader.take_latest(sample).count > 0;
  if (received) {
    request.session = sample.session;
    request.active = sample.active;
    request.tau = Eigen::Map<const CableVector>(sample.tau);
  }
  CalibrationCycleState cycle_state;
  cycle_state.drives_run = safety_allows;
  cycle_state.motor_speeds = Eigen::Map<const CableVector>(s.qdot);
  if (have_setpoint && s.cycle >= setpoint.cycle && s.cycle - setpoint.cycle <= kSetpointStaleCycles) {
    const Vec3 p(setpoint.position[0], setpoint.position[1], setpoint.position[2]);
    const bool moving_now = twist_of(setpoint.twist).norm() > 1e-9;
    const bool moved = calibration.state() == CalibrationModeState::kTorque &&
                       (p - calibration_setpoint).norm() > 1e-3;
    cycle_state.setpoint_moving = moving_now || moved;
  }
  const CalibrationRefusalCode before = calibration.refusal();
  const std::uint32_t session_before = calibration.session();
  CalibrationModeState mode = calibration.update(now, received ? &request : nullptr, cycle_state);
  if (mode == CalibrationModeState::kCheckHome) {
    mode = calibration.confirm_home(now, at_home(s));
    if (mode == CalibrationModeState::kTorque) {
      calibration_setpoint = have_setpoint ? Vec3(setpoint.position[0], setpoint.position[1], setpoint.position[2])
                                           : hold_pose.position;
      spdlog::info("control: calibration session {}: torque mode at cycle {}", calibration.session(), s.cycle);
    }
  }
  if (calibration.refusal() != CalibrationRefusalCode::kNone &&
      (calibration.refusal() != before || calibration.session() != session_before)) {
    spdlog::warn("control: calibration session {}: {}", calibration.session(), to_string(calibration.refusal()));
  }
  if (calibration.left_torque_mode()) {
    spdlog::info("control: calibration session {} ended: position control from the measured pose",
                 calibration.session());
    started = false;  // bumpless restart from the measured state (start_from)
  }
  if (mode != CalibrationModeState::kTorque) return false;

  command.cycle = s.cycle;
  command.enable = true;
  for (int i = 0; i < kCableCount; ++i) command.torque[i] = calibration.torque()(i);
  (void)command_writer.write(command);
  const std::int64_t compute_ns = runtime::monotonic_now_ns() - t0;
  host.statistics().record_against(std::chrono::nanoseconds(compute_ns), period);
  host.set_last_cycle(s.cycle);
  torque_output.cycle = s.cycle;
  torque_output.tau = calibration.torque();
  publish_status(torque_output, compute_ns);
  return true;
}

void ControlService::Impl::publish_status(const ControlOutput& out, std::int64_t compute_ns) {
  status.cycle = out.cycle;
  for (int i = 0; i < kCableCount; ++i) {
    status.e_q[i] = out.e_q(i);
    status.tau_c[i] = out.tau_c(i);
    status.tau_da[i] = out.tau_da(i);
    status.tau_fc[i] = out.tau_fc(i);
    status.tau[i] = out.tau(i);
    status.delta_q_e[i] = out.delta_q_E(i);
    status.alpha[i] = out.controller == ControllerKind::kSML ? out.alpha(i) : 0.0;
    status.t_desired[i] = out.t_desired(i);
  }
  status.tda_feasible = !out.tda_used || out.status != ControlStatus::kTdaInfeasible;
  status.tda_polygon_area = out.tda_used && out.tda.polygon_valid ? out.tda.polygon.area : 0.0;
  status.lambda[0] = out.tda_used ? out.tda.lambda(0) : 0.0;
  status.lambda[1] = out.tda_used ? out.tda.lambda(1) : 0.0;
  status.compute_time_ns = compute_ns;
  status.mode = calibration.state() == CalibrationModeState::kTorque ? cdpr_CONTROL_MODE_CALIBRATION_TORQUE
                                                                     : cdpr_CONTROL_MODE_POSITION;
  status.calibration_session = calibration.session();
  status.calibration_refusal = static_cast<cdpr_CalibrationRefusal>(calibration.refusal());
  (void)status_writer.write(status);
}

void ControlService::Impl::on_state_available() {
  const std::lock_guard lock(cycle_mutex);
  if (!accepting) return;
  cdpr_DriveState s{};
  if (state_reader.take_latest(s).count == 0) return;
  on_state(s);
  cycled.store(true, std::memory_order_release);
}

// The cycle runs in the DriveState listener, on Cyclone's receive thread (synchronous delivery):
// the command leaves on the thread that took the drives' state off the socket, one thread wake-up
// per cycle instead of two (receive thread, then a waiting service thread). This thread only
// watches the lifecycle. With --rt-priority the receive thread inherits SCHED_FIFO (service_host).
int ControlService::Impl::run() {
  host.set_state(runtime::LifecycleState::ready);
  {
    const std::lock_guard lock(cycle_mutex);
    accepting = true;
  }
  on_state_available();  // a DriveState that arrived before run()
  std::array<dds::WaitSet::Token, 1> fired{};
  bool active = false;
  while (!host.stop_requested()) {
    (void)waitset.wait(std::chrono::milliseconds(100), fired);
    if (!active && cycled.load(std::memory_order_acquire)) {
      host.set_state(runtime::LifecycleState::active);
      active = true;
    }
  }
  {
    const std::lock_guard lock(cycle_mutex);
    accepting = false;
  }
  host.set_state(runtime::LifecycleState::stopping);
  return host.finish();
}

ControlService::ControlService(ControlServiceOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
ControlService::~ControlService() = default;
int ControlService::run() { return impl_->run(); }

}  // namespace cdpr::control_service
