#include "cdpr/gateway_dds/dds_cell_bridge.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <span>
#include <thread>
#include <type_traits>
#include <variant>

#include "cdpr/gateway_dds/cell_messages.hpp"
#include "cdpr/foxglove/cell_scene.hpp"
#include "cdpr/gateway_dds/snapshot_assembler.hpp"
#include "cdpr/runtime/calibration/manual_calibration_client.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"

namespace cdpr::gateway_dds {

namespace dds = runtime::dds;
using gateway::CommandResult;
using gateway::CommandStatus;
using gateway::OperatorCommand;

namespace {

using Clock = std::chrono::steady_clock;

constexpr dds::WaitSet::Token kStopToken = 1;
constexpr std::chrono::milliseconds kSafetyStale{1000};  // SafetyState older than this: unknown
constexpr std::size_t kPartEventBatch = 16;
constexpr std::size_t kLogLineBatch = 32;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

void copy_bounded(char* out, std::size_t capacity, std::string_view text) {
  const std::size_t n = std::min(text.size(), capacity - 1);
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

std::string program_stamp_text(const std::string& name) { return name.empty() ? std::string("(unnamed)") : name; }

}  // namespace

struct DdsCellBridge::Impl {
  explicit Impl(DdsBridgeOptions opts);

  void start(gateway::CellDataSink& sink);
  void stop();
  CommandResult submit(const OperatorCommand& command);
  void publish_audit(const gateway::AuditRecord& record);

  // Bridge thread.
  void run();
  void take_inputs();
  void publish_program_of_status();
  // Planner thread.
  void plan_loop();
  void queue_plan(const std::string& name, const std::string& text, bool builtin);

  // Commands.
  std::optional<CommandResult> unavailable(const dds::WriterBase& writer, std::string_view service,
                                           bool needs_cell) const;
  CommandResult teleop(const OperatorCommand& command, const hmi::TeleopInput& input);
  CommandResult magnet(const hmi::MagnetCommand& input);
  CommandResult program(const OperatorCommand& command, const hmi::ProgramCommand& input);
  CommandResult safety(const OperatorCommand& command, const hmi::SafetyCommand& input);
  CommandResult io(const hmi::IoCommand& input);
  CommandResult calibration(const OperatorCommand& command, const hmi::CalibrationCommand& input);
  // Bridge thread: one step of the running manual calibration (manual_calibration_client.hpp).
  void step_calibration();
  CommandResult write_motion(cdpr_MotionRequestKind kind, const std::string& operator_id,
                             std::string_view program_name = {}, std::string_view program_text = {},
                             const Pose* target = nullptr, std::uint64_t* request_id = nullptr);
  // A TELEOP_ON that cdpr-trajectory refused (MotionStatus answer) is sent again with the next
  // dead-man input: e.g. after a lease timeout the operator's next input comes while the cell is
  // still decelerating from the stop, or before the new TeleopCommand has arrived.
  void check_teleop_answer(const cdpr_MotionStatus& status);
  std::uint64_t next_request_id() { return request_id_.fetch_add(1); }

  DdsBridgeOptions options;
  CellModel cell;
  runtime::ServiceHost host;
  dds::Reader<cdpr_DriveState> drive_reader;
  dds::Reader<cdpr_CableTension> tension_reader;
  dds::Reader<cdpr_PlatformSetpoint> setpoint_reader;
  dds::Reader<cdpr_PoseEstimate> pose_reader;
  dds::Reader<cdpr_PayloadEstimate> payload_reader;
  dds::Reader<cdpr_ControlStatus> control_reader;
  dds::Reader<cdpr_SafetyState> safety_reader;
  dds::Reader<cdpr_MotionStatus> motion_reader;
  dds::Reader<cdpr_IoState> io_reader;
  dds::Reader<cdpr_SimTruth> truth_reader;
  dds::Reader<cdpr_PartEvent> part_reader;
  dds::Reader<cdpr_LogLine> log_reader;                   // every service's log lines -> /log
  dds::Reader<cdpr_ServiceStatus> service_status_reader;  // the simulated drives' pacing figures
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> service_statuses;
  dds::Writer<cdpr_MotionRequest> motion_writer;
  dds::Writer<cdpr_TeleopCommand> teleop_writer;
  dds::Writer<cdpr_IoCommand> io_writer;
  dds::Writer<cdpr_SafetyRequest> safety_writer;
  dds::Writer<cdpr_CalibrationTorque> calibration_writer;
  dds::Writer<cdpr_AuditRecord> audit_writer;
  std::atomic<bool> audit_write_failed{false};      // logged once
  dds::WaitSet waitset;
  SnapshotAssembler assembler;

  std::atomic<gateway::CellDataSink*> sink{nullptr};
  std::atomic<bool> running{false};
  std::atomic<std::int64_t> last_drive_ns{0};  // [ns] steady clock of the last DriveState, 0 = none
  std::atomic<std::uint64_t> request_id_{1};
  std::atomic<bool> inputs_ready{false};            // DriveState and ControlStatus seen (calibration)
  std::thread worker;

