#include "cdpr/sim/sim_service.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/periodic_timer.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/sim/command_latency_log.hpp"
#include "cdpr/sim/drive_supervisor.hpp"
#include "cdpr/sim/fault_injector.hpp"
#include "cdpr/sim/paced_schedule.hpp"
#include "cdpr/sim/sim_setup.hpp"

namespace cdpr::sim {
namespace {

namespace dds = runtime::dds;
using runtime::LifecycleState;

constexpr std::int64_t kStartRepublishNs = 100'000'000;  // [ns] cycle 0 re-published while waiting
constexpr std::uint64_t kMaxCatchUp = 10;                  // realtime: overrun periods caught up at once
constexpr std::chrono::milliseconds kFinalDelivery{300};
constexpr dds::WaitSet::Token kCommandToken = 1;
constexpr dds::WaitSet::Token kStopToken = 2;
constexpr dds::WaitSet::Token kFollowerToken = 3;
// Lockstep: a follower more than this many cycles behind is not waited for (it is gone or hung;
// the safety chain handles that) until it catches up again.
constexpr std::uint64_t kFollowerWindowCycles = 25;

// Newest cycle a lockstep follower has published, and whether the sim waits for it.
struct FollowerTrack {
  LockstepFollower kind{};
  std::optional<std::uint64_t> newest;
  bool following = false;   // within the window at the last check
  bool lagging = false;     // paced: timed out and not caught up yet (waited for until the due time only)
  std::uint64_t timeouts = 0;
};

PlantOptions plant_options(const SimOptions& options) {
  PlantOptions plant;
  plant.home_stops = options.home_stops;
  return plant;
}

CellModel load_configured_cell(const SimOptions& options) {
  CellModel cell = runtime::load_cell(options.service.cell_file);
  if (!options.calibration_file.empty()) runtime::load_calibration(options.calibration_file, cell);
  if (options.seed) cell.simulation.seed = *options.seed;
  return cell;
}

SafetyPermission permission_of(cdpr_SafetyStateKind state) noexcept {
  switch (state) {
    case cdpr_SAFETY_NORMAL: return SafetyPermission::kNormal;
    case cdpr_SAFETY_STOPPING: return SafetyPermission::kStopping;
    case cdpr_SAFETY_STOPPED:
    case cdpr_SAFETY_FAULT: return SafetyPermission::kStop;
  }
  return SafetyPermission::kStop;
}

void copy_vector(const CableVector& from, double (&to)[8]) noexcept {
  for (int i = 0; i < kCableCount; ++i) to[i] = from(i);
}

bool same_io(const cdpr_IoState& a, const cdpr_IoState& b) noexcept {
  if (a.magnet_count != b.magnet_count || a.water_jet_on != b.water_jet_on ||
      a.tool_axis_moving != b.tool_axis_moving || a.water_jet_pressure != b.water_jet_pressure ||
      a.tool_axis_position != b.tool_axis_position || a.tool_axis_target != b.tool_axis_target) {
    return false;
  }
  for (std::size_t k = 0; k < cdpr_MAX_MAGNETS; ++k) {
    if (a.magnet_on[k] != b.magnet_on[k] || a.magnet_holding[k] != b.magnet_holding[k]) return false;
  }
  return true;
}

}  // namespace

struct SimService::Impl {
  explicit Impl(SimServiceSettings settings);

  int run();
  void run_lockstep();
  void run_paced();
  void run_realtime();
  // Lockstep and paced: holds cycle 0 until the first DriveCommand (bounded), re-publishing it.
  void wait_for_first_command();
  void shutdown_safely();

  // Inputs.
  void drain_commands() noexcept;
  void drain_other_inputs();
  [[nodiscard]] bool wait_for_answer(std::uint64_t cycle, std::int64_t timeout_ns);
  void take_safety_state();
  void poll_followers();
  // Lockstep: waits until every follower within the window has published cycle `k` (bounded by
  // --lockstep-follow-timeout-ms per follower); a follower that times out is counted and skipped.
  // Paced (`schedule` given): bounded by --paced-bound-ms, and a follower that timed out is waited
  // for only until the due time of the next cycle until it has caught up.
  void wait_for_followers(std::uint64_t k, const PacedSchedule* schedule = nullptr);
  void report_pacing(const PacedSchedule& schedule);
  // One drive cycle: supervisor, plant step, publication. `forced_stop` = shutdown path.
  void do_cycle(bool forced_stop);
  void publish();
  void on_command_available() noexcept;  // --command-latency-out: stamps arriving commands
  void update_lifecycle(const DriveSupervisorOutput& out);
  void drop_start_plate();

