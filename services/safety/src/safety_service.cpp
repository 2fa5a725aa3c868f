#include "cdpr/safety_service/safety_service.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/safety/motor_tension_estimator.hpp"
#include "cdpr/safety/safety_state_machine.hpp"

namespace cdpr::safety_service {

namespace dds = runtime::dds;
using runtime::LifecycleState;

using Supervised = ::cdpr::SafetyService;  // the core's enumeration (the class below hides the name)

static_assert(kSafetyCauseCodeCount == static_cast<std::size_t>(cdpr_SAFETY_CAUSE_OTHER) + 1, "SafetyCauseCode mirrors the IDL");
static_assert(static_cast<int>(SafetyStateKind::kFault) == static_cast<int>(cdpr_SAFETY_FAULT), "SafetyStateKind mirrors the IDL");
static_assert(static_cast<int>(SafetyStopCategory::kSs1) == static_cast<int>(cdpr_STOP_CATEGORY_SS1), "StopCategory mirrors the IDL");
static_assert(kMaxSafetyCauses == static_cast<std::size_t>(cdpr_MAX_SAFETY_CAUSES), "cause list capacity mirrors the IDL");

namespace {

constexpr dds::WaitSet::Token kStateToken = 1;
constexpr dds::WaitSet::Token kRequestToken = 2;
constexpr dds::WaitSet::Token kStatusToken = 3;
constexpr dds::WaitSet::Token kStopToken = 4;
constexpr std::size_t kTextCapacity = 256;
constexpr std::size_t kStatusBatch = 16;
constexpr std::size_t kRequestBatch = 8;
constexpr std::chrono::milliseconds kFinalDelivery{300};
constexpr std::int64_t kServiceStatusSilentNs = 1'000'000'000;  // [ns] ServiceStatus comes every 100 ms
constexpr std::uint32_t kIgnoredFaultBits = cdpr_DRIVE_FAULT_OVERCURRENT;  // torque clamped: not a fault
constexpr std::uint32_t kWatchdogBits = cdpr_DRIVE_FAULT_COMMAND_WATCHDOG | cdpr_DRIVE_FAULT_SAFETY_WATCHDOG;

const char* const kServiceWords[kSafetyServiceCount] = {"drives", "control", "trajectory", "estimation", "gateway"};

Pose pose_of(const double (&p)[3], const double (&q)[4]) {
  Pose pose;
  pose.position = Vec3(p[0], p[1], p[2]);
  const Eigen::Quaterniond quat(q[cdpr_QUATERNION_W], q[cdpr_QUATERNION_X], q[cdpr_QUATERNION_Y], q[cdpr_QUATERNION_Z]);
  pose.rotation = quat.norm() > 0.0 ? quat.normalized().toRotationMatrix() : Mat3::Identity();
  return pose;
}

const char* request_word(cdpr_SafetyRequestKind kind) {
  switch (kind) {
    case cdpr_SAFETY_REQUEST_EMERGENCY_STOP: return "EMERGENCY_STOP";
    case cdpr_SAFETY_REQUEST_RESET: return "RESET";
    case cdpr_SAFETY_REQUEST_ACKNOWLEDGE: return "ACKNOWLEDGE";
  }
  return "UNKNOWN";
}

std::string_view safe(const char* text) { return text != nullptr ? std::string_view(text) : std::string_view(); }

}  // namespace

std::array<bool, kSafetyServiceCount> parse_services(const std::string& list) {
  std::array<bool, kSafetyServiceCount> out{};
  std::stringstream stream(list);
  std::string word;
  while (std::getline(stream, word, ',')) {
    if (word.empty()) continue;
    bool known = false;
    for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
      if (word == kServiceWords[i]) {
        out[i] = true;
        known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument("--services: '" + word +
                                  "' is not a supervised service, expected a comma-separated list of drives, "
                                  "control, trajectory, estimation, gateway");
    }
  }
  if (!out[static_cast<std::size_t>(Supervised::kDrives)]) {
    throw std::invalid_argument("--services: '" + list + "' must contain drives (DriveState is the clock)");
  }
  return out;
}

void add_safety_options(CLI::App& app, SafetyServiceOptions& options) {
  runtime::add_service_options(app, options.service);
  app.add_option("--services", options.services,
                 "supervised services, comma separated: drives,control,trajectory,estimation,gateway (default all)");
  app.add_option("--drives-service", options.drives_service, "ServiceStatus name of the drive bridge (default sim)");
  app.add_flag("--auto-reset-at-start", options.auto_reset_at_start,
               "reset the startup interlock once by itself when every supervised input is present and no cause "
               "is active (default: an operator reset is required)");
  app.add_option("--drive-state-timeout-ms", options.drive_state_timeout_ms,
                 "[ms] wall clock without DriveState that counts as DriveState lost (default 500; above the lockstep timeouts)");
  app.add_option("--heartbeat-ms", options.heartbeat_ms, "[ms] SafetyState published at least this often (default 40)");
  app.add_option("--heartbeat-cycles", options.heartbeat_cycles,
                 "[cycles] SafetyState published at least every this many drive cycles (default 25)");
  app.add_option("--wall-tolerance-ms", options.wall_tolerance_ms,
                 "[ms] a topic is late only if also not received for this long on the wall clock (default 50)");
  app.add_option("--startup-grace", options.startup_grace,
                 "[s] drive time a never-seen input is tolerated after start (default 5)");
}

void validate_options(const SafetyServiceOptions& options) {
  (void)parse_services(options.services);
  if (options.drives_service.empty()) throw std::invalid_argument("--drives-service: expected a service name");
  if (!(options.drive_state_timeout_ms >= 20 && options.drive_state_timeout_ms <= 10000)) {
    throw std::invalid_argument("--drive-state-timeout-ms: " + std::to_string(options.drive_state_timeout_ms) +
                                ", expected 20 .. 10000 ms");
  }
  if (!(options.heartbeat_ms >= 5 && options.heartbeat_ms <= 80)) {
    throw std::invalid_argument("--heartbeat-ms: " + std::to_string(options.heartbeat_ms) +
                                ", expected 5 .. 80 ms (SafetyState deadline 100 ms)");
  }
  if (!(options.heartbeat_cycles >= 1 && options.heartbeat_cycles <= 45)) {
    throw std::invalid_argument("--heartbeat-cycles: " + std::to_string(options.heartbeat_cycles) +
                                ", expected 1 .. 45 (the drives' SafetyState deadline is 50 cycles)");
  }
  if (!(options.wall_tolerance_ms >= 0 && options.wall_tolerance_ms <= 1000)) {
    throw std::invalid_argument("--wall-tolerance-ms: " + std::to_string(options.wall_tolerance_ms) +
                                ", expected 0 .. 1000 ms");
  }
  if (options.startup_grace && !(*options.startup_grace >= 0.0 && *options.startup_grace <= 600.0)) {
    throw std::invalid_argument("--startup-grace: " + std::to_string(*options.startup_grace) +
                                " s, expected 0 .. 600 s");
  }
}

namespace {

SafetyOptions machine_options(const SafetyServiceOptions& o, const CellModel& cell) {
  SafetyOptions m = SafetyOptions::from_cell(cell);
  const auto services = parse_services(o.services);
  m.service_monitored = services;
  const auto on = [&](Supervised s) { return services[static_cast<std::size_t>(s)]; };
  auto monitor = [&m](SafetyTopic t, bool v) { m.topic_monitored[static_cast<std::size_t>(t)] = v; };
  monitor(SafetyTopic::kDriveState, true);
  monitor(SafetyTopic::kCableTension, cell.force_sensors.present);
  monitor(SafetyTopic::kDriveCommand, on(Supervised::kControl));
  monitor(SafetyTopic::kPlatformSetpoint, on(Supervised::kTrajectory));
  monitor(SafetyTopic::kPayloadEstimate, on(Supervised::kEstimation) && cell.control.architecture == Architecture::kPC3);
  monitor(SafetyTopic::kTeleopCommand, true);  // only while MotionStatus says TELEOP (core)
  monitor(SafetyTopic::kPoseEstimate, false);
  monitor(SafetyTopic::kControlStatus, false);
  if (o.startup_grace) m.startup_grace = *o.startup_grace;
  m.require_reset_at_startup = true;
  if (cell.stop.profile == StopProfileKind::kFixedWindow) m.ss1_min_time = m.ss1_window;
  return m;
}

}  // namespace

struct SafetyService::Impl {
  explicit Impl(SafetyServiceOptions opts);
  int run();