  // Bridge-thread state.
  CellInputs inputs;
  dds::OwnedSample<cdpr_SafetyState> safety_sample;
  Clock::time_point safety_received{};
  bool have_safety = false;
  dds::OwnedSample<cdpr_MotionStatus> motion_sample;
  bool have_motion = false;
  bool active = false;
  hmi::CellSnapshot snapshot;
  std::array<dds::OwnedSample<cdpr_PartEvent>, kPartEventBatch> part_events;
  std::array<cdpr_LogLine, kLogLineBatch> log_lines{};

  // Shared between the bridge thread and submit().
  mutable std::mutex state_mutex;
  std::array<bool, cdpr_MAX_MAGNETS> magnets_on{};  // last reported (IoState) or commanded
  std::optional<Pose> motion_target;
  bool motion_homing = false;
  std::optional<Pose> shown_pose;                   // last displayed pose (planning start)
  std::string known_program;                        // last program name published on /cell/program

  std::mutex teleop_mutex;                          // serializes teleop inputs
  std::optional<std::uint64_t> teleop_session;      // session whose TELEOP_ON was sent
  std::uint64_t teleop_on_request = 0;              // request id of that TELEOP_ON (0: none)
  // The TeleopCommand stream: the last sample written, repeated by the bridge thread while its
  // dead-man is held and its HMI input is younger than options.teleop_hold (teleop_mutex).
  cdpr_TeleopCommand teleop_last{};
  bool teleop_repeat = false;
  Clock::time_point teleop_input_time{};            // arrival of the HMI input of teleop_last
  Clock::time_point teleop_write_time{};            // last write of teleop_last
  void repeat_teleop(Clock::time_point now);

  // Manual calibration (calibration_mutex): the run in progress, the HMI's abort, the status shown.
  std::mutex calibration_mutex;
  std::optional<runtime::ManualCalibrationClient> calibration_run;
  bool calibration_abort = false;
  int calibration_release_writes = 0;               // release() samples still to write
  hmi::CalibrationStatus calibration_status;

  // Planner.
  std::mutex plan_mutex;
  std::condition_variable plan_wake;
  struct PlanJob {
    std::string name, text;
    bool builtin = false;
    std::uint64_t generation = 0;
  };
  std::optional<PlanJob> plan_job;
  std::uint64_t plan_generation = 0;
  bool plan_stop = false;
  std::thread planner;
};

DdsCellBridge::Impl::Impl(DdsBridgeOptions opts)
    : options(std::move(opts)),
      cell(runtime::load_cell(options.service.cell_file)),
      host(runtime::ServiceHostSettings{.name = options.service_name,
                                        .options = options.service,
                                        .cell_name = cell.name,
                                        .rate_hz = cell.control.rate,
                                        .handle_signals = false}),
      drive_reader(host.make_reader<cdpr_DriveState>()),
      tension_reader(host.make_reader<cdpr_CableTension>()),
      setpoint_reader(host.make_reader<cdpr_PlatformSetpoint>()),
      pose_reader(host.make_reader<cdpr_PoseEstimate>()),
      payload_reader(host.make_reader<cdpr_PayloadEstimate>()),
      control_reader(host.make_reader<cdpr_ControlStatus>()),
      safety_reader(host.make_reader<cdpr_SafetyState>()),
      motion_reader(host.make_reader<cdpr_MotionStatus>()),
      io_reader(host.make_reader<cdpr_IoState>()),
      truth_reader(host.make_reader<cdpr_SimTruth>()),
      part_reader(host.make_reader<cdpr_PartEvent>()),
      log_reader(host.make_reader<cdpr_LogLine>()),
      service_status_reader(host.make_reader<cdpr_ServiceStatus>()),
      motion_writer(host.make_writer<cdpr_MotionRequest>()),
      teleop_writer(host.make_writer<cdpr_TeleopCommand>()),
      io_writer(host.make_writer<cdpr_IoCommand>()),
      safety_writer(host.make_writer<cdpr_SafetyRequest>()),
      calibration_writer(host.make_writer<cdpr_CalibrationTorque>()),
      audit_writer(host.make_writer<cdpr_AuditRecord>()),
      waitset(host.participant()),
      assembler(cell, SnapshotOptions{.pose_stale_cycles = static_cast<std::uint64_t>(cell.control.rate / 2.0),
                                      .tension_stale_cycles = 25}) {
  if (!(options.snapshot_rate >= 1.0 && options.snapshot_rate <= 1000.0)) {
    throw std::invalid_argument("gateway DDS bridge: snapshot_rate = " + std::to_string(options.snapshot_rate) +
                                " Hz, expected 1 to 1000 Hz");
  }
  if (options.teleop_hold < std::chrono::milliseconds(0) || options.teleop_hold > std::chrono::milliseconds(5000)) {
    throw std::invalid_argument("gateway DDS bridge: teleop_hold = " + std::to_string(options.teleop_hold.count()) +
                                " ms, expected 0 to 5000 ms (the teleop lease timeout)");
  }
  waitset.attach(host.stop_guard(), kStopToken);
  // Unique and increasing across restarts of the gateway: start from the wall clock [us].
  request_id_.store(static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                                   std::chrono::system_clock::now().time_since_epoch())
                                                   .count()));
  spdlog::info("gateway: DDS bridge for cell {} (partition '{}'), snapshots at {} Hz", cell.name, host.partition(),
               options.snapshot_rate);
}