  SimOptions options;
  CellModel cell;
  Plant plant;
  StartLoad load;
  bool start_plate_attached = false;
  std::uint32_t absent_plates = 0;  // the start plate is under the magnets, not on its stand
  double period_s;
  std::int64_t period_ns;

  // --command-latency-out: before the reader whose listener feeds it.
  std::unique_ptr<CommandLatencyLog> latency_log;
  std::atomic<bool> latency_listening{false};  // the reader exists (set at the end of the constructor)
  std::array<cdpr_DriveCommand, 8> latency_buffer{};

  runtime::ServiceHost host;
  dds::Writer<cdpr_DriveState> drive_state_writer;
  std::optional<dds::Writer<cdpr_CableTension>> tension_writer;
  dds::Writer<cdpr_SimTruth> truth_writer;
  dds::Writer<cdpr_IoState> io_state_writer;
  dds::Reader<cdpr_DriveCommand> command_reader;
  dds::Reader<cdpr_SafetyState> safety_reader;
  dds::Reader<cdpr_IoCommand> io_command_reader;
  dds::Reader<cdpr_SimCommand> sim_command_reader;
  std::optional<dds::Reader<cdpr_PlatformSetpoint>> setpoint_reader;  // lockstep follower only
  std::optional<dds::Reader<cdpr_PayloadEstimate>> payload_reader;    // lockstep follower only
  dds::WaitSet waitset;
  std::vector<FollowerTrack> followers;

  DriveSupervisor supervisor;
  FaultInjector faults;

  // State of the loop.
  std::uint64_t cycle = 0;                     // cycle of the last published DriveState
  std::optional<CommandSample> newest_command;
  CableVector command_torque = CableVector::Zero();  // [N·m] torque of newest_command
  std::optional<SafetySample> safety;
  PlantIo io;
  PlantInput input;
  PlantOutput output;
  bool plant_failed = false;
  std::uint64_t missed_commands = 0;
  std::uint64_t future_commands = 0;
  std::uint64_t slipped_cycles = 0;
  bool missing_streak = false;