  void take_services();
  // input.services from status_services, corroborated by the services' per-cycle outputs.
  void corroborate_services();
  [[nodiscard]] static std::optional<SafetyTopic> output_topic(std::size_t service);
  [[nodiscard]] bool output_on_time(std::size_t service) const;
  void on_drive_state(const cdpr_DriveState& s, std::int64_t wall_ns);
  void take_side_topics(const cdpr_DriveState& s);
  void handle_requests();
  void evaluate(bool drive_state_lost);
  void after_update();
  void publish(bool final_stop = false);
  [[nodiscard]] bool publish_due(std::int64_t wall_ns) const;
  [[nodiscard]] std::string missing_inputs() const;
  [[nodiscard]] bool inputs_present() const;
  [[nodiscard]] dds::ReaderCallbacks liveness_callbacks();
  void answer(std::uint64_t id, const char* kind, std::string_view who, const std::string& result, bool accepted);
  [[nodiscard]] std::int64_t stamp_of_cycle(std::uint64_t cycle) const;

  SafetyServiceOptions options;
  CellModel cell;
  SafetyOptions machine_opts;
  SafetyStateMachine machine;
  MotorTensionEstimator torque_tensions;     // cells without force sensors
  CableVector torque_tension = CableVector::Zero();  // [N] its last estimate
  // Liveliness changes of ServiceStatus writers, from the listener thread.
  struct LivenessEvent {
    std::uint64_t publication = 0;
    bool lost = false;
  };
  std::mutex liveness_mutex;
  std::array<LivenessEvent, 16> liveness_events{};
  std::size_t liveness_count = 0;
  runtime::ServiceHost host;
  dds::Reader<cdpr_DriveState> state_reader;
  dds::Reader<cdpr_CableTension> tension_reader;
  dds::Reader<cdpr_DriveCommand> command_reader;
  dds::Reader<cdpr_PlatformSetpoint> setpoint_reader;
  dds::Reader<cdpr_PayloadEstimate> payload_reader;
  dds::Reader<cdpr_PoseEstimate> pose_reader;
  dds::Reader<cdpr_ControlStatus> control_status_reader;
  dds::Reader<cdpr_TeleopCommand> teleop_reader;
  dds::Reader<cdpr_IoState> io_reader;
  dds::Reader<cdpr_MotionStatus> motion_reader;
  dds::Reader<cdpr_SafetyRequest> request_reader;
  dds::Reader<cdpr_ServiceStatus> status_reader;
  dds::Writer<cdpr_SafetyState> safety_writer;
  dds::WaitSet waitset;
  std::array<bool, kSafetyServiceCount> supervised{};