void DdsCellBridge::Impl::start(gateway::CellDataSink& data_sink) {
  sink.store(&data_sink);
  data_sink.publish_geometry(make_cell_geometry(cell));
  hmi::ProgramText none;
  for (const auto name : builtin_program_names()) none.add_builtin_names(std::string(name));
  data_sink.publish_program(std::move(none));
  running.store(true);
  host.set_state(runtime::LifecycleState::ready);
  worker = std::thread([this] { run(); });
  if (options.plan_programs) planner = std::thread([this] { plan_loop(); });
}

void DdsCellBridge::Impl::stop() {
  if (!running.exchange(false)) return;
  host.request_stop();  // wakes the bridge thread
  if (worker.joinable()) worker.join();
  {
    const std::lock_guard lock(plan_mutex);
    plan_stop = true;
  }
  plan_wake.notify_all();
  if (planner.joinable()) planner.join();
  sink.store(nullptr);
  host.set_state(runtime::LifecycleState::stopping);
  (void)host.finish();
}

void DdsCellBridge::Impl::take_inputs() {
  cdpr_DriveState drive{};
  if (drive_reader.take_latest(drive).count > 0) {
    inputs.drive = drive;
    last_drive_ns.store(now_ns());
    host.set_last_cycle(drive.cycle);
  }
  cdpr_CableTension tension{};
  if (tension_reader.take_latest(tension).count > 0) inputs.tension = tension;
  cdpr_PlatformSetpoint setpoint{};
  if (setpoint_reader.take_latest(setpoint).count > 0) inputs.setpoint = setpoint;
  cdpr_PoseEstimate pose{};
  if (pose_reader.take_latest(pose).count > 0) inputs.pose = pose;
  cdpr_PayloadEstimate payload{};
  if (payload_reader.take_latest(payload).count > 0) inputs.payload = payload;
  cdpr_ControlStatus control{};
  if (control_reader.take_latest(control).count > 0) inputs.control = control;
  cdpr_SimTruth truth{};
  if (truth_reader.take_latest(truth).count > 0) inputs.truth = truth;
  cdpr_IoState io{};
  if (io_reader.take_latest(io).count > 0) {
    inputs.io = io;
    const std::lock_guard lock(state_mutex);
    for (std::size_t m = 0; m < magnets_on.size(); ++m) magnets_on[m] = m < io.magnet_count && io.magnet_on[m];
  }
  if (safety_reader.take_latest(safety_sample).count > 0) {
    have_safety = true;
    safety_received = Clock::now();
  }
  inputs.safety = have_safety && Clock::now() - safety_received <= kSafetyStale ? safety_sample.get() : nullptr;
  if (motion_reader.take_latest(motion_sample).count > 0) {
    have_motion = true;
    publish_program_of_status();
    check_teleop_answer(*motion_sample);
  }
  inputs.motion = have_motion ? motion_sample.get() : nullptr;
  const auto statuses = service_status_reader.take_all(std::span(service_statuses));
  for (std::size_t i = 0; i < statuses.count; ++i) {
    const cdpr_ServiceStatus& status = *service_statuses[i];
    if (dds::view(status.name) != "sim" || status.realtime_factor <= 0.0) continue;
    hmi::Pacing pacing;
    pacing.set_realtime_factor(status.realtime_factor);
    pacing.set_longest_stall_ms(static_cast<double>(status.longest_stall_ns) * 1e-6);
    pacing.set_stalls(status.stalls);
    inputs.pacing = pacing;
  }
  {
    const std::lock_guard lock(state_mutex);
    inputs.motion_target = motion_target;
    inputs.motion_homing = motion_homing;
  }
}

void DdsCellBridge::Impl::check_teleop_answer(const cdpr_MotionStatus& status) {
  const std::lock_guard lock(teleop_mutex);
  if (teleop_on_request == 0 || status.last_request_id != teleop_on_request) return;
  if (!status.last_request_accepted) {
    spdlog::warn("gateway: teleop on for '{}' refused by cdpr-trajectory ({}): sent again with the next input",
                 teleop_last.operator_id, dds::view(status.last_request_reason));
    teleop_session.reset();
  }
  teleop_on_request = 0;  // answered
}

void DdsCellBridge::Impl::publish_program_of_status() {
  const std::string name(dds::view(motion_sample->program_name));
  {
    const std::lock_guard lock(state_mutex);
    if (name.empty() || name == known_program) return;
    known_program = name;
  }
  // Loaded by someone else (the cdpr tool, another gateway): we know its text only if built in.
  hmi::ProgramText program;
  program.set_stamp_ns(inputs.drive ? static_cast<std::uint64_t>(std::max<std::int64_t>(0, inputs.drive->stamp_ns)) : 0);
  program.set_name(name);
  for (const auto builtin : builtin_program_names()) program.add_builtin_names(std::string(builtin));
  const auto text = builtin_program_text(name);
  if (text) {
    program.set_text(std::string(*text));
    program.set_builtin(true);
  }
  spdlog::info("gateway: program '{}' loaded on the cell by another requester", name);
  if (auto* s = sink.load()) s->publish_program(std::move(program));
  if (text) queue_plan(name, std::string(*text), true);
}