  // Samples reused every cycle.
  cdpr_DriveState drive_state{};
  cdpr_CableTension tension{};
  cdpr_SimTruth truth{};
  cdpr_IoState io_state{};
  cdpr_IoState last_io_state{};
  bool io_state_published = false;
  std::array<cdpr_DriveCommand, 8> command_buffer{};
  std::array<cdpr_IoCommand, 8> io_buffer{};
  std::array<cdpr_SimCommand, 8> sim_buffer{};
  dds::OwnedSample<cdpr_SafetyState> safety_sample;
  cdpr_PlatformSetpoint setpoint_sample{};
  cdpr_PayloadEstimate payload_sample{};
};

SimService::Impl::Impl(SimServiceSettings settings)
    : options(std::move(settings.options)),
      cell(load_configured_cell(options)),
      plant(cell, plant_options(options)),
      load(resolve_load(cell, options.load)),
      period_s(1.0 / cell.control.rate),
      period_ns(std::llround(1e9 / cell.control.rate)),
      latency_log(options.command_latency_file.empty()
                      ? nullptr
                      : std::make_unique<CommandLatencyLog>(static_cast<std::size_t>(600.0 * cell.control.rate))),
      host(runtime::ServiceHostSettings{.name = "sim",
                                        .options = options.service,
                                        .cell_name = cell.name,
                                        .rate_hz = cell.control.rate,
                                        .handle_signals = settings.handle_signals,
                                        .domain = settings.domain}),
      drive_state_writer(host.make_writer<cdpr_DriveState>()),
      truth_writer(host.make_writer<cdpr_SimTruth>()),
      io_state_writer(host.make_writer<cdpr_IoState>()),
      command_reader(host.make_reader<cdpr_DriveCommand>(
          latency_log ? dds::ReaderCallbacks{.on_data_available = [this] { on_command_available(); },
                                             .on_deadline_missed = {},
                                             .on_liveliness_changed = {},
                                             .on_subscription_matched = {},
                                             .on_incompatible_qos = {}}
                      : dds::ReaderCallbacks{})),
      safety_reader(host.make_reader<cdpr_SafetyState>()),
      io_command_reader(host.make_reader<cdpr_IoCommand>()),
      sim_command_reader(host.make_reader<cdpr_SimCommand>()),
      waitset(host.participant()),
      supervisor(DriveSupervisorOptions{
          .command_deadline_cycles = static_cast<std::uint64_t>(dds::kDriveDeadlineCycles),
          .safety_deadline = dds::kSafetyStateDeadline,
          .safety_deadline_cycles = static_cast<std::uint64_t>(
              std::ceil(std::chrono::duration<double>(dds::kSafetyStateDeadline).count() * cell.control.rate)),
          .require_safety = options.require_safety}),
      faults(1.0 / cell.control.rate) {
  if (cell.force_sensors.present) tension_writer.emplace(host.make_writer<cdpr_CableTension>());
  latency_listening.store(latency_log != nullptr, std::memory_order_release);
  waitset.attach(command_reader, kCommandToken);
  waitset.attach(host.stop_guard(), kStopToken);
  if (options.mode == SimMode::kLockstep || options.mode == SimMode::kPaced) {
    for (const LockstepFollower kind : options.lockstep_followers) {
      followers.push_back(
          FollowerTrack{.kind = kind, .newest = std::nullopt, .following = false, .lagging = false, .timeouts = 0});
      switch (kind) {
        case LockstepFollower::kSetpoint:
          setpoint_reader.emplace(host.make_reader<cdpr_PlatformSetpoint>());
          waitset.attach(*setpoint_reader, kFollowerToken);
          break;
        case LockstepFollower::kSafety: waitset.attach(safety_reader, kFollowerToken); break;
        case LockstepFollower::kPayload:
          payload_reader.emplace(host.make_reader<cdpr_PayloadEstimate>());
          waitset.attach(*payload_reader, kFollowerToken);
          break;
      }
    }
  }

  const Pose pose = options.start_pose ? pose_from_xyz_rpy(*options.start_pose) : cell.home;
  const StartState start = start_state(plant, load, pose, options.start_motors, options.empty_stands);
  if ((pose.position.array() < cell.workspace.min.array()).any() ||
      (pose.position.array() > cell.workspace.max.array()).any()) {
    spdlog::warn("sim: start pose ({:.3f}, {:.3f}, {:.3f}) m is outside the workspace box of cell {}", pose.position.x(),
                 pose.position.y(), pose.position.z(), cell.name);
  }
  plant.reset(start.initial);
  absent_plates = start.initial.absent_plates;
  start_plate_attached = !load.plate_id.empty();

  // The cycle-0 sample: the plant at rest in its start state (no step yet).
  output.cycle = 0;
  output.q = plant.motor_angles();
  if (cell.simulation.encoder_resolution > 0.0) {
    const double r = cell.simulation.encoder_resolution;
    for (int i = 0; i < kCableCount; ++i) output.q(i) = r * std::round(output.q(i) / r);
  }
  output.qdot = plant.motor_speeds();
  output.measured_torque.setZero();
  output.brake_engaged.fill(true);
  if (cell.force_sensors.present) output.sensor_tension = plant.tensions();
  output.truth.pose = plant.pose();
  output.truth.twist = plant.twist();
  output.truth.tension = plant.tensions();
  output.truth.body = plant.body();
  output.truth.payload_mass = plant.body().mass - cell.platform.mass;

  const Vec3 at = plant.pose().position;
  spdlog::info("sim: cell {} at {} Hz, mode {}, load \"{}\"{}, start pose ({:.4f}, {:.4f}, {:.4f}) m, motors {} "
               "(platform at ({:.4f}, {:.4f}, {:.4f}) m), total mass {:.1f} kg, start tensions {:.1f} .. {:.1f} N, "
               "require-safety {}",
               cell.name, cell.control.rate, to_string(options.mode), load.name,
               load.plate_id.empty() ? "" : " (plate " + load.plate_id + ")", pose.position.x(), pose.position.y(),
               pose.position.z(), to_string(options.start_motors), at.x(), at.y(), at.z(), plant.body().mass,
               start.tensions.minCoeff(), start.tensions.maxCoeff(), options.require_safety);
  if (!start.support_plate.empty()) {
    spdlog::info("sim: the sagged platform sits on plate {}, which carries {:.1f} N", start.support_plate,
                 start.support_force);
  }
}

void SimService::Impl::drain_commands() noexcept {
  for (;;) {
    const dds::TakeResult result = command_reader.take_all(command_buffer);
    for (std::size_t i = 0; i < result.count; ++i) {
      const cdpr_DriveCommand& command = command_buffer[i];
      if (command.cycle > cycle) {
        if (future_commands++ < 5) {
          spdlog::warn("sim: DriveCommand answers cycle {} but the drive is at cycle {}: ignored", command.cycle, cycle);
        }
        continue;
      }
      if (newest_command && command.cycle < newest_command->cycle) continue;  // older than what we have
      newest_command = CommandSample{command.cycle, command.enable};
      for (int j = 0; j < kCableCount; ++j) command_torque(j) = command.torque[j];
    }
    if (result.count < command_buffer.size()) return;
  }
}

// Reads (does not take) the commands that arrived: drain_commands still takes every one.
void SimService::Impl::on_command_available() noexcept {
  if (!latency_listening.load(std::memory_order_acquire)) return;
  const std::int64_t now = runtime::monotonic_now_ns();
  const dds::TakeResult result = command_reader.read_unread(latency_buffer);
  for (std::size_t i = 0; i < result.count; ++i) latency_log->arrived(latency_buffer[i].cycle, now);
}

void SimService::Impl::take_safety_state() {
  dds::SampleInfo info;
  if (safety_reader.take_latest(safety_sample, &info).count > 0) {
    const bool first = !safety.has_value();
    const SafetyPermission permission = permission_of(safety_sample->state);
    if (first || permission != safety->permission) {
      spdlog::info("sim: SafetyState {} (seq {})", static_cast<int>(safety_sample->state), safety_sample->seq);
    }
    safety = SafetySample{permission, runtime::monotonic_now_ns(), cycle};
    for (FollowerTrack& f : followers) {
      if (f.kind == LockstepFollower::kSafety) f.newest = std::max(f.newest.value_or(0), safety_sample->cycle);
    }
  }
}

void SimService::Impl::poll_followers() {
  for (FollowerTrack& f : followers) {
    switch (f.kind) {
      case LockstepFollower::kSetpoint:
        while (setpoint_reader->take_latest(setpoint_sample).count > 0) {
          f.newest = std::max(f.newest.value_or(0), setpoint_sample.cycle);
        }
        break;
      case LockstepFollower::kSafety: take_safety_state(); break;
      case LockstepFollower::kPayload:
        while (payload_reader->take_latest(payload_sample).count > 0) {
          f.newest = std::max(f.newest.value_or(0), payload_sample.cycle);
        }
        break;
    }
  }
}

void SimService::Impl::wait_for_followers(std::uint64_t k, const PacedSchedule* schedule) {
  const std::int64_t bound_ns = std::chrono::nanoseconds(schedule != nullptr ? options.paced_bound
                                                                             : options.lockstep_follow_timeout)
                                    .count();
  std::array<dds::WaitSet::Token, 3> fired{};
  for (FollowerTrack& f : followers) {
    poll_followers();
    const bool within = f.newest && *f.newest + kFollowerWindowCycles >= k;
    if (within != f.following) {
      if (within) {
        spdlog::info("sim: lockstep follows {} from cycle {}", to_string(f.kind), k);
      } else if (f.newest) {
        spdlog::warn("sim: lockstep no longer waits for {}: newest output for cycle {}, drive at cycle {}",
                     to_string(f.kind), *f.newest, k);
      }
      f.following = within;
    }
    if (!within || *f.newest >= k) {
      f.lagging = false;
      continue;
    }
    const std::int64_t now = runtime::monotonic_now_ns();
    const std::int64_t timeout_ns =
        schedule != nullptr && f.lagging ? std::max<std::int64_t>(0, schedule->due_ns() - now) : bound_ns;
    const std::int64_t deadline = now + timeout_ns;
    for (;;) {
      poll_followers();
      if (*f.newest >= k) {
        f.lagging = false;
        break;
      }
      if (host.stop_requested()) break;
      const std::int64_t remaining = deadline - runtime::monotonic_now_ns();
      if (remaining <= 0) {
        if (!f.lagging && f.timeouts++ < 5) {
          spdlog::warn("sim: {} waited {} ms for {} of cycle {} (newest {}): stepping on", to_string(options.mode),
                       timeout_ns / 1'000'000, to_string(f.kind), k, *f.newest);
        }
        f.lagging = schedule != nullptr;
        break;
      }
      (void)waitset.wait(std::chrono::nanoseconds(remaining), fired);
    }
  }
}

void SimService::Impl::drain_other_inputs() {
  // SafetyState: the newest one.
  take_safety_state();
  // IoCommand: in order.
  for (;;) {
    const dds::TakeResult result = io_command_reader.take_all(io_buffer);
    for (std::size_t i = 0; i < result.count; ++i) {
      const cdpr_IoCommand& command = io_buffer[i];
      if ((command.apply_mask & cdpr_IO_APPLY_MAGNETS) != 0) {
        const std::size_t count = std::min<std::size_t>({command.magnet_count, cdpr_MAX_MAGNETS, cell.magnets.size()});
        for (std::size_t k = 0; k < count; ++k) io.magnets[k] = command.magnet_on[k];
      }
      if ((command.apply_mask & cdpr_IO_APPLY_WATER_JET) != 0) io.water_jet = command.water_jet_on;
      if ((command.apply_mask & cdpr_IO_APPLY_TOOL_AXIS) != 0 && std::isfinite(command.tool_axis_target)) {
        io.tool_axis_target = command.tool_axis_target;
      }
      spdlog::debug("sim: IoCommand {} applied at cycle {}", command.request_id, cycle);
    }
    if (result.count < io_buffer.size()) break;
  }
  // SimCommand: fault injection.
  for (;;) {
    const dds::TakeResult result = sim_command_reader.take_all(sim_buffer);
    for (std::size_t i = 0; i < result.count; ++i) {
      const FaultRequestResult applied = faults.apply(sim_buffer[i], cycle, plant.pose().rotation);
      if (applied.accepted) {
        spdlog::warn("sim: SimCommand {} at cycle {}: {}", sim_buffer[i].request_id, cycle, applied.message);
      } else {
        spdlog::error("sim: SimCommand {} rejected: {}", sim_buffer[i].request_id, applied.message);
      }
    }
    if (result.count < sim_buffer.size()) break;
  }
}

bool SimService::Impl::wait_for_answer(std::uint64_t answered_cycle, std::int64_t timeout_ns) {
  const std::int64_t deadline = runtime::monotonic_now_ns() + timeout_ns;
  std::array<dds::WaitSet::Token, 2> fired{};
  for (;;) {
    drain_commands();
    if (!followers.empty()) poll_followers();  // their readers share the wait set
    if (newest_command && newest_command->cycle == answered_cycle) return true;
    if (host.stop_requested()) return false;
    const std::int64_t remaining = deadline - runtime::monotonic_now_ns();
    if (remaining <= 0) return false;
    (void)waitset.wait(std::chrono::nanoseconds(remaining), fired);
  }
}

void SimService::Impl::drop_start_plate() {
  if (!start_plate_attached) return;
  if (plant.attached_plate() >= 0) {
    // A plate picked by the magnets is dropped by the plant itself; keep the start plate.
    return;
  }
  // The plant has no payload setter: restart it from its current state without the payload
  // (faults are re-applied every step; the push ramp restarts).
  PlantInitialState state;
  state.pose = plant.pose();
  state.twist = plant.twist();
  state.motor_angles = plant.motor_angles();
  state.motor_speeds = plant.motor_speeds();
  state.payload = MassProperties{};
  state.absent_plates = absent_plates;  // the dropped plate does not go back to its stand
  state.brakes_engaged = output.brake_engaged[0];
  state.tool_axis_position = output.truth.tool_axis_position;
  plant.reset(state);
  start_plate_attached = false;
  spdlog::warn("sim: plate {} attached at start dropped at cycle {}", load.plate_id, cycle);
}

void SimService::Impl::update_lifecycle(const DriveSupervisorOutput& out) {
  const LifecycleState state = host.state();
  if (state != LifecycleState::ready && state != LifecycleState::active) return;
  if (out.command_fresh && state == LifecycleState::ready) {
    host.set_state(LifecycleState::active);
  } else if (!out.command_fresh && state == LifecycleState::active) {
    host.set_state(LifecycleState::ready, std::string("no fresh DriveCommand: ") +
                                              (out.mode == DriveMode::kTripped ? to_string(out.cause) : "drives disabled"));
  }
}

void SimService::Impl::do_cycle(bool forced_stop) {
  const std::int64_t begin = runtime::monotonic_now_ns();
  if (!forced_stop) drain_other_inputs();
  faults.update(cycle);
  if (faults.take_plate_drop_request()) drop_start_plate();

  DriveSupervisorInput sup;
  sup.cycle = cycle;
  sup.now_ns = begin;
  sup.command = newest_command;
  sup.safety = safety;
  const DriveSupervisorOutput& out = supervisor.update(sup);
  if (out.tripped_now && !forced_stop) {
    spdlog::warn("sim: STO at cycle {}: {} (newest DriveCommand answers cycle {})", cycle, to_string(out.cause),
                 newest_command ? static_cast<long long>(newest_command->cycle) : -1LL);
  }
  if (!forced_stop) update_lifecycle(out);

  input.enable = out.enable && !forced_stop && !plant_failed;
  input.sto = out.sto || forced_stop || plant_failed;
  input.brake = forced_stop || plant_failed;
  input.torque = input.enable ? command_torque : CableVector::Zero();
  input.io = io;
  input.faults = faults.faults();

  if (!plant_failed) {
    const StepResult result = plant.step(input, output);
    if (result != StepResult::kOk) {
      plant_failed = true;
      output.brake_engaged.fill(true);
      spdlog::error("sim: physics failed at cycle {}: {}", cycle, to_string(result));
      if (host.state() != LifecycleState::fault && host.state() != LifecycleState::stopping) {
        host.set_state(LifecycleState::fault, std::string("physics failed at cycle ") + std::to_string(cycle) + ": " +
                                                  to_string(result));
      }
    }
  }
  ++cycle;
  output.cycle = cycle;
  output.sto = input.sto;
  publish();
  const std::int64_t compute = runtime::monotonic_now_ns() - begin;
  host.statistics().record(std::chrono::nanoseconds(compute), compute > period_ns);
  host.set_last_cycle(cycle);
}

void SimService::Impl::publish() {
  const DriveSupervisorOutput& out = supervisor.output();
  const std::int64_t stamp = static_cast<std::int64_t>(cycle) * period_ns;
  const PlantTruth& t = output.truth;

  // SimTruth.
  truth.cycle = cycle;
  for (int a = 0; a < 3; ++a) truth.position[a] = t.pose.position(a);
  const Eigen::Quaterniond q(t.pose.rotation);
  truth.orientation[cdpr_QUATERNION_W] = q.w();
  truth.orientation[cdpr_QUATERNION_X] = q.x();
  truth.orientation[cdpr_QUATERNION_Y] = q.y();
  truth.orientation[cdpr_QUATERNION_Z] = q.z();
  for (int a = 0; a < 6; ++a) truth.twist[a] = t.twist(a);
  copy_vector(t.tension, truth.tension);
  for (std::size_t i = 0; i < kCableCount; ++i) truth.slack[i] = t.slack[i];
  const MassProperties& body = t.body;
  const double payload_mass = body.mass - cell.platform.mass;
  truth.payload_mass = payload_mass;
  const Vec3 payload_com = std::abs(payload_mass) > 1e-9
                               ? Vec3((body.mass * body.center_of_mass - cell.platform.mass * cell.platform.center_of_mass) /
                                      payload_mass)
                               : Vec3::Zero();
  for (int a = 0; a < 3; ++a) truth.payload_center_of_mass[a] = payload_com(a);
  std::memset(truth.attached_plate_id, 0, sizeof truth.attached_plate_id);
  const char* plate_id = nullptr;
  if (t.attached_plate >= 0) {
    plate_id = cell.plates[static_cast<std::size_t>(t.attached_plate)].id.c_str();
  } else if (start_plate_attached) {
    plate_id = load.plate_id.c_str();
  }
  if (plate_id != nullptr) std::strncpy(truth.attached_plate_id, plate_id, sizeof truth.attached_plate_id - 1);
  (void)truth_writer.write(truth);

  // CableTension.
  if (tension_writer && output.sensor_tension) {
    tension.cycle = cycle;
    tension.stamp_ns = stamp;
    copy_vector(*output.sensor_tension, tension.t);
    for (std::size_t i = 0; i < kCableCount; ++i) {
      tension.sensor_status[i] = output.sensor_over_range[i] ? cdpr_SENSOR_OUT_OF_RANGE : cdpr_SENSOR_OK;
    }
    (void)tension_writer->write(tension);
  }

  // IoState, on change.
  io_state.unit = 0;
  io_state.cycle = cycle;
  io_state.magnet_count = static_cast<std::uint8_t>(std::min<std::size_t>(cell.magnets.size(), cdpr_MAX_MAGNETS));
  std::uint32_t holding = 0;
  if (t.attached_plate >= 0) holding = plant.plates()[static_cast<std::size_t>(t.attached_plate)].holding_magnets;
  for (std::size_t k = 0; k < cdpr_MAX_MAGNETS; ++k) {
    const bool on = k < io_state.magnet_count && (cycle == 0 ? io.magnets[k] : t.magnets[k]);
    io_state.magnet_on[k] = on;
    io_state.magnet_holding[k] = on && ((holding >> k) & 1U) != 0;
  }
  io_state.water_jet_on = cell.water_jet.present && t.water_jet;
  io_state.water_jet_pressure = io_state.water_jet_on ? cell.water_jet.pressure : 0.0;
  io_state.tool_axis_position = t.tool_axis_position;
  io_state.tool_axis_target = cell.tool_axis.present ? std::clamp(io.tool_axis_target, 0.0, cell.tool_axis.stroke) : 0.0;
  io_state.tool_axis_moving = t.tool_axis_moving;
  if (!io_state_published || !same_io(io_state, last_io_state)) {
    if (io_state_writer.write(io_state) == dds::WriteResult::ok) {
      last_io_state = io_state;
      io_state_published = true;
    }
  }

  // DriveState last: once a reader has it, the other samples of the cycle were written.
  drive_state.cycle = cycle;
  drive_state.stamp_ns = stamp;
  drive_state.period_ns = static_cast<std::uint32_t>(period_ns);
  copy_vector(output.q, drive_state.q);
  copy_vector(output.qdot, drive_state.qdot);
  copy_vector(output.measured_torque, drive_state.torque_measured);
  for (std::size_t i = 0; i < kCableCount; ++i) {
    const bool motor_fault = input.faults.motor_fault[i] && cycle > 0;
    drive_state.brake_engaged[i] = output.brake_engaged[i];
    drive_state.enabled[i] = cycle > 0 && input.enable && !input.sto && !motor_fault;
    std::uint32_t bits = cycle > 0 ? out.fault_bits : 0U;
    if (motor_fault || output.drive_fault[i]) bits |= cdpr_DRIVE_FAULT_MOTOR;
    if (output.torque_saturated[i]) bits |= cdpr_DRIVE_FAULT_OVERCURRENT;
    drive_state.drive_fault[i] = bits;
  }
  drive_state.sto = cycle > 0 ? input.sto : false;
  if (latency_log) latency_log->sent(cycle, runtime::monotonic_now_ns());
  (void)drive_state_writer.write(drive_state);
}

void SimService::Impl::wait_for_first_command() {
  // Start: hold cycle 0 until the first command, bounded.
  const std::int64_t start = runtime::monotonic_now_ns();
  const std::int64_t start_deadline = start + std::chrono::nanoseconds(options.lockstep_start_timeout).count();
  bool answered = false;
  while (!host.stop_requested()) {
    const std::int64_t now = runtime::monotonic_now_ns();
    if (now >= start_deadline) break;
    if (wait_for_answer(0, std::min(kStartRepublishNs, start_deadline - now))) {
      answered = true;
      break;
    }
    publish();  // cycle 0 again, for late joiners
  }
  if (!answered && !host.stop_requested()) {
    spdlog::warn("sim: no DriveCommand within {} ms at cycle 0: running on with drives disabled",
                 options.lockstep_start_timeout.count());
  }
}

void SimService::Impl::run_lockstep() {
  wait_for_first_command();
  const std::int64_t commanded_timeout = std::chrono::nanoseconds(options.lockstep_timeout).count();
  while (!host.stop_requested()) {
    if (cycle > 0) {
      const bool commanding = supervisor.armed() && supervisor.output().command_fresh;
      const bool got = wait_for_answer(cycle, commanding ? commanded_timeout : period_ns);
      if (host.stop_requested()) break;
      if (!got && supervisor.armed()) {
        ++missed_commands;
        if (!missing_streak) {
          spdlog::warn("sim: no DriveCommand answering cycle {} within {} ms (missed command)", cycle,
                       (commanding ? commanded_timeout : period_ns) / 1'000'000.0);
        }
      }
      missing_streak = !got;
      if (!followers.empty()) wait_for_followers(cycle);
    }
    do_cycle(false);
  }
}

void SimService::Impl::report_pacing(const PacedSchedule& schedule) {
  const PacedFigures& f = schedule.figures();
  host.set_pacing(runtime::PacingStatus{
      .realtime_factor = f.realtime_factor, .longest_stall_ns = f.longest_stall_ns, .stalls = f.stalls});
}

void SimService::Impl::run_paced() {
  wait_for_first_command();
  const std::int64_t bound_ns = std::chrono::nanoseconds(options.paced_bound).count();
  PacedSchedule schedule({.period_ns = period_ns}, runtime::monotonic_now_ns());
  while (!host.stop_requested()) {
    if (cycle > 0) {
      // The answer to the cycle just published: at most the bound while a controller commands and
      // answered the previous cycle; during a streak of missed answers (or with no controller),
      // until the due time only, so the drives' watchdog counts the unanswered cycles at the pace
      // of the wall clock.
      const bool commanding = supervisor.armed() && supervisor.output().command_fresh && !missing_streak;
      const std::int64_t now = runtime::monotonic_now_ns();
      const std::int64_t timeout = commanding ? bound_ns : std::max<std::int64_t>(0, schedule.due_ns() - now);
      const bool got = wait_for_answer(cycle, timeout);
      if (host.stop_requested()) break;
      if (!got && supervisor.armed()) {
        ++missed_commands;
        if (!missing_streak) {
          spdlog::warn("sim: no DriveCommand answering cycle {} within {} ms (missed command)", cycle, timeout / 1e6);
        }
      }
      missing_streak = !got;
      if (!followers.empty()) wait_for_followers(cycle, &schedule);
    }
    runtime::sleep_until_ns(schedule.due_ns());
    const PacedStart start = schedule.start_cycle(runtime::monotonic_now_ns());
    if (start.shifted && (schedule.figures().stalls <= 5 || schedule.figures().stalls % 100 == 0)) {
      spdlog::info("sim: cycle {} started {:.1f} ms late: the cell waited (schedule shifted; {} stalls so far)", cycle,
                   start.lateness_ns / 1e6, schedule.figures().stalls);
    }
    if (start.shifted || cycle % 100 == 0) report_pacing(schedule);
    do_cycle(false);
  }
  report_pacing(schedule);
  const PacedFigures& f = schedule.figures();
  spdlog::info("sim: paced run: {} cycles, {} stalls (longest {:.1f} ms, {:.1f} s in all), real-time factor {:.3f}",
               f.cycles, f.stalls, f.longest_stall_ns / 1e6, f.stalled_ns / 1e9, f.overall_realtime_factor);
}

void SimService::Impl::run_realtime() {
  runtime::PeriodicTimer timer{std::chrono::nanoseconds(period_ns)};
  std::uint64_t offset = 0;  // cycles the drive clock slipped behind the timer
  while (!host.stop_requested()) {
    const runtime::Tick tick = timer.wait_next();
    const std::uint64_t due = tick.index + 1 - offset;
    std::uint64_t steps = 0;
    while (cycle < due && steps < kMaxCatchUp && !host.stop_requested()) {
      drain_commands();
      do_cycle(false);
      ++steps;
    }
    if (cycle < due) {
      offset += due - cycle;
      slipped_cycles += due - cycle;
      spdlog::warn("sim: realtime overrun: drive clock slipped {} cycles (total {})", due - cycle, slipped_cycles);
    }
  }
}

void SimService::Impl::shutdown_safely() {
  // STO, brakes requested; run until the brakes hold (brake delay) and publish the final state.
  const auto cycles =
      static_cast<std::uint64_t>(std::ceil(cell.stop.brake_delay * cell.control.rate - 1e-9)) + 2;
  for (std::uint64_t n = 0; n < cycles; ++n) do_cycle(true);
  if (!drive_state_writer.wait_for_acknowledgments(kFinalDelivery)) {
    spdlog::debug("sim: final DriveState not acknowledged by every reader");
  }
  std::string follower_timeouts;
  for (const FollowerTrack& f : followers) {
    follower_timeouts += fmt::format(", {} {} follower timeouts", f.timeouts, to_string(f.kind));
  }
  spdlog::info("sim: stopped at cycle {}: STO, brakes engaged; {} missed commands, {} commands for future cycles, "
               "{} slipped cycles, {} STO trips{}",
               cycle, missed_commands, future_commands, slipped_cycles, supervisor.trips(), follower_timeouts);
}

int SimService::Impl::run() {
  publish();  // cycle 0: the start state, brakes engaged, drives disabled
  host.set_state(LifecycleState::ready);
  switch (options.mode) {
    case SimMode::kLockstep: run_lockstep(); break;
    case SimMode::kPaced: run_paced(); break;
    case SimMode::kRealtime: run_realtime(); break;
  }
  shutdown_safely();
  if (latency_log) {
    latency_listening.store(false, std::memory_order_release);
    try {
      latency_log->write(options.command_latency_file);
      spdlog::info("sim: {} command latencies written to {}", latency_log->samples().size(),
                   options.command_latency_file);
    } catch (const std::exception& e) {
      spdlog::error("sim: {}", e.what());
    }
  }
  return host.finish();
}

SimService::SimService(SimServiceSettings settings) : impl_(std::make_unique<Impl>(std::move(settings))) {}
SimService::~SimService() = default;
int SimService::run() { return impl_->run(); }
void SimService::request_stop() noexcept { impl_->host.request_stop(); }
const Plant& SimService::plant() const noexcept { return impl_->plant; }
runtime::ServiceHost& SimService::host() noexcept { return impl_->host; }

}  // namespace cdpr::sim