  // Inputs.
  SafetyInput input;
  SafetyOutput output;
  SafetyOutput previous;  // of the last logged update
  bool have_output = false;
  bool have_drive_state = false;
  cdpr_DriveState last_state{};
  std::int64_t last_drive_wall_ns = 0;
  bool drive_state_lost_reported = false;
  std::array<std::uint32_t, kCableCount> last_raw_bits{};
  std::array<std::uint64_t, kSafetyServiceCount> service_instance{};  // ServiceStatus instance handle
  std::array<bool, kSafetyServiceCount> service_known{};
  std::array<ServiceInput, kSafetyServiceCount> status_services{};  // from ServiceStatus / liveliness alone
  std::array<bool, kSafetyServiceCount> service_vouched{};  // liveliness lapsed, output on time
  // A loss that stood (liveliness lapsed and the output stopped): only a ServiceStatus sample of a
  // live writer ends it, never the output alone. A restarted process publishes its per-cycle output
  // before its first ServiceStatus (whose pid then latches the restart): vouching for it by its
  // output would clear the cause in between and let a reset through that the restart undoes.
  std::array<bool, kSafetyServiceCount> service_loss_stands{};
  // A supervised service whose ServiceStatus now comes from another process (pid): it was lost and
  // replaced, however fast (a paced cell waits up to 200 ms for an answer, and a restart can fit in
  // that): lost for the next evaluation, so its cause is latched like any other loss.
  std::array<std::int32_t, kSafetyServiceCount> service_pid{};
  std::array<bool, kSafetyServiceCount> service_restarted{};
  std::array<std::uint64_t, kSafetyServiceCount> service_writer{};    // publication handle
  std::array<std::int64_t, kSafetyServiceCount> service_status_wall_ns{};  // last ServiceStatus [ns]
  std::optional<EmergencyStopRequest> pending_estop;  // received before the first DriveState
  std::string last_answer;  // ServiceStatus.message: the answer to the last request
  std::array<std::int64_t, kSafetyTopicCount> drive_seen_ns = [] {
    std::array<std::int64_t, kSafetyTopicCount> a{};
    a.fill(kNeverSeen);
    return a;
  }();  // [ns] drive stamp of the newest sample per topic
  std::array<std::int64_t, kSafetyTopicCount> wall_seen_ns{};  // [ns] CLOCK_MONOTONIC of its arrival
  std::int64_t wall_tolerance_ns = 50'000'000;                  // [ns] --wall-tolerance-ms
  bool auto_reset_done = false;
  bool inputs_present_logged = false;

  // Samples reused every cycle.
  cdpr_CableTension tension{};
  cdpr_DriveCommand command{};
  cdpr_PlatformSetpoint setpoint{};
  cdpr_PayloadEstimate payload{};
  cdpr_PoseEstimate pose{};
  cdpr_ControlStatus control_status{};
  cdpr_TeleopCommand teleop{};
  cdpr_IoState io{};
  dds::OwnedSample<cdpr_MotionStatus> motion;
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, kStatusBatch> statuses;
  std::array<dds::SampleInfo, kStatusBatch> status_infos{};
  std::array<dds::OwnedSample<cdpr_SafetyRequest>, kRequestBatch> requests;

  // Publication.
  cdpr_SafetyState sample{};
  std::array<cdpr_SafetyCause, kMaxSafetyCauses + 1> cause_buffer{};
  std::array<std::array<char, kTextCapacity>, kMaxSafetyCauses + 1> texts{};
  std::uint64_t publications = 0;
  std::int64_t last_publish_wall_ns = 0;
  std::uint64_t last_publish_cycle = 0;
  bool force_publish = true;
};

SafetyService::Impl::Impl(SafetyServiceOptions opts)
    : options(std::move(opts)),
      cell(runtime::load_cell(options.service.cell_file)),
      machine_opts(machine_options(options, cell)),
      machine(cell, machine_opts),
      torque_tensions(cell),
      host(runtime::ServiceHostSettings{.name = "safety", .options = options.service, .cell_name = cell.name,
                                        .rate_hz = cell.control.rate}),
      state_reader(host.make_reader<cdpr_DriveState>()),
      tension_reader(host.make_reader<cdpr_CableTension>()),
      command_reader(host.make_reader<cdpr_DriveCommand>()),
      setpoint_reader(host.make_reader<cdpr_PlatformSetpoint>()),
      payload_reader(host.make_reader<cdpr_PayloadEstimate>()),
      pose_reader(host.make_reader<cdpr_PoseEstimate>()),
      control_status_reader(host.make_reader<cdpr_ControlStatus>()),
      teleop_reader(host.make_reader<cdpr_TeleopCommand>()),
      io_reader(host.make_reader<cdpr_IoState>()),
      motion_reader(host.make_reader<cdpr_MotionStatus>()),
      request_reader(host.make_reader<cdpr_SafetyRequest>()),
      status_reader(host.make_reader<cdpr_ServiceStatus>(liveness_callbacks())),
      safety_writer(host.make_writer<cdpr_SafetyState>()),
      waitset(host.participant()),
      supervised(parse_services(options.services)),
      wall_tolerance_ns(std::int64_t{options.wall_tolerance_ms} * 1'000'000) {
  waitset.attach(state_reader, kStateToken);
  waitset.attach(request_reader, kRequestToken);
  waitset.attach(status_reader, kStatusToken);
  waitset.attach(host.stop_guard(), kStopToken);
  sample.causes._buffer = cause_buffer.data();
  sample.causes._maximum = static_cast<std::uint32_t>(cause_buffer.size());
  sample.causes._release = false;
  for (std::size_t i = 0; i < cause_buffer.size(); ++i) cause_buffer[i].text = texts[i].data();

  std::string list;
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (supervised[i]) list += (list.empty() ? "" : ",") + std::string(kServiceWords[i]);
  }
  std::string topics;
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    if (machine_opts.topic_monitored[i]) {
      topics += (topics.empty() ? "" : ", ") + std::string(to_string(static_cast<SafetyTopic>(i))) + " " +
                std::to_string(std::lround(machine_opts.topic_deadline[i] * 1e3)) + " ms";
    }
  }
  spdlog::info("safety: cell {} at {} Hz; services {} (drives = ServiceStatus \"{}\"); deadlines: {} (TeleopCommand "
               "only while teleop); SS1 window {:.3f} s{}; DriveState lost after {} ms",
               cell.name, cell.control.rate, list, options.drives_service, topics, machine_opts.ss1_window,
               machine_opts.ss1_min_time > 0.0 ? " (STOPPING for the whole window)" : " (STOPPED once at rest)",
               options.drive_state_timeout_ms);
  if (options.auto_reset_at_start) {
    spdlog::info("safety: startup interlock: STOPPED, automatic reset once every supervised input is present and no "
                 "cause is active (--auto-reset-at-start)");
  } else {
    spdlog::info("safety: startup interlock: STOPPED, reset required (an operator reset once every supervised input "
                 "is present)");
  }
}