void DdsCellBridge::Impl::run() {
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options.snapshot_rate));
  auto next = Clock::now();
  std::array<dds::WaitSet::Token, 1> fired{};
  while (running.load()) {
    const auto wait = std::max(next - Clock::now(), Clock::duration::zero());
    (void)waitset.wait(std::chrono::duration_cast<std::chrono::nanoseconds>(wait), fired);
    if (!running.load()) break;
    const auto now = Clock::now();
    if (now < next) continue;
    next = std::max(next + period, now);

    repeat_teleop(now);
    take_inputs();
    step_calibration();
    const std::int64_t last = last_drive_ns.load();
    const bool alive = last != 0 && now_ns() - last <= std::chrono::nanoseconds(options.cell_timeout).count();
    if (alive != active) {
      host.set_state(alive ? runtime::LifecycleState::active : runtime::LifecycleState::ready);
      if (alive) {
        spdlog::info("gateway: cell {} alive (DriveState cycle {})", cell.name, inputs.drive ? inputs.drive->cycle : 0);
      } else {
        spdlog::warn("gateway: no DriveState for more than {} ms: cell unavailable", options.cell_timeout.count());
      }
      active = alive;
    }

    // Part events: every sample, in order.
    for (;;) {
      const auto taken = part_reader.take_all(std::span(part_events));
      for (std::size_t i = 0; i < taken.count; ++i) {
        const cdpr_PartEvent& e = *part_events[i];
        hmi::PartEvent event;
        event.set_stamp_ns(static_cast<std::uint64_t>(std::max<std::int64_t>(0, e.stamp_ns)));
        switch (e.kind) {
          case cdpr_PART_EVENT_PICKED: event.set_kind(hmi::PART_EVENT_PICKED); break;
          case cdpr_PART_EVENT_PLACED: event.set_kind(hmi::PART_EVENT_PLACED); break;
          case cdpr_PART_EVENT_DROPPED: event.set_kind(hmi::PART_EVENT_DROPPED); break;
        }
        const std::string plate(dds::view(e.plate_id));
        const int index = plate_index(cell, plate);
        event.set_plate_id(index >= 0 ? static_cast<std::uint32_t>(index + 1) : 0);
        event.set_plate_name(plate);
        event.set_category(std::string(dds::view(e.category)));
        const double* pose6 = e.kind == cdpr_PART_EVENT_PLACED ? e.place_pose : e.pick_pose;
        Pose pose;
        pose.position = Vec3(pose6[0], pose6[1], pose6[2]);
        pose.rotation = rotation_from_rpy(pose6[3], pose6[4], pose6[5]);
        set_pose(pose, *event.mutable_pose());
        event.set_measured_mass(e.mass);
        event.set_program_line(static_cast<std::uint32_t>(std::max(0, e.program_line)));
        if (inputs.motion != nullptr) event.set_program_name(std::string(dds::view(inputs.motion->program_name)));
        if (auto* s = sink.load()) s->publish_part_event(std::move(event));
      }
      if (taken.count < part_events.size()) break;
    }

    // Log lines of every service (this gateway's own included): every sample, in order.
    for (;;) {
      const auto taken = log_reader.take_all(std::span(log_lines));
      for (std::size_t i = 0; i < taken.count; ++i) {
        const cdpr_LogLine& l = log_lines[i];
        ::foxglove::Log line;
        foxglove_scene::log_line(static_cast<std::uint64_t>(std::max<std::int64_t>(0, l.stamp_ns)),
                                 runtime::log_level_name(l.level), dds::view(l.name), dds::view(l.message),
                                 dds::view(l.file), l.line, line, l.dropped_before);
        if (auto* s = sink.load()) s->publish_log(std::move(line));
      }
      if (taken.count < log_lines.size()) break;
    }

    if (!inputs.drive) continue;
    assembler.assemble(inputs, snapshot);
    {
      const std::lock_guard lock(calibration_mutex);
      if (calibration_status.step().empty() && !calibration_status.active()) {
        snapshot.clear_calibration();
      } else {
        *snapshot.mutable_calibration() = calibration_status;
      }
    }
    if (snapshot.has_pose_estimate()) {
      const std::lock_guard lock(state_mutex);
      shown_pose = pose_of(snapshot.pose_estimate());
    }
    if (auto* s = sink.load()) s->publish_snapshot(std::move(snapshot));
  }
}

void DdsCellBridge::Impl::queue_plan(const std::string& name, const std::string& text, bool builtin) {
  if (!options.plan_programs) return;
  {
    const std::lock_guard lock(plan_mutex);
    plan_job = PlanJob{name, text, builtin, ++plan_generation};
  }
  plan_wake.notify_one();
}