dds::ReaderCallbacks SafetyService::Impl::liveness_callbacks() {
  dds::ReaderCallbacks callbacks;
  callbacks.on_liveliness_changed = [this](const dds::LivelinessChangedStatus& st) {
    const std::lock_guard lock(liveness_mutex);
    if (liveness_count < liveness_events.size()) {
      liveness_events[liveness_count++] =
          LivenessEvent{st.last_publication, st.not_alive_count_change > 0 || st.alive_count_change < 0};
    }
  };
  return callbacks;
}

std::int64_t SafetyService::Impl::stamp_of_cycle(std::uint64_t cycle) const {
  if (cycle >= last_state.cycle) return last_state.stamp_ns;
  return last_state.stamp_ns - static_cast<std::int64_t>(last_state.cycle - cycle) * static_cast<std::int64_t>(last_state.period_ns);
}

void SafetyService::Impl::take_services() {
  for (;;) {
    const dds::TakeResult r = status_reader.take_all(statuses, status_infos);
    // take_all returns the valid samples only; the invalid ones (no writers) are seen through the
    // instance states of the valid ones and through the liveliness listener below.
    for (std::size_t k = 0; k < r.count; ++k) {
      const cdpr_ServiceStatus& st = *statuses[k];
      const std::string_view name = safe(st.name);
      int index = -1;
      if (name == options.drives_service) {
        index = static_cast<int>(Supervised::kDrives);
      } else {
        for (std::size_t i = 1; i < kSafetyServiceCount; ++i) {
          if (name == kServiceWords[i]) index = static_cast<int>(i);
        }
      }
      if (index < 0) continue;
      const auto i = static_cast<std::size_t>(index);
      ServiceInput& s = status_services[i];
      const bool was_alive = s.alive;
      const bool was_fault = s.fault;
      s.alive = status_infos[k].instance_state == dds::InstanceState::alive && st.state != cdpr_LIFECYCLE_STOPPING &&
                st.state != cdpr_LIFECYCLE_FINISHED;
      s.fault = st.state == cdpr_LIFECYCLE_FAULT;
      if (s.alive) service_loss_stands[i] = false;
      if (service_pid[i] != 0 && st.pid != 0 && st.pid != service_pid[i]) {
        service_restarted[i] = true;
        if (supervised[i]) {
          spdlog::error("safety: service {} ({}) restarted: pid {} -> {}: lost", kServiceWords[i], name, service_pid[i],
                        st.pid);
        }
      }
      if (st.pid != 0) service_pid[i] = st.pid;
      service_instance[i] = status_infos[k].instance_handle;
      service_writer[i] = status_infos[k].publication_handle;
      service_status_wall_ns[i] = runtime::monotonic_now_ns();
      service_known[i] = true;
      if (supervised[i] && (was_alive != s.alive || was_fault != s.fault)) {
        spdlog::info("safety: service {} ({}) {}{}", kServiceWords[i], name, s.alive ? "alive" : "not alive",
                     s.fault ? ", reports FAULT: " + std::string(safe(st.message)) : "");
      }
    }
    if (r.count < statuses.size()) break;
  }
  // Writers whose liveliness was lost (listener): their service is lost.
  std::array<LivenessEvent, 16> events{};
  std::size_t count = 0;
  {
    const std::lock_guard lock(liveness_mutex);
    events = liveness_events;
    count = liveness_count;
    liveness_count = 0;
  }
  for (std::size_t e = 0; e < count; ++e) {
    if (!events[e].lost) continue;
    for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
      if (service_known[i] && service_writer[i] == events[e].publication && status_services[i].alive) {
        status_services[i].alive = false;
        if (supervised[i]) spdlog::error("safety: service {}: liveliness of its ServiceStatus writer lost", kServiceWords[i]);
      }
    }
  }
  // A live writer that stopped publishing its status (published every 100 ms) is lost too.
  const std::int64_t now = runtime::monotonic_now_ns();
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (status_services[i].alive && now - service_status_wall_ns[i] > kServiceStatusSilentNs) {
      status_services[i].alive = false;
      if (supervised[i]) {
        spdlog::error("safety: service {}: no ServiceStatus for {} ms", kServiceWords[i],
                      (now - service_status_wall_ns[i]) / 1'000'000);
      }
    }
  }
  corroborate_services();
}

std::optional<SafetyTopic> SafetyService::Impl::output_topic(std::size_t service) {
  switch (static_cast<Supervised>(service)) {
    case Supervised::kDrives: return SafetyTopic::kDriveState;
    case Supervised::kControl: return SafetyTopic::kDriveCommand;
    case Supervised::kTrajectory: return SafetyTopic::kPlatformSetpoint;
    case Supervised::kEstimation: return SafetyTopic::kPayloadEstimate;
    case Supervised::kGateway: return std::nullopt;
  }
  return std::nullopt;
}

bool SafetyService::Impl::output_on_time(std::size_t service) const {
  const std::optional<SafetyTopic> topic = output_topic(service);
  if (!topic || !have_drive_state || !service_known[service]) return false;
  if (*topic == SafetyTopic::kDriveState) {
    // The clock itself: on time until it is lost (--drive-state-timeout-ms).
    const std::int64_t lost_after_ns = std::int64_t{options.drive_state_timeout_ms} * 1'000'000;
    return !drive_state_lost_reported && runtime::monotonic_now_ns() - last_drive_wall_ns < lost_after_ns;
  }
  // Age on the drive clock with the topics' wall tolerance (take_side_topics): at most one cycle,
  // i.e. the output of the previous cycle is there (lockstep: the sim waits for it; real time: it
  // arrived within the wall tolerance). A killed service's output is older when its lease expires
  // (lockstep: the sim steps on after its timeouts), so its loss is not delayed.
  const auto k = static_cast<std::size_t>(*topic);
  if (drive_seen_ns[k] == kNeverSeen) return false;
  return input.stamp_ns - input.topics[k].last_seen_ns <= static_cast<std::int64_t>(last_state.period_ns);
}

void SafetyService::Impl::corroborate_services() {
  // The one-clock rule for liveliness: a ServiceStatus liveliness loss (lease 250 ms of wall time)
  // with the service's per-cycle output still on time on the drive clock is a starved DDS thread on
  // a loaded machine, not a lost service (measured at load 15-19 on 2 cores: every service "lost"
  // at once, back within 3-90 ms). A killed or hung service has stopped its output by the time its
  // lease expires: its loss stands (output older than one cycle; the drives: DriveState lost);
  // without a per-cycle output (gateway) liveliness alone decides.
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    ServiceInput next = status_services[i];
    if (service_restarted[i]) {
      next.alive = false;  // a new process is not the one that was supervised
      service_vouched[i] = false;
      input.services[i] = next;
      continue;
    }
    const bool output_ok = output_on_time(i);
    if (!next.alive && !output_ok) service_loss_stands[i] = true;
    const bool vouched = !next.alive && output_ok && !service_loss_stands[i];
    if (vouched) next.alive = true;
    if (vouched != service_vouched[i] && supervised[i]) {
      if (vouched) {
        const std::optional<SafetyTopic> topic = output_topic(i);
        spdlog::warn("safety: service {}: ServiceStatus liveliness lapsed but its {} is on time at cycle {}: not lost",
                     kServiceWords[i], to_string(*topic), last_state.cycle);
      } else if (!next.alive) {
        spdlog::error("safety: service {}: liveliness lapsed and its output stopped at cycle {}: lost", kServiceWords[i],
                      last_state.cycle);
      }
    }
    service_vouched[i] = vouched;
    input.services[i] = next;
  }
}

void SafetyService::Impl::take_side_topics(const cdpr_DriveState& s) {
  const std::int64_t wall = runtime::monotonic_now_ns();
  auto seen = [this, wall](SafetyTopic t, std::int64_t stamp) {
    const auto k = static_cast<std::size_t>(t);
    drive_seen_ns[k] = std::max(drive_seen_ns[k], std::min(stamp, last_state.stamp_ns));
    wall_seen_ns[k] = wall;
  };
  input.tensions.reset();
  if (cell.force_sensors.present) {
    if (tension_reader.take_latest(tension).count > 0) {
      seen(SafetyTopic::kCableTension, tension.stamp_ns);
      TensionInput t;
      t.from_sensors = true;
      for (int i = 0; i < kCableCount; ++i) {
        t.t(i) = tension.t[i];
        t.status[static_cast<std::size_t>(i)] = static_cast<TensionStatus>(tension.sensor_status[i]);
      }
      input.tensions = t;
    }
  } else {
    // No force sensors: the motor model solved for the tension (friction and inertia removed,
    // motor_tension_estimator.hpp), updated with every DriveState, used while the drives hold.
    bool powered = !s.sto;
    for (int i = 0; i < kCableCount; ++i) powered = powered && s.enabled[i] && !s.brake_engaged[i];
    const MotorTensionStatus status = torque_tensions.update(s.stamp_ns, Eigen::Map<const CableVector>(s.torque_measured),
                                                             Eigen::Map<const CableVector>(s.qdot), torque_tension);
    if (powered && status == MotorTensionStatus::kOk) {
      TensionInput t;
      t.from_sensors = false;
      t.t = torque_tension;
      t.status.fill(TensionStatus::kOk);
      input.tensions = t;
    }
  }
  if (command_reader.take_latest(command).count > 0) seen(SafetyTopic::kDriveCommand, stamp_of_cycle(command.cycle));
  input.setpoint.reset();
  if (setpoint_reader.take_latest(setpoint).count > 0) {
    seen(SafetyTopic::kPlatformSetpoint, stamp_of_cycle(setpoint.cycle));
    SetpointInput sp;
    sp.pose = pose_of(setpoint.position, setpoint.orientation);
    sp.twist = Eigen::Map<const Twist>(setpoint.twist);
    input.setpoint = sp;
  }
  input.payload.reset();
  if (payload_reader.take_latest(payload).count > 0) {
    seen(SafetyTopic::kPayloadEstimate, stamp_of_cycle(payload.cycle));
    input.payload = PayloadInput{payload.mass, payload.payload_mass, static_cast<bool>(payload.valid)};
  }
  input.pose_estimate.reset();
  if (pose_reader.take_latest(pose).count > 0) {
    seen(SafetyTopic::kPoseEstimate, stamp_of_cycle(pose.cycle));
    PoseEstimateInput pe;
    pe.pose = pose_of(pose.position, pose.orientation);
    pe.valid = pose.valid;
    pe.stamp_ns = stamp_of_cycle(pose.cycle);
    input.pose_estimate = pe;
  }
  input.tda_feasible.reset();
  if (control_status_reader.take_latest(control_status).count > 0) {
    seen(SafetyTopic::kControlStatus, stamp_of_cycle(control_status.cycle));
    input.tda_feasible = static_cast<bool>(control_status.tda_feasible);
  }
  if (teleop_reader.take_latest(teleop).count > 0) seen(SafetyTopic::kTeleopCommand, last_state.stamp_ns);
  if (io_reader.take_latest(io).count > 0) {
    for (std::size_t k = 0; k < kMaxMagnets; ++k) input.magnet_on[k] = k < io.magnet_count && io.magnet_on[k];
  }
  // A topic is late only when its age exceeds the deadline on the drive clock AND it has not
  // arrived for the wall tolerance: a lockstep run faster than real time would otherwise turn
  // DDS delivery jitter into drive-clock ages (the rule of the drives' SafetyState watchdog).
  for (std::size_t k = 0; k < kSafetyTopicCount; ++k) {
    if (k == static_cast<std::size_t>(SafetyTopic::kDriveState)) continue;
    TopicInput& ti = input.topics[k];
    if (drive_seen_ns[k] == kNeverSeen) {
      ti.last_seen_ns = kNeverSeen;
    } else {
      const std::int64_t tolerance = std::max(wall_tolerance_ns, static_cast<std::int64_t>(machine_opts.topic_deadline[k] * 1e9));
      ti.last_seen_ns = wall - wall_seen_ns[k] < tolerance ? last_state.stamp_ns : drive_seen_ns[k];
    }
  }
  if (motion_reader.take_latest(motion).count > 0) {
    const bool teleop_active = motion->state == cdpr_MOTION_STATE_TELEOP;
    if (teleop_active != input.teleop_active) {
      spdlog::info("safety: teleoperation {} (TeleopCommand {}supervised)", teleop_active ? "active" : "inactive",
                   teleop_active ? "" : "no longer ");
    }
    input.teleop_active = teleop_active;
  }
}