void DdsCellBridge::Impl::plan_loop() {
  for (;;) {
    PlanJob job;
    {
      std::unique_lock lock(plan_mutex);
      plan_wake.wait(lock, [this] { return plan_stop || plan_job.has_value(); });
      if (plan_stop) return;
      job = std::move(*plan_job);
      plan_job.reset();
    }
    Pose start = cell.home;
    {
      const std::lock_guard lock(state_mutex);
      if (shown_pose) start = *shown_pose;
    }
    const auto t0 = Clock::now();
    PlannedPath path = plan_program_path(cell, job.name, job.text, job.builtin, start);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    {
      const std::lock_guard lock(plan_mutex);
      if (plan_stop) return;
      if (job.generation != plan_generation) continue;  // a newer program was loaded meanwhile
    }
    hmi::ProgramText program;
    program.set_name(job.name);
    program.set_text(job.text);
    program.set_builtin(job.builtin);
    for (const auto builtin : builtin_program_names()) program.add_builtin_names(std::string(builtin));
    if (path.ok) {
      *program.mutable_planned_path() = std::move(path.points);
      program.set_planned_duration(path.duration);
      spdlog::info("gateway: program '{}' planned for the path preview: {} points, {:.1f} s ({:.0f} ms)",
                   program_stamp_text(job.name), program.planned_path_size(), path.duration, ms);
    } else {
      spdlog::info("gateway: program '{}' has no path preview: {}", program_stamp_text(job.name), path.error);
    }
    if (auto* s = sink.load()) s->publish_program(std::move(program));
  }
}

std::optional<CommandResult> DdsCellBridge::Impl::unavailable(const dds::WriterBase& writer, std::string_view service,
                                                              bool needs_cell) const {
  if (!running.load()) {
    return CommandResult{CommandStatus::unavailable, "the gateway's cell bridge is not running"};
  }
  if (needs_cell) {
    const std::int64_t last = last_drive_ns.load();
    if (last == 0) return CommandResult{CommandStatus::unavailable, "no DriveState received from the cell yet"};
    const std::int64_t age_ms = (now_ns() - last) / 1000000;
    if (age_ms > options.cell_timeout.count()) {
      return CommandResult{CommandStatus::unavailable, "no DriveState from the cell for " + std::to_string(age_ms) + " ms"};
    }
  }
  if (writer.matched_readers() == 0) {
    return CommandResult{CommandStatus::unavailable,
                         "nobody reads " + writer.topic_name() + " (is cdpr-" + std::string(service) + " running?)"};
  }
  return std::nullopt;
}

CommandResult DdsCellBridge::Impl::write_motion(cdpr_MotionRequestKind kind, const std::string& operator_id,
                                                std::string_view program_name, std::string_view program_text,
                                                const Pose* target, std::uint64_t* request_id) {
  dds::OwnedSample<cdpr_MotionRequest> request;
  request->request_id = next_request_id();
  if (request_id != nullptr) *request_id = request->request_id;
  request->kind = kind;
  dds::assign_string(request->program_name, program_name);
  dds::assign_string(request->program_text, program_text);
  dds::assign_string(request->operator_id, operator_id);
  if (target != nullptr) {
    const Vec3 rpy = rpy_from_rotation(target->rotation);
    for (int i = 0; i < 3; ++i) {
      request->target_pose[i] = target->position(i);
      request->target_pose[3 + i] = rpy(i);
    }
  }
  request->speed_fraction = 0.0;
  if (motion_writer.write(*request) != dds::WriteResult::ok) {
    return {CommandStatus::unavailable, "MotionRequest write failed"};
  }
  return {};
}

CommandResult DdsCellBridge::Impl::teleop(const OperatorCommand& command, const hmi::TeleopInput& input) {
  const std::lock_guard lock(teleop_mutex);
  const std::string& name = command.issuer.identity.name;
  if (auto refused = unavailable(teleop_writer, "trajectory", true)) return *refused;
  if (input.dead_man() && teleop_session != command.issuer.session_id) {
    if (auto refused = unavailable(motion_writer, "trajectory", true)) return *refused;
    std::uint64_t id = 0;
    if (auto result = write_motion(cdpr_MOTION_REQUEST_TELEOP_ON, name, {}, {}, nullptr, &id);
        result.status != CommandStatus::accepted) {
      return result;
    }
    teleop_session = command.issuer.session_id;
    teleop_on_request = id;
    spdlog::info("gateway: teleop on for '{}'", name);
  }
  cdpr_TeleopCommand sample{};
  sample.seq = input.seq();
  for (int i = 0; i < 6 && i < input.twist_size(); ++i) sample.twist[i] = input.dead_man() ? input.twist(i) : 0.0;
  sample.dead_man = input.dead_man();
  copy_bounded(sample.operator_id, sizeof sample.operator_id, name);
  if (teleop_writer.write(sample) != dds::WriteResult::ok) {
    teleop_repeat = false;
    return {CommandStatus::unavailable, "TeleopCommand write failed"};
  }
  const auto now = Clock::now();
  teleop_last = sample;
  teleop_repeat = sample.dead_man;
  teleop_input_time = now;
  teleop_write_time = now;
  if (!input.dead_man() && teleop_session) {
    teleop_session.reset();
    teleop_on_request = 0;
    (void)write_motion(cdpr_MOTION_REQUEST_TELEOP_OFF, name);
    spdlog::info("gateway: teleop off for '{}'", name);
  }
  return {};
}

// The HMI streams its input at ~30 Hz from a browser main thread that also draws the 3D scene; a
// gap there of a few frames must not read as a dead joystick to cdpr-trajectory and cdpr-safety
// (TeleopCommand deadline 200 ms). While the dead-man is held the bridge writes the newest input
// again every period (same seq: no new input), for at most options.teleop_hold after it arrived;
// the gateway's lease timeout (CommandRouter, by default the same) releases a stale lease before
// that and sends the stop. Stale input is never extended beyond teleop_hold.
void DdsCellBridge::Impl::repeat_teleop(Clock::time_point now) {
  const std::lock_guard lock(teleop_mutex);
  if (!teleop_repeat) return;
  if (now - teleop_input_time > options.teleop_hold) {
    teleop_repeat = false;
    spdlog::warn("gateway: no teleop input from '{}' for {} ms: TeleopCommand no longer repeated", teleop_last.operator_id,
                 std::chrono::duration_cast<std::chrono::milliseconds>(now - teleop_input_time).count());
    return;
  }
  if (now - teleop_write_time < options.teleop_repeat_period) return;
  if (teleop_writer.write(teleop_last) == dds::WriteResult::ok) teleop_write_time = now;
}

CommandResult DdsCellBridge::Impl::magnet(const hmi::MagnetCommand& input) {
  if (input.index() >= std::min<std::size_t>(cell.magnets.size(), cdpr_MAX_MAGNETS)) {
    return {CommandStatus::rejected, "magnet " + std::to_string(input.index()) + " does not exist: cell " + cell.name +
                                         " has " + std::to_string(cell.magnets.size()) + " magnets"};
  }
  if (auto refused = unavailable(io_writer, "sim", true)) return *refused;
  cdpr_IoCommand sample{};
  sample.request_id = next_request_id();
  sample.apply_mask = cdpr_IO_APPLY_MAGNETS;
  sample.magnet_count = static_cast<std::uint8_t>(std::min<std::size_t>(cell.magnets.size(), cdpr_MAX_MAGNETS));
  {
    const std::lock_guard lock(state_mutex);
    magnets_on[input.index()] = input.on();
    for (std::size_t m = 0; m < sample.magnet_count; ++m) sample.magnet_on[m] = magnets_on[m];
  }
  if (io_writer.write(sample) != dds::WriteResult::ok) return {CommandStatus::unavailable, "IoCommand write failed"};
  return {};
}

CommandResult DdsCellBridge::Impl::io(const hmi::IoCommand& input) {
  cdpr_IoCommand sample{};
  sample.request_id = next_request_id();
  switch (input.action()) {
    case hmi::IO_ACTION_WATER_JET:
      if (!cell.water_jet.present) return {CommandStatus::rejected, "cell " + cell.name + " has no water jet"};
      sample.apply_mask = cdpr_IO_APPLY_WATER_JET;
      sample.water_jet_on = input.on();
      break;
    case hmi::IO_ACTION_TOOL_AXIS:
      if (!cell.tool_axis.present) return {CommandStatus::rejected, "cell " + cell.name + " has no tool axis"};
      sample.apply_mask = cdpr_IO_APPLY_TOOL_AXIS;
      sample.tool_axis_target = input.on() ? cell.tool_axis.stroke : 0.0;
      break;
    default: return {CommandStatus::rejected, "unknown I/O action"};
  }
  if (auto refused = unavailable(io_writer, "sim", true)) return *refused;
  if (io_writer.write(sample) != dds::WriteResult::ok) return {CommandStatus::unavailable, "IoCommand write failed"};
  return {};
}