void SafetyService::Impl::on_drive_state(const cdpr_DriveState& s, std::int64_t wall_ns) {
  last_state = s;
  last_drive_wall_ns = wall_ns;
  if (drive_state_lost_reported) {
    spdlog::info("safety: DriveState back at cycle {}", s.cycle);
    drive_state_lost_reported = false;
  }
  if (!have_drive_state) {
    have_drive_state = true;
    spdlog::info("safety: first DriveState, cycle {}", s.cycle);
    host.set_state(LifecycleState::active, last_answer);  // keeps the last answer in ServiceStatus.message
  }
  input.cycle = s.cycle;
  input.stamp_ns = s.stamp_ns;
  input.topics[static_cast<std::size_t>(SafetyTopic::kDriveState)] = TopicInput{s.stamp_ns, false};
  DriveSummary& d = input.drives;
  bool command_watchdog_edge = false;
  for (int i = 0; i < kCableCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    d.enabled[k] = s.enabled[i];
    d.brake_engaged[k] = s.brake_engaged[i];
    d.motor_speed(i) = s.qdot[i];
    const std::uint32_t raw = s.drive_fault[i];
    const std::uint32_t rising = raw & ~last_raw_bits[k];
    std::uint32_t bits = raw & ~(kIgnoredFaultBits | kWatchdogBits);
    if ((rising & cdpr_DRIVE_FAULT_COMMAND_WATCHDOG) != 0u) command_watchdog_edge = true;
    if ((rising & cdpr_DRIVE_FAULT_SAFETY_WATCHDOG) != 0u) bits |= cdpr_DRIVE_FAULT_SAFETY_WATCHDOG;
    d.fault_bits[k] = bits;
    last_raw_bits[k] = raw;
  }
  d.sto = s.sto;
  take_side_topics(s);
  if (pending_estop) {
    input.requests.emergency_stop = *pending_estop;
    pending_estop.reset();
  }
  if (command_watchdog_edge && supervised[static_cast<std::size_t>(Supervised::kControl)]) {
    input.topics[static_cast<std::size_t>(SafetyTopic::kDriveCommand)].deadline_missed = true;
  }
  evaluate(false);
  input.topics[static_cast<std::size_t>(SafetyTopic::kDriveCommand)].deadline_missed = false;
}

std::string SafetyService::Impl::missing_inputs() const {
  std::string missing;
  auto add = [&missing](const std::string& what) { missing += (missing.empty() ? "" : ", ") + what; };
  if (!have_drive_state) add("DriveState");
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (supervised[i] && !input.services[i].alive) {
      add(std::string(i == 0 ? options.drives_service : kServiceWords[i]) + " (ServiceStatus)");
    }
  }
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    const auto t = static_cast<SafetyTopic>(i);
    if (!machine_opts.topic_monitored[i] || t == SafetyTopic::kTeleopCommand || t == SafetyTopic::kDriveState) continue;
    if (drive_seen_ns[i] == kNeverSeen) add(to_string(t));
  }
  return missing;
}

bool SafetyService::Impl::inputs_present() const {
  if (!have_drive_state) return false;
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (supervised[i] && !input.services[i].alive) return false;
  }
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    const auto t = static_cast<SafetyTopic>(i);
    if (!machine_opts.topic_monitored[i] || t == SafetyTopic::kTeleopCommand || t == SafetyTopic::kDriveState) continue;
    if (drive_seen_ns[i] == kNeverSeen) return false;
  }
  return true;
}

void SafetyService::Impl::answer(std::uint64_t id, const char* kind, std::string_view who, const std::string& result,
                                 bool accepted) {
  const std::string text = "request " + std::to_string(id) + " " + kind + " by " +
                           (who.empty() ? std::string("(nobody)") : std::string(who)) + ": " + result;
  if (accepted) {
    spdlog::info("safety: {}", text);
  } else {
    spdlog::warn("safety: {}", text);
  }
  last_answer = text;
  const LifecycleState state = host.state();
  if (state == LifecycleState::ready || state == LifecycleState::active) host.set_state(state, text);
  force_publish = true;
}