CommandResult DdsCellBridge::Impl::program(const OperatorCommand& command, const hmi::ProgramCommand& input) {
  const std::string& name = command.issuer.identity.name;
  if (auto refused = unavailable(motion_writer, "trajectory", true)) return *refused;
  switch (input.action()) {
    case hmi::PROGRAM_ACTION_LOAD_TEXT:
    case hmi::PROGRAM_ACTION_LOAD_BUILTIN: {
      const bool builtin = input.action() == hmi::PROGRAM_ACTION_LOAD_BUILTIN;
      std::string text = input.program_text();
      if (builtin) {
        const auto builtin_text = builtin_program_text(input.program_name());
        if (!builtin_text) return {CommandStatus::rejected, "unknown built-in program '" + input.program_name() + "'"};
        text = std::string(*builtin_text);
      }
      auto result = write_motion(cdpr_MOTION_REQUEST_LOAD_PROGRAM, name, input.program_name(), text);
      if (result.status != CommandStatus::accepted) return result;
      {
        const std::lock_guard lock(state_mutex);
        known_program = input.program_name();
      }
      hmi::ProgramText program;
      program.set_name(input.program_name());
      program.set_text(text);
      program.set_builtin(builtin);
      for (const auto b : builtin_program_names()) program.add_builtin_names(std::string(b));
      if (auto* s = sink.load()) s->publish_program(std::move(program));
      queue_plan(input.program_name(), text, builtin);
      spdlog::info("gateway: '{}' loads program '{}' ({} bytes{})", name, input.program_name(), text.size(),
                   builtin ? ", built-in" : "");
      return {};
    }
    case hmi::PROGRAM_ACTION_START: return write_motion(cdpr_MOTION_REQUEST_START, name);
    case hmi::PROGRAM_ACTION_PAUSE: return write_motion(cdpr_MOTION_REQUEST_PAUSE, name);
    case hmi::PROGRAM_ACTION_RESUME: return write_motion(cdpr_MOTION_REQUEST_RESUME, name);
    case hmi::PROGRAM_ACTION_ABORT: return write_motion(cdpr_MOTION_REQUEST_ABORT, name);
    case hmi::PROGRAM_ACTION_HOME: {
      auto result = write_motion(cdpr_MOTION_REQUEST_HOME, name);
      if (result.status == CommandStatus::accepted) {
        const std::lock_guard lock(state_mutex);
        motion_target = cell.home;
        motion_homing = true;
      }
      return result;
    }
    case hmi::PROGRAM_ACTION_MOVE_TO: {
      const Pose target = pose_of(input.target());
      auto result = write_motion(cdpr_MOTION_REQUEST_MOVE_TO, name, {}, {}, &target);
      if (result.status == CommandStatus::accepted) {
        const std::lock_guard lock(state_mutex);
        motion_target = target;
        motion_homing = false;
      }
      return result;
    }
    default: return {CommandStatus::rejected, "unknown program action"};
  }
}

CommandResult DdsCellBridge::Impl::safety(const OperatorCommand& command, const hmi::SafetyCommand& input) {
  const bool estop = input.action() == hmi::SAFETY_ACTION_ESTOP;
  if (!estop && input.action() != hmi::SAFETY_ACTION_RESET) return {CommandStatus::rejected, "unknown safety action"};
  // The e-stop does not need a live cell: it only needs somebody to read it.
  if (auto refused = unavailable(safety_writer, "safety", !estop)) return *refused;
  dds::OwnedSample<cdpr_SafetyRequest> request;
  request->request_id = next_request_id();
  request->kind = estop ? cdpr_SAFETY_REQUEST_EMERGENCY_STOP : cdpr_SAFETY_REQUEST_RESET;
  request->category = cdpr_STOP_CATEGORY_NONE;
  const std::string& operator_name = input.operator_name().empty() ? command.issuer.identity.name : input.operator_name();
  dds::assign_string(request->operator_id, operator_name);
  dds::assign_string(request->reason, std::string(estop ? "e-stop" : "reset") + " from the HMI by '" + operator_name +
                                          "' (gateway session " + std::to_string(command.issuer.session_id) + ")");
  if (safety_writer.write(*request) != dds::WriteResult::ok) {
    spdlog::error("gateway: SafetyRequest write failed ({} by '{}')", estop ? "e-stop" : "reset", operator_name);
    return {CommandStatus::unavailable, "SafetyRequest write failed"};
  }
  spdlog::warn("gateway: {} by '{}' forwarded (request {})", estop ? "E-STOP" : "safety reset", operator_name,
               request->request_id);
  return {};
}

CommandResult DdsCellBridge::Impl::calibration(const OperatorCommand& command, const hmi::CalibrationCommand& input) {
  const std::lock_guard lock(calibration_mutex);
  if (input.action() == hmi::CALIBRATION_ACTION_ABORT) {
    if (!calibration_run) return {CommandStatus::rejected, "no manual calibration is running"};
    calibration_abort = true;
    spdlog::warn("gateway: manual calibration aborted by '{}'", command.issuer.identity.name);
    return {};
  }
  if (input.action() != hmi::CALIBRATION_ACTION_START) return {CommandStatus::rejected, "unknown calibration action"};
  if (calibration_run) return {CommandStatus::rejected, "a manual calibration is already running"};
  if (auto refused = unavailable(calibration_writer, "control", true)) return *refused;
  if (!inputs_ready.load()) return {CommandStatus::unavailable, "no DriveState and ControlStatus from the cell yet"};
  try {
    calibration_run.emplace(cell, input.torque() > 0.0 ? input.torque() : 1.0,
                            runtime::ManualCalibrationClient::new_session());
  } catch (const std::invalid_argument& error) {
    return {CommandStatus::rejected, error.what()};
  }
  calibration_abort = false;
  calibration_status.Clear();
  calibration_status.set_active(true);
  calibration_status.set_maintainer(command.issuer.identity.name);
  spdlog::warn("gateway: manual calibration started by '{}' (session {})", command.issuer.identity.name,
               calibration_run->session());
  return {};
}

void DdsCellBridge::Impl::step_calibration() {
  const std::lock_guard lock(calibration_mutex);
  inputs_ready.store(inputs.drive.has_value() && inputs.control.has_value());
  if (calibration_release_writes > 0 && calibration_run) {
    (void)calibration_writer.write(calibration_run->release());
    if (--calibration_release_writes == 0) calibration_run.reset();
    return;
  }
  if (!calibration_run || !inputs.drive || !inputs.control) return;
  const double now = 1e-9 * static_cast<double>(now_ns());
  const cdpr_CalibrationTorque& request =
      calibration_run->update(now, *inputs.drive, cell.force_sensors.present && inputs.tension ? &*inputs.tension : nullptr,
                              *inputs.control, calibration_abort);
  (void)calibration_writer.write(request);
  const auto& out = calibration_run->output();
  calibration_status.set_step(calibration::to_string(out.step));
  calibration_status.set_progress(out.progress);
  calibration_status.set_instruction(out.instruction);
  if (!calibration_run->finished()) return;
  calibration_status.set_active(false);
  calibration_release_writes = 3;  // hand the motors back to position control
  if (!calibration_run->failure().empty()) {
    calibration_status.set_failure(calibration_run->failure());
    spdlog::warn("gateway: manual calibration stopped: {}", calibration_run->failure());
    return;
  }
  const auto record = calibration_run->record();
  if (!record) return;
  calibration_status.clear_tensions();
  calibration_status.clear_home_motor_angles();
  for (int i = 0; i < kCableCount; ++i) {
    calibration_status.add_tensions((*record->calibration_tensions)(i));
    calibration_status.add_home_motor_angles((*record->home_motor_angles)(i));
  }
  if (!options.calibration_file.empty()) {
    try {
      runtime::CellCalibration file;
      if (std::filesystem::exists(options.calibration_file)) {
        file = runtime::read_calibration(options.calibration_file);
      } else {
        file.cell = cell.name;
      }
      file.calibration_tensions = record->calibration_tensions;
      file.home_motor_angles = record->home_motor_angles;
      file.method = record->method + " (HMI, " + calibration_status.maintainer() + ")";
      runtime::save_calibration(options.calibration_file, file);
      calibration_status.set_file(options.calibration_file);
      spdlog::warn("gateway: manual calibration written to {} (the services load it with --calibration)",
                   options.calibration_file);
    } catch (const std::exception& error) {
      calibration_status.set_failure(std::string("the calibration file could not be written: ") + error.what());
      spdlog::error("gateway: {}", calibration_status.failure());
    }
  }
}

CommandResult DdsCellBridge::Impl::submit(const OperatorCommand& command) {
  try {
    return std::visit(
        [&](const auto& payload) -> CommandResult {
          using T = std::decay_t<decltype(payload)>;
          if constexpr (std::is_same_v<T, hmi::TeleopInput>) {
            return teleop(command, payload);
          } else if constexpr (std::is_same_v<T, hmi::MagnetCommand>) {
            return magnet(payload);
          } else if constexpr (std::is_same_v<T, hmi::ProgramCommand>) {
            return program(command, payload);
          } else if constexpr (std::is_same_v<T, hmi::SafetyCommand>) {
            return safety(command, payload);
          } else if constexpr (std::is_same_v<T, hmi::CalibrationCommand>) {
            return calibration(command, payload);
          } else {
            static_assert(std::is_same_v<T, hmi::IoCommand>, "every OperatorCommandPayload alternative is handled");
            return io(payload);
          }
        },
        command.payload);
  } catch (const std::exception& error) {
    spdlog::error("gateway: command of '{}' failed: {}", command.issuer.identity.name, error.what());
    return {CommandStatus::unavailable, error.what()};
  }
}

void DdsCellBridge::Impl::publish_audit(const gateway::AuditRecord& record) {
  dds::OwnedSample<cdpr_AuditRecord> sample;
  sample->stamp_ns = record.stamp_ns;
  dds::assign_string(sample->time, record.time);
  dds::assign_string(sample->command, record.command);
  dds::assign_string(sample->answer, record.answer);
  dds::assign_string(sample->reason, record.reason);
  dds::assign_string(sample->detail, record.detail);
  dds::assign_string(sample->role, record.role);
  dds::assign_string(sample->name, record.name);
  dds::assign_string(sample->address, record.address);
  sample->session = record.session_id;
  if (audit_writer.write(*sample, record.stamp_ns) != dds::WriteResult::ok && !audit_write_failed.exchange(true)) {
    spdlog::error("gateway: AuditRecord write failed ({}): the audit file keeps the trail, recordings miss it",
                  record.command);
  }
}

DdsCellBridge::DdsCellBridge(DdsBridgeOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
DdsCellBridge::~DdsCellBridge() { impl_->stop(); }
void DdsCellBridge::start(gateway::CellDataSink& sink) { impl_->start(sink); }
void DdsCellBridge::stop() { impl_->stop(); }
CommandResult DdsCellBridge::submit(const OperatorCommand& command) { return impl_->submit(command); }
void DdsCellBridge::publish_audit(const gateway::AuditRecord& record) { impl_->publish_audit(record); }
const CellModel& DdsCellBridge::cell() const noexcept { return impl_->cell; }

}  // namespace cdpr::gateway_dds