void SafetyService::Impl::handle_requests() {
  for (;;) {
    const dds::TakeResult r = request_reader.take_all(requests);
    for (std::size_t k = 0; k < r.count; ++k) {
      const cdpr_SafetyRequest& req = *requests[k];
      const std::string_view who = safe(req.operator_id);
      const char* kind = request_word(req.kind);
      spdlog::info("safety: request {} {} by {}{}{}", req.request_id, kind, who.empty() ? "(nobody)" : who,
                   req.kind == cdpr_SAFETY_REQUEST_EMERGENCY_STOP
                       ? std::string(" category ") + to_string(static_cast<SafetyStopCategory>(req.category))
                       : std::string(),
                   safe(req.reason).empty() ? std::string() : ": " + std::string(safe(req.reason)));
      input.requests = {};
      switch (req.kind) {
        case cdpr_SAFETY_REQUEST_EMERGENCY_STOP: {
          const auto category = static_cast<SafetyStopCategory>(req.category);
          input.requests.emergency_stop = EmergencyStopRequest{category, OperatorName(who)};
          break;
        }
        case cdpr_SAFETY_REQUEST_RESET: {
          if (who.empty()) {
            answer(req.request_id, kind, who, "refused: no operator named", false);
            continue;
          }
          const std::string missing = missing_inputs();
          if (!missing.empty()) {
            answer(req.request_id, kind, who, "refused: supervised inputs not present yet: " + missing, false);
            continue;
          }
          input.requests.reset = ResetRequest{OperatorName(who)};
          break;
        }
        case cdpr_SAFETY_REQUEST_ACKNOWLEDGE:
          input.requests.acknowledge = OperatorName(who);
          break;
        default:
          answer(req.request_id, kind, who, "refused: unknown request kind " + std::to_string(static_cast<int>(req.kind)),
                 false);
          continue;
      }
      if (!have_drive_state) {
        if (req.kind == cdpr_SAFETY_REQUEST_EMERGENCY_STOP) {
          // Already STOPPED (startup interlock); the stop is latched with the first DriveState.
          pending_estop = input.requests.emergency_stop;
          answer(req.request_id, kind, who, "accepted (no DriveState yet: STOPPED already)", true);
        } else {
          answer(req.request_id, kind, who, "refused: no DriveState yet", false);
        }
        input.requests = {};
        continue;
      }
      // One update per request, at the clock of the latest DriveState (no new samples).
      const bool is_reset = req.kind == cdpr_SAFETY_REQUEST_RESET;
      evaluate(false);
      if (is_reset) {
        std::array<char, 512> reason{};
        describe_reset(output, reason);
        const bool accepted =
            output.reset_result == ResetResult::kAccepted || output.reset_result == ResetResult::kNothingToReset;
        std::string text = reason.data();  // "Reset accepted from ..." / "Reset refused: ..."
        if (text.rfind("Reset ", 0) == 0) text = text.substr(6);
        if (text.rfind("refused", 0) != 0 && text.rfind("accepted", 0) != 0) {
          text = std::string(accepted ? "accepted: " : "refused: ") + text;
        }
        answer(req.request_id, kind, who, text, accepted);
      } else {
        answer(req.request_id, kind, who, "accepted", true);
      }
    }
    if (r.count < requests.size()) break;
  }
}

void SafetyService::Impl::evaluate(bool drive_state_lost) {
  corroborate_services();
  input.topics[static_cast<std::size_t>(SafetyTopic::kDriveState)].deadline_missed = drive_state_lost;
  if (machine.update(input, output) != SafetyUpdateStatus::kOk) {
    force_publish = true;  // FAULT (logged in after_update)
  }
  service_restarted.fill(false);  // the loss of a replaced process was evaluated (and latched)
  input.requests = {};
  input.topics[static_cast<std::size_t>(SafetyTopic::kDriveState)].deadline_missed = false;
  // Samples are news once: request and timer updates in between see no new sample.
  input.tensions.reset();
  input.setpoint.reset();
  input.pose_estimate.reset();
  input.payload.reset();
  input.tda_feasible.reset();
  for (std::uint32_t& bits : input.drives.fault_bits) bits &= ~std::uint32_t{cdpr_DRIVE_FAULT_SAFETY_WATCHDOG};
  after_update();
}

void SafetyService::Impl::after_update() {
  // Events: state change, new causes, causes cleared (logs only here, not per cycle).
  bool changed = !have_output || output.state != previous.state || output.stop_category != previous.stop_category ||
                 output.cause_count != previous.cause_count || output.reset_allowed != previous.reset_allowed ||
                 output.latched != previous.latched;
  std::array<char, kTextCapacity> text{};
  for (std::size_t i = 0; i < output.cause_count; ++i) {
    const SafetyCause& c = output.causes[i];
    const SafetyCause* before = nullptr;
    if (have_output) {
      for (std::size_t j = 0; j < previous.cause_count; ++j) {
        if (previous.causes[j].key == c.key) before = &previous.causes[j];
      }
    }
    if (before == nullptr || (c.active && !before->active) || c.occurrences != before->occurrences) {
      describe(c, text);
      spdlog::warn("safety: cause {} ({}) at cycle {}{}: {}", to_string(c.code), to_string(c.category), output.cycle,
                   before == nullptr ? "" : " (again)", text.data());
      changed = true;
    } else if (!c.active && before->active) {
      describe(c, text);
      spdlog::info("safety: cause {} cleared at cycle {}: {}", to_string(c.code), c.cleared_cycle, text.data());
      changed = true;
    }
  }
  if (!have_output || output.state != previous.state) {
    spdlog::warn("safety: state {} -> {} (stop category {}) at cycle {}",
                 have_output ? to_string(previous.state) : "(start)", to_string(output.state),
                 to_string(output.stop_category), output.cycle);
  }
  if (changed) force_publish = true;
  previous = output;
  have_output = true;

  // Auto reset at start: once, when every input is present and no cause is active.
  if (options.auto_reset_at_start && !auto_reset_done && output.latched && output.reset_allowed &&
      output.state == SafetyStateKind::kStopped) {
    if (inputs_present()) {
      auto_reset_done = true;
      input.requests = {};
      input.requests.reset = ResetRequest{OperatorName("auto-reset-at-start")};
      if (machine.update(input, output) != SafetyUpdateStatus::kOk) force_publish = true;
      input.requests = {};
      std::array<char, 512> reason{};
      describe_reset(output, reason);
      spdlog::info("safety: --auto-reset-at-start: every supervised input present: {}", reason.data());
      after_update();
    }
  }
  if (!inputs_present_logged && inputs_present()) {
    inputs_present_logged = true;
    spdlog::info("safety: every supervised input present at cycle {}", output.cycle);
  }
}

bool SafetyService::Impl::publish_due(std::int64_t wall_ns) const {
  if (force_publish) return true;
  if (wall_ns - last_publish_wall_ns >= std::int64_t{options.heartbeat_ms} * 1'000'000) return true;
  return have_output && output.cycle >= last_publish_cycle + static_cast<std::uint64_t>(options.heartbeat_cycles);
}

void SafetyService::Impl::publish(bool final_stop) {
  std::size_t n = 0;
  if (have_output) {
    sample.cycle = output.cycle;
    sample.state = static_cast<cdpr_SafetyStateKind>(output.state);
    sample.stop_category = static_cast<cdpr_StopCategory>(output.stop_category);
    sample.latched = output.latched;
    sample.reset_allowed = output.reset_allowed && inputs_present();
    for (; n < output.cause_count; ++n) {
      const SafetyCause& c = output.causes[n];
      cdpr_SafetyCause& d = cause_buffer[n];
      d.code = static_cast<cdpr_SafetyCauseCode>(c.code);
      d.category = static_cast<cdpr_StopCategory>(c.category);
      describe(c, texts[n]);
      d.cycle = c.cycle;
      d.stamp_ns = c.stamp_ns;
      d.active = c.active;
    }
  } else {
    // Before the first DriveState: the startup interlock, as the core will list it.
    SafetyCause c;
    c.code = SafetyCauseCode::kOther;
    c.other = OtherReason::kStartup;
    sample.cycle = 0;
    sample.state = cdpr_SAFETY_STOPPED;
    sample.stop_category = cdpr_STOP_CATEGORY_STO;
    sample.latched = true;
    sample.reset_allowed = false;
    cause_buffer[0].code = cdpr_SAFETY_CAUSE_OTHER;
    cause_buffer[0].category = cdpr_STOP_CATEGORY_STO;
    describe(c, texts[0]);
    cause_buffer[0].cycle = 0;
    cause_buffer[0].stamp_ns = 0;
    cause_buffer[0].active = true;
    n = 1;
  }
  if (final_stop) {
    sample.state = sample.state == cdpr_SAFETY_FAULT ? cdpr_SAFETY_FAULT : cdpr_SAFETY_STOPPED;
    sample.stop_category = cdpr_STOP_CATEGORY_STO;
    sample.latched = true;
    sample.reset_allowed = false;
    if (n >= kMaxSafetyCauses) n = kMaxSafetyCauses - 1;
    cdpr_SafetyCause& d = cause_buffer[n];
    d.code = cdpr_SAFETY_CAUSE_SERVICE_LOST;
    d.category = cdpr_STOP_CATEGORY_STO;
    std::snprintf(texts[n].data(), kTextCapacity, "The safety supervision was shut down: STO until it runs again");
    d.cycle = have_output ? output.cycle : 0;
    d.stamp_ns = have_output ? output.stamp_ns : 0;
    d.active = true;
    ++n;
  }
  sample.causes._length = static_cast<std::uint32_t>(n);
  sample.seq = ++publications;
  if (safety_writer.write(sample) != dds::WriteResult::ok) {
    spdlog::warn("safety: writing SafetyState {} failed", sample.seq);
  }
  last_publish_wall_ns = runtime::monotonic_now_ns();
  last_publish_cycle = sample.cycle;
  force_publish = false;
}

int SafetyService::Impl::run() {
  host.set_state(LifecycleState::ready);
  publish();  // power-on: STOPPED, reset required
  std::array<dds::WaitSet::Token, 4> fired{};
  const std::int64_t lost_after_ns = std::int64_t{options.drive_state_timeout_ms} * 1'000'000;
  while (!host.stop_requested()) {
    (void)waitset.wait(std::chrono::milliseconds(5), fired);
    if (host.stop_requested()) break;
    take_services();
    std::int64_t now = runtime::monotonic_now_ns();
    cdpr_DriveState s{};
    if (state_reader.take_latest(s).count > 0) {
      if (!have_drive_state || s.cycle >= last_state.cycle) {
        on_drive_state(s, now);
        host.set_last_cycle(s.cycle);
        host.statistics().record_against(std::chrono::nanoseconds(runtime::monotonic_now_ns() - now),
                                         std::chrono::nanoseconds(std::llround(1e9 / cell.control.rate)));
      }
    } else if (have_drive_state && now - last_drive_wall_ns > lost_after_ns) {
      if (!drive_state_lost_reported) {
        spdlog::error("safety: no DriveState for {} ms (last cycle {}): DriveState lost", (now - last_drive_wall_ns) / 1'000'000,
                      last_state.cycle);
        drive_state_lost_reported = true;
      }
      evaluate(true);
    }
    handle_requests();
    now = runtime::monotonic_now_ns();
    if (publish_due(now)) publish();
  }
  publish(true);
  if (!safety_writer.wait_for_acknowledgments(kFinalDelivery)) {
    spdlog::debug("safety: final SafetyState not acknowledged by every reader");
  }
  host.set_state(LifecycleState::stopping);
  return host.finish();
}

SafetyService::SafetyService(SafetyServiceOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
SafetyService::~SafetyService() = default;
int SafetyService::run() { return impl_->run(); }

}  // namespace cdpr::safety_service
