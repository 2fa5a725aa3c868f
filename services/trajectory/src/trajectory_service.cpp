#include "cdpr/trajectory_service/trajectory_service.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <numbers>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "cdpr/control/joint_reference.hpp"
#include "cdpr/estimation/forward_kinematics.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"
#include "cdpr/trajectory/program_loader.hpp"
#include "cdpr/trajectory/stop_profile.hpp"
#include "cdpr/trajectory/teleop.hpp"
#include "cdpr/trajectory/trajectory.hpp"
#include "cdpr/trajectory_service/part_tracker.hpp"
#include "cdpr/trajectory_service/time_scaling.hpp"

namespace cdpr::trajectory_service {

namespace dds = runtime::dds;

namespace {

constexpr dds::WaitSet::Token kStateToken = 1;
constexpr dds::WaitSet::Token kStopToken = 2;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr std::uint64_t kStartTensionWaitCycles = 50;  // [cycles] ROMP: 100 ms for the first CableTension

// What the service is doing (MotionStatus.state is derived from it).
enum class Activity {
  kIdle,            // holding; a program may be loaded
  kRunning,         // program running (possibly ramping its time rate up after a resume)
  kPausing,         // program time rate ramping to 0 -> kPaused
  kPaused,          // program held at rest on its path
  kAborting,        // program / move time rate ramping to 0 -> kIdle, program dropped
  kMoving,          // move-to / home
  kTeleop,          // teleoperation
  kTeleopStopping,  // teleop off: decelerating to rest -> kIdle
  kSafetyStop,      // SafetyState STOPPING: cell stop profile -> kIdle
};

const char* activity_name(Activity a) {
  switch (a) {
    case Activity::kIdle: return "idle";
    case Activity::kRunning: return "running";
    case Activity::kPausing: return "pausing";
    case Activity::kPaused: return "paused";
    case Activity::kAborting: return "aborting";
    case Activity::kMoving: return "moving";
    case Activity::kTeleop: return "teleop";
    case Activity::kTeleopStopping: return "teleop-stopping";
    case Activity::kSafetyStop: return "safety-stop";
  }
  return "?";
}

bool in_motion(Activity a) { return a != Activity::kIdle && a != Activity::kPaused; }

const char* safety_name(cdpr_SafetyStateKind k) {
  switch (k) {
    case cdpr_SAFETY_NORMAL: return "NORMAL";
    case cdpr_SAFETY_STOPPING: return "STOPPING";
    case cdpr_SAFETY_STOPPED: return "STOPPED";
    case cdpr_SAFETY_FAULT: return "FAULT";
  }
  return "UNKNOWN";
}

const char* request_name(cdpr_MotionRequestKind k) {
  switch (k) {
    case cdpr_MOTION_REQUEST_LOAD_PROGRAM: return "load";
    case cdpr_MOTION_REQUEST_START: return "start";
    case cdpr_MOTION_REQUEST_PAUSE: return "pause";
    case cdpr_MOTION_REQUEST_RESUME: return "resume";
    case cdpr_MOTION_REQUEST_ABORT: return "abort";
    case cdpr_MOTION_REQUEST_MOVE_TO: return "move-to";
    case cdpr_MOTION_REQUEST_HOME: return "home";
    case cdpr_MOTION_REQUEST_TELEOP_ON: return "teleop-on";
    case cdpr_MOTION_REQUEST_TELEOP_OFF: return "teleop-off";
  }
  return "request";
}

Pose pose_of(const double (&position)[3], const double (&orientation)[4]) {
  Pose pose;
  pose.position = Vec3(position[0], position[1], position[2]);
  const Eigen::Quaterniond q(orientation[0], orientation[1], orientation[2], orientation[3]);
  pose.rotation = q.normalized().toRotationMatrix();
  return pose;
}

std::string format_pose(const Pose& pose) {
  const Vec3 rpy = rpy_from_rotation(pose.rotation) * kRadToDeg;
  char text[256];
  std::snprintf(text, sizeof text, "(%.4f, %.4f, %.4f) m, (%.2f, %.2f, %.2f) deg", pose.position.x(),
                pose.position.y(), pose.position.z(), rpy.x(), rpy.y(), rpy.z());
  return text;
}

nlohmann::json pose_json(const Pose& pose) {
  const Vec3 rpy = rpy_from_rotation(pose.rotation);
  return nlohmann::json::array({pose.position.x(), pose.position.y(), pose.position.z(), rpy.x(), rpy.y(), rpy.z()});
}

// A G-code text for a rest-to-rest straight move (exact stops, absolute, millimetres).
std::string move_program(const Pose& target, double feed_mm_per_min) {
  const Vec3 p = target.position * 1000.0;
  const Vec3 rpy = rpy_from_rotation(target.rotation) * kRadToDeg;
  char text[512];
  std::snprintf(text, sizeof text, "G21 G90 G61\nG1 X%.4f Y%.4f Z%.4f A%.5f B%.5f C%.5f F%.3f\nM2\n", p.x(), p.y(),
                p.z(), rpy.x(), rpy.y(), rpy.z(), feed_mm_per_min);
  return text;
}

// Status fields that the service owns (strings copied into the DDS sample only when published).
struct StatusData {
  cdpr_MotionState state = cdpr_MOTION_STATE_IDLE;
  std::string program_name;
  int line = 0;
  int line_count = 0;
  double progress = 0.0;
  std::string error_text;
  int error_line = 0;
  int error_column = 0;
  std::uint64_t last_request_id = 0;
  bool last_request_accepted = true;
  std::string last_request_reason;
  std::string teleop_operator;
  int work_offset = -1;                      // 1..9 = G54..G59.3, 0 = G53, -1 = none
  std::array<double, 4> work_origin{};       // [m, m, m, rad] program zero in F_b, rotation about z
  std::string work_piece;
};

struct LoadedEntry {
  std::string name;
  std::string text;  // empty: built-in `name`
  std::shared_ptr<const Trajectory> trajectory;
  Pose planned_from;
};

enum class JobKind { kLoad, kStart, kMove };

struct Job {
  JobKind kind = JobKind::kLoad;
  std::uint64_t request_id = 0;
  std::string name;
  std::string text;
  Pose from;
  bool discard = false;  // aborted while planning
  std::future<LoadedProgram> result;
};

}  // namespace

void add_trajectory_options(CLI::App& app, TrajectoryServiceOptions& options) {
  runtime::add_service_options(app, options.service);
  app.add_option("--parts-log", options.parts_log, "append-only JSON-lines log of picks / places (default none)");
  app.add_option("--teleop-speed", options.teleop_speed_fraction,
                 "teleop speed at full deflection as a fraction of the cell speed limits, (0, 1] (default 0.25)");
  app.add_option("--move-speed", options.move_speed_fraction,
                 "default move-to / home speed as a fraction of the cell speed limit, (0, 1] (default 0.5)");
  app.add_option("--pose-estimate-age", options.pose_estimate_max_age,
                 "[cycles] PoseEstimate older than this is not used; forward kinematics instead (default 10)");
  app.add_option("--status-period", options.status_period, "[cycles] MotionStatus period while moving (default 50)");
  app.add_option("--mass", options.mass, "[kg] total moving mass for the program check (default: the platform's)");
}

void validate_options(const TrajectoryServiceOptions& o) {
  if (!(o.teleop_speed_fraction > 0.0 && o.teleop_speed_fraction <= 1.0)) {
    throw std::invalid_argument("--teleop-speed: " + std::to_string(o.teleop_speed_fraction) + ", expected in (0, 1]");
  }
  if (!(o.move_speed_fraction > 0.0 && o.move_speed_fraction <= 1.0)) {
    throw std::invalid_argument("--move-speed: " + std::to_string(o.move_speed_fraction) + ", expected in (0, 1]");
  }
  if (o.pose_estimate_max_age < 1 || o.pose_estimate_max_age > 100000) {
    throw std::invalid_argument("--pose-estimate-age: " + std::to_string(o.pose_estimate_max_age) +
                                " cycles, expected 1..100000");
  }
  if (o.status_period < 1 || o.status_period > 100000) {
    throw std::invalid_argument("--status-period: " + std::to_string(o.status_period) + " cycles, expected 1..100000");
  }
  if (o.mass && !(*o.mass > 0.0)) {
    throw std::invalid_argument("--mass: " + std::to_string(*o.mass) + " kg, expected > 0");
  }
}

struct TrajectoryService::Impl {
  explicit Impl(TrajectoryServiceOptions opts);
  ~Impl();
  int run();

  // Per cycle.
  void on_state(const cdpr_DriveState& s);
  void take_side_topics(const cdpr_DriveState& s);
  bool ready_to_start(const cdpr_DriveState& s);
  void handle_safety(const cdpr_DriveState& s, double now);
  void handle_requests(const cdpr_DriveState& s, double now);
  void handle_request(const cdpr_MotionRequest& r, const cdpr_DriveState& s, double now);
  void poll_job(const cdpr_DriveState& s, double now);
  void compute_setpoint(const cdpr_DriveState& s, double now, double dt);
  void step_runner(double now, double dt);
  void fire_events(std::span<const TrajectoryEvent> events, const cdpr_DriveState& s, double now);
  void track_tool_axis(std::uint64_t cycle);
  void track_parts(const cdpr_DriveState& s);
  void publish_setpoint(const cdpr_DriveState& s);
  void publish_status(std::uint64_t cycle);

  // Helpers.
  const Pose& measured_pose(const cdpr_DriveState& s);
  void hold_at(const Pose& pose);
  void set_activity(Activity next);
  void answer(std::uint64_t id, bool accepted, std::string reason);
  void refuse(std::uint64_t id, const std::string& reason);
  void begin_run(std::shared_ptr<const Trajectory> trajectory, Activity activity, double now);
  double ramp_time(double path_speed) const;
  void begin_safety_stop(double now);
  void finish_run(const char* why);
  void set_work_frame(int frame);
  int status_frame = -1;                       // work frame in the status (set_work_frame)
  const Trajectory* status_frame_of = nullptr; // of this trajectory
  void send_io(const IoState& io, std::uint32_t mask, std::uint64_t cycle);
  void start_job(JobKind kind, std::uint64_t id, std::string name, std::string text, const Pose& from);
  ProgramOptions program_options(const Pose& from) const;
  [[nodiscard]] std::string motion_refusal(const char* what) const;
  void write_part(const PartRecord& record);

  TrajectoryServiceOptions options;
  CellModel cell;
  double rate;
  runtime::ServiceHost host;
  dds::Reader<cdpr_DriveState> state_reader;
  dds::Reader<cdpr_CableTension> tension_reader;
  dds::Reader<cdpr_PoseEstimate> pose_reader;
  dds::Reader<cdpr_PayloadEstimate> payload_reader;
  dds::Reader<cdpr_SafetyState> safety_reader;
  dds::Reader<cdpr_IoState> io_reader;
  dds::Reader<cdpr_TeleopCommand> teleop_reader;
  dds::Reader<cdpr_MotionRequest> request_reader;
  dds::Writer<cdpr_PlatformSetpoint> setpoint_writer;
  dds::Writer<cdpr_MotionStatus> status_writer;
  dds::Writer<cdpr_IoCommand> io_writer;
  dds::Writer<cdpr_PartEvent> part_writer;
  dds::WaitSet waitset;

  // Kinematics of the measured pose.
  ForwardKinematics fk;
  CableVector home_lengths;
  Pose measured;
  std::uint64_t measured_cycle = 0;
  bool have_measured = false;
  bool fk_warned = false;

  // Checkers (main thread only).
  TensionWorkspaceChecker static_checker;
  TeleopGenerator teleop;

  // Latest inputs.
  cdpr_CableTension tension{};
  bool have_tension = false;
  std::uint64_t start_wait_cycles = 0;  // cycles waited for the first CableTension before the first hold
  cdpr_PoseEstimate pose_estimate{};
  bool have_pose_estimate = false;
  cdpr_IoState io_state{};
  bool have_io_state = false;
  cdpr_TeleopCommand teleop_command{};
  bool have_teleop = false;
  std::uint64_t teleop_rx_cycle = 0;
  dds::OwnedSample<cdpr_SafetyState> safety_sample;
  bool have_safety = false;
  cdpr_SafetyStateKind safety = cdpr_SAFETY_NORMAL;
  bool sto = false;
  std::array<dds::OwnedSample<cdpr_MotionRequest>, 8> requests;

  // Motion state.
  Activity activity = Activity::kIdle;
  bool started = false;
  std::uint64_t last_cycle = 0;
  Pose hold_pose;
  bool hold_after_stop = false;
  TrajectorySample current;   // the setpoint of the cycle
  TrajectorySample raw;       // program sample before time scaling
  std::optional<LoadedEntry> loaded;
  std::shared_ptr<const Trajectory> running;  // program or move being executed
  std::optional<TrajectoryCursor> cursor;
  double program_time = 0.0;  // [s]
  TimeScale scale;
  bool running_program = false;  // running is the loaded program (not a move)
  CartesianStop stop;
  double stop_start = 0.0;
  bool teleop_off = false;
  std::optional<Job> job;
  std::span<const TrajectoryEvent> pending_events;  // fired by the cycle's sample
  IoState commanded_io;
  double sent_tool = 0.0;
  std::uint64_t sent_tool_cycle = 0;
  std::uint64_t io_request_id = 0;

  // Status.
  StatusData status;
  bool status_dirty = true;
  std::uint64_t status_cycle = 0;
  dds::OwnedSample<cdpr_MotionStatus> status_sample;
  cdpr_PlatformSetpoint setpoint{};

  // Parts.
  PartTracker parts;
  std::ofstream parts_log;
};

TrajectoryService::Impl::Impl(TrajectoryServiceOptions opts)
    : options(std::move(opts)),
      cell(runtime::load_cell(options.service.cell_file)),
      rate(cell.control.rate),
      host(runtime::ServiceHostSettings{.name = "trajectory", .options = options.service, .cell_name = cell.name,
                                        .rate_hz = cell.control.rate}),
      state_reader(host.make_reader<cdpr_DriveState>()),
      tension_reader(host.make_reader<cdpr_CableTension>()),
      pose_reader(host.make_reader<cdpr_PoseEstimate>()),
      payload_reader(host.make_reader<cdpr_PayloadEstimate>()),
      safety_reader(host.make_reader<cdpr_SafetyState>()),
      io_reader(host.make_reader<cdpr_IoState>()),
      teleop_reader(host.make_reader<cdpr_TeleopCommand>()),
      request_reader(host.make_reader<cdpr_MotionRequest>()),
      setpoint_writer(host.make_writer<cdpr_PlatformSetpoint>()),
      status_writer(host.make_writer<cdpr_MotionStatus>()),
      io_writer(host.make_writer<cdpr_IoCommand>()),
      part_writer(host.make_writer<cdpr_PartEvent>()),
      waitset(host.participant()),
      fk(cell),
      home_lengths(home_cable_lengths(cell, cell.kinematic_model)),
      static_checker(cell, [&] {
        TensionWorkspaceChecker::Options o;
        if (options.mass) o.payload = payload_with_mass(cell, *options.mass);
        o.dynamic = false;
        return o;
      }()),
      teleop(TeleopOptions::from_cell(cell, options.teleop_speed_fraction), &static_checker),
      parts(cell, cell.control.rate) {
  validate_options(options);
  waitset.attach(state_reader, kStateToken);
  waitset.attach(host.stop_guard(), kStopToken);
  if (!options.parts_log.empty()) {
    parts_log.open(options.parts_log, std::ios::app);
    if (!parts_log) throw std::runtime_error("--parts-log: cannot open '" + options.parts_log + "' for appending");
  }
  hold_pose = cell.home;
  current.pose = cell.home;
  spdlog::info("trajectory: cell {} at {} Hz, {} built-in programs{}", cell.name, rate,
               builtin_program_names().size(), options.parts_log.empty() ? "" : ", parts log " + options.parts_log);
}

TrajectoryService::Impl::~Impl() {
  if (job && job->result.valid()) job->result.wait();
}

ProgramOptions TrajectoryService::Impl::program_options(const Pose& from) const {
  ProgramOptions o;
  o.start = from;
  o.start_tool = current.tool_axis;
  if (options.mass) o.payload = payload_with_mass(cell, *options.mass);
  return o;
}

const Pose& TrajectoryService::Impl::measured_pose(const cdpr_DriveState& s) {
  if (have_measured && measured_cycle == s.cycle) return measured;
  if (have_pose_estimate && pose_estimate.valid && pose_estimate.cycle <= s.cycle &&
      s.cycle - pose_estimate.cycle <= static_cast<std::uint64_t>(options.pose_estimate_max_age)) {
    measured = pose_of(pose_estimate.position, pose_estimate.orientation);
  } else {
    ForwardKinematicsInput in;
    in.lengths = lengths_from_motor_angles(cell, Eigen::Map<const CableVector>(s.q), home_lengths);
    if (cell.force_sensors.present && have_tension && tension.cycle + 5 >= s.cycle) {
      in.tensions = Eigen::Map<const CableVector>(tension.t);
    }
    if (!have_measured) in.guess = cell.home;
    ForwardKinematicsOutput out;
    const ForwardKinematicsStatus st = fk.solve(in, out);
    if (st != ForwardKinematicsStatus::kConverged && st != ForwardKinematicsStatus::kConvergedSlackExcluded) {
      if (!fk_warned) {
        spdlog::warn("trajectory: forward kinematics {} (residual {:.2e} m) at cycle {}; using its best pose",
                     to_string(st), out.residual, s.cycle);
        fk_warned = true;
      }
    } else {
      fk_warned = false;
    }
    measured = out.pose;
  }
  measured_cycle = s.cycle;
  have_measured = true;
  return measured;
}

void TrajectoryService::Impl::hold_at(const Pose& pose) {
  hold_pose = pose;
  current.pose = pose;
  current.twist.setZero();
  current.acceleration.setZero();
  current.tool_axis_speed = 0.0;
  current.path_speed = 0.0;
}

void TrajectoryService::Impl::set_activity(Activity next) {
  if (next == activity) return;
  spdlog::info("trajectory: {} -> {}", activity_name(activity), activity_name(next));
  activity = next;
  status_dirty = true;
}

void TrajectoryService::Impl::answer(std::uint64_t id, bool accepted, std::string reason) {
  status.last_request_id = id;
  status.last_request_accepted = accepted;
  status.last_request_reason = std::move(reason);
  status_dirty = true;
}

void TrajectoryService::Impl::refuse(std::uint64_t id, const std::string& reason) {
  spdlog::warn("trajectory: request {} refused: {}", id, reason);
  answer(id, false, reason);
}

std::string TrajectoryService::Impl::motion_refusal(const char* what) const {
  if (safety != cdpr_SAFETY_NORMAL) {
    std::string reason = std::string(what) + " refused: safety state " + safety_name(safety);
    reason += safety == cdpr_SAFETY_STOPPING ? " (stop in progress)" : " (reset first)";
    return reason;
  }
  if (sto) return std::string(what) + " refused: drives in STO";
  if (job) return std::string(what) + " refused: busy checking program '" + job->name + "'";
  if (activity != Activity::kIdle) {
    return std::string(what) + " refused: " + activity_name(activity) + " (abort first)";
  }
  return {};
}

double TrajectoryService::Impl::ramp_time(double path_speed) const {
  // Smoothstep peak |dr/dt| = 1.5 / T: the tangential deceleration 1.5 v / T stays <= a_max / 2.
  const double a = cell.motion.linear_acceleration > 0.0 ? cell.motion.linear_acceleration : 1.0;
  return std::max(0.2, 3.0 * std::abs(path_speed) / a);
}

void TrajectoryService::Impl::begin_run(std::shared_ptr<const Trajectory> trajectory, Activity next, double now) {
  running = std::move(trajectory);
  cursor.emplace(*running);
  program_time = 0.0;
  scale = TimeScale{1.0, 1.0, now, 0.0};
  running_program = next == Activity::kRunning;
  hold_after_stop = false;
  status.error_text.clear();
  status.error_line = 0;
  status.error_column = 0;
  status.progress = 0.0;
  status.line = 0;
  set_work_frame(-1);
  set_activity(next);
}

// The work frame of the running line into the status (frame: Trajectory::work_frames index).
void TrajectoryService::Impl::set_work_frame(int frame) {
  if (frame == status_frame && running.get() == status_frame_of) return;  // unchanged (every cycle)
  status_frame = frame;
  status_frame_of = running.get();
  const bool have = running && frame >= 0 && frame < static_cast<int>(running->work_frames.size());
  WorkFrame f;
  if (have) {
    f = running->work_frames[static_cast<std::size_t>(frame)];
  } else {
    f.system = 0;
  }
  status.work_offset = have ? f.system : -1;
  const double c = std::cos(f.rotation), s = std::sin(f.rotation);
  const Vec3 zero = f.origin + Vec3(c * f.shift.x() - s * f.shift.y(), s * f.shift.x() + c * f.shift.y(), f.shift.z());
  status.work_origin = {zero.x(), zero.y(), zero.z(), f.rotation};
  status.work_piece.clear();
  for (const WorkOffset& w : cell.work_offsets) {
    if (w.system == f.system && f.system > 0) status.work_piece = w.work_piece;
  }
}

void TrajectoryService::Impl::finish_run(const char* why) {
  spdlog::info("trajectory: {} ({} at t = {:.3f} s of {:.3f} s)", why, running ? running->name : "", program_time,
               running ? running->duration() : 0.0);
  hold_at(current.pose);
  running.reset();
  cursor.reset();
  running_program = false;
  set_activity(Activity::kIdle);
}

void TrajectoryService::Impl::begin_safety_stop(double now) {
  const StopStatus st = stop.plan(current, cell.stop, cell.motion);
  stop_start = now;
  spdlog::warn("trajectory: safety stop from {} at {:.3f} m/s: {} profile {:.3f} s, {:.1f} mm ({})",
               activity_name(activity), current.twist.head<3>().norm(),
               cell.stop.profile == StopProfileKind::kFixedWindow ? "fixed-window" : "time-optimal", stop.duration(),
               stop.profile().distance * 1000.0, to_string(st));
  if (activity == Activity::kTeleop || activity == Activity::kTeleopStopping) status.teleop_operator.clear();
  if (running_program || activity == Activity::kPaused) {
    status.error_text = "safety stop at cycle " + std::to_string(last_cycle) + " (SafetyState " + safety_name(safety) +
                        "): program stopped, start it again after the reset";
  }
  running.reset();
  cursor.reset();
  running_program = false;
  teleop_off = false;
  if (commanded_io.jet) {
    commanded_io.jet = false;
    send_io(commanded_io, cdpr_IO_APPLY_WATER_JET, last_cycle);
  }
  set_activity(Activity::kSafetyStop);
}

void TrajectoryService::Impl::send_io(const IoState& io, std::uint32_t mask, std::uint64_t cycle) {
  cdpr_IoCommand c{};
  c.request_id = ++io_request_id;
  c.cycle = cycle;
  c.apply_mask = mask;
  c.magnet_count = static_cast<std::uint8_t>(std::min<std::size_t>(cell.magnets.size(), cdpr_MAX_MAGNETS));
  for (std::size_t i = 0; i < c.magnet_count; ++i) c.magnet_on[i] = ((io.magnets >> i) & 1U) != 0;
  c.water_jet_on = io.jet;
  c.tool_axis_target = current.tool_axis;
  (void)io_writer.write(c);
  commanded_io = io;
}

void TrajectoryService::Impl::start_job(JobKind kind, std::uint64_t id, std::string name, std::string text,
                                        const Pose& from) {
  Job j;
  j.kind = kind;
  j.request_id = id;
  j.name = std::move(name);
  j.text = std::move(text);
  j.from = from;
  const ProgramOptions po = program_options(from);
  // The worker reads only `cell` (never modified after construction) and its own copies.
  j.result = std::async(std::launch::async, [this, po, name = j.name, text = j.text]() {
    if (text.empty()) return load_builtin_program(name, cell, po);
    return load_gcode_program(text, name, cell, po);
  });
  job = std::move(j);
}

void TrajectoryService::Impl::handle_request(const cdpr_MotionRequest& r, const cdpr_DriveState& s, double now) {
  const std::uint64_t id = r.request_id;
  const char* what = request_name(r.kind);
  // A request written again with the id just answered (a client that did not see the answer yet)
  // is the same request: answered once, not executed twice.
  if (id != 0 && id == status.last_request_id) {
    spdlog::info("trajectory: request {} {} again: already answered", id, what);
    status_dirty = true;  // publish the answer again
    return;
  }
  spdlog::info("trajectory: request {} {} (operator '{}')", id, what, dds::view(r.operator_id));
  switch (r.kind) {
    case cdpr_MOTION_REQUEST_LOAD_PROGRAM: {
      const std::string name(dds::view(r.program_name));
      const std::string text(dds::view(r.program_text));
      if (name.empty() && text.empty()) return refuse(id, "load refused: empty program (no name and no text)");
      if (text.empty() && !builtin_program_text(name)) {
        return refuse(id, "load refused: '" + name + "' is not a built-in program and no program text was given");
      }
      if (job) return refuse(id, "load refused: busy checking program '" + job->name + "'");
      if (activity != Activity::kIdle) {
        return refuse(id, std::string("load refused: ") + activity_name(activity) + " (abort first)");
      }
      start_job(JobKind::kLoad, id, name.empty() ? std::string("program") : name, text, hold_pose);
      return;  // answered when the check is done
    }
    case cdpr_MOTION_REQUEST_START: {
      if (const std::string why = motion_refusal("start"); !why.empty()) return refuse(id, why);
      if (!loaded) return refuse(id, "start refused: no program loaded");
      const double moved = (loaded->planned_from.position - hold_pose.position).norm();
      const double turned = rotation_log(loaded->planned_from.rotation.transpose() * hold_pose.rotation).norm();
      if (moved > 1e-4 || turned > 1e-4) {
        start_job(JobKind::kStart, id, loaded->name, loaded->text, hold_pose);  // a program starts from here
        return;
      }
      begin_run(loaded->trajectory, Activity::kRunning, now);
      status.line_count = loaded->trajectory->line_count;
      return answer(id, true, {});
    }
    case cdpr_MOTION_REQUEST_PAUSE: {
      if (activity != Activity::kRunning) {
        return refuse(id, std::string("pause refused: no program running (") + activity_name(activity) + ")");
      }
      scale = scale.ramp_to(now, 0.0, ramp_time(current.path_speed));
      set_activity(Activity::kPausing);
      return answer(id, true, {});
    }
    case cdpr_MOTION_REQUEST_RESUME: {
      if (activity != Activity::kPaused) {
        return refuse(id, std::string("resume refused: not paused (") + activity_name(activity) + ")");
      }
      if (safety != cdpr_SAFETY_NORMAL || sto) return refuse(id, motion_refusal("resume"));
      scale = TimeScale{0.0, 1.0, now, ramp_time(raw.path_speed)};
      set_activity(Activity::kRunning);
      return answer(id, true, {});
    }
    case cdpr_MOTION_REQUEST_ABORT: {
      if (job) {
        job->discard = true;
        return answer(id, true, {});
      }
      switch (activity) {
        case Activity::kRunning:
        case Activity::kPausing:
        case Activity::kMoving:
          scale = scale.ramp_to(now, 0.0, ramp_time(raw.path_speed * scale.value(now)));
          set_activity(Activity::kAborting);
          return answer(id, true, {});
        case Activity::kPaused:
          finish_run("aborted while paused");
          loaded.reset();
          status.program_name.clear();
          return answer(id, true, {});
        case Activity::kTeleop:
          teleop_off = true;
          set_activity(Activity::kTeleopStopping);
          return answer(id, true, {});
        case Activity::kAborting:
        case Activity::kTeleopStopping:
        case Activity::kSafetyStop:
          return answer(id, true, {});  // already stopping
        case Activity::kIdle:
          return refuse(id, "abort refused: nothing running");
      }
      return;
    }
    case cdpr_MOTION_REQUEST_MOVE_TO:
    case cdpr_MOTION_REQUEST_HOME: {
      if (const std::string why = motion_refusal(what); !why.empty()) return refuse(id, why);
      Pose target = cell.home;
      if (r.kind == cdpr_MOTION_REQUEST_MOVE_TO) {
        Vec6 v;
        for (int k = 0; k < 6; ++k) v(k) = r.target_pose[k];
        if (!v.allFinite()) return refuse(id, "move-to refused: target pose not finite");
        target = pose_from_xyz_rpy(v);
      }
      const double fraction = r.speed_fraction > 0.0 ? r.speed_fraction : options.move_speed_fraction;
      if (!(fraction > 0.0 && fraction <= 1.0)) {
        return refuse(id, std::string(what) + " refused: speed_fraction " + std::to_string(r.speed_fraction) +
                              ", expected in (0, 1]");
      }
      WorkspaceQuery q;
      q.pose = target;
      q.tool_axis = current.tool_axis;
      const PoseCheck check = static_checker.check(q);
      if (!check.feasible()) {
        const WorkspaceBox& b = cell.workspace;
        char box[256];
        std::snprintf(box, sizeof box, "[%.3f, %.3f] x [%.3f, %.3f] x [%.3f, %.3f] m", b.min.x(), b.max.x(),
                      b.min.y(), b.max.y(), b.min.z(), b.max.z());
        std::string reason = std::string(what) + " refused: target " + format_pose(target) + " outside the workspace";
        if (check.status == PoseCheckStatus::kOutsideBox) {
          reason += " box " + std::string(box);
        } else {
          reason += std::string(" (") + to_string(check.status) + ")";
        }
        return refuse(id, reason);
      }
      const double feed = 0.999 * fraction * cell.motion.linear_speed * 60000.0;  // [mm/min]
      start_job(JobKind::kMove, id, r.kind == cdpr_MOTION_REQUEST_HOME ? "home" : "move-to",
                move_program(target, feed), hold_pose);
      return;
    }
    case cdpr_MOTION_REQUEST_TELEOP_ON: {
      if (const std::string why = motion_refusal("teleop"); !why.empty()) return refuse(id, why);
      const double age = have_teleop ? static_cast<double>(s.cycle - teleop_rx_cycle) / rate : 1e9;
      if (!have_teleop || age > 0.2) return refuse(id, "teleop refused: no recent TeleopCommand (dead-man not held)");
      if (!teleop_command.dead_man) return refuse(id, "teleop refused: dead-man not held");
      const std::string op(dds::view(r.operator_id));
      if (!op.empty() && op != teleop_command.operator_id) {
        return refuse(id, "teleop refused: TeleopCommand comes from operator '" + std::string(teleop_command.operator_id) +
                              "', not '" + op + "'");
      }
      teleop.reset(hold_pose);
      teleop_off = false;
      status.teleop_operator = op.empty() ? std::string(teleop_command.operator_id) : op;
      hold_after_stop = false;
      set_activity(Activity::kTeleop);
      return answer(id, true, {});
    }
    case cdpr_MOTION_REQUEST_TELEOP_OFF: {
      if (activity != Activity::kTeleop) return refuse(id, "teleop-off refused: teleop not active");
      teleop_off = true;
      set_activity(Activity::kTeleopStopping);
      return answer(id, true, {});
    }
  }
  refuse(id, "unknown request kind " + std::to_string(static_cast<int>(r.kind)));
}

void TrajectoryService::Impl::poll_job(const cdpr_DriveState& s, double now) {
  (void)s;
  if (!job || job->result.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  Job j = std::move(*job);
  job.reset();
  LoadedProgram result = j.result.get();
  if (j.discard) {
    spdlog::info("trajectory: check of '{}' discarded (aborted)", j.name);
    return;
  }
  const std::uint64_t id = j.request_id;
  if (!result.ok()) {
    std::string text;
    for (const GcodeError& e : result.errors) {
      if (!text.empty()) text += "\n";
      text += e.to_string();
    }
    if (text.empty()) text = j.name + ": rejected";
    status.error_text = text;
    status.error_line = result.errors.empty() ? 0 : result.errors.front().line;
    status.error_column = result.errors.empty() ? 0 : result.errors.front().column;
    const std::string first = result.errors.empty() ? text : result.errors.front().to_string();
    const char* what = j.kind == JobKind::kLoad ? "load" : j.kind == JobKind::kStart ? "start" : "move";
    spdlog::warn("trajectory: {} '{}' rejected ({} errors): {}", what, j.name, result.errors.size(), first);
    if (j.kind == JobKind::kLoad && !loaded) status.state = cdpr_MOTION_STATE_ERROR;
    return refuse(id, std::string(what) + " refused: " + first);
  }
  // Still allowed? (safety, STO, or another motion started meanwhile)
  if (j.kind != JobKind::kLoad) {
    if (const std::string why = motion_refusal(j.kind == JobKind::kStart ? "start" : "move"); !why.empty()) {
      return refuse(id, why);
    }
    if ((j.from.position - hold_pose.position).norm() > 5e-4) {
      return refuse(id, "start refused: the platform moved while the program was checked; try again");
    }
  }
  switch (j.kind) {
    case JobKind::kLoad:
      loaded = LoadedEntry{j.name, j.text, result.trajectory, j.from};
      status.program_name = j.name;
      status.line_count = result.trajectory->line_count;
      status.line = 0;
      status.progress = 0.0;
      status.error_text.clear();
      status.error_line = 0;
      status.error_column = 0;
      spdlog::info("trajectory: loaded '{}' ({} lines, {:.3f} s, {} events)", j.name, result.trajectory->line_count,
                   result.trajectory->duration(), result.trajectory->events.size());
      return answer(id, true, {});
    case JobKind::kStart:
      if (!loaded) return refuse(id, "start refused: no program loaded");
      loaded->trajectory = result.trajectory;
      loaded->planned_from = j.from;
      begin_run(result.trajectory, Activity::kRunning, now);
      status.line_count = result.trajectory->line_count;
      return answer(id, true, {});
    case JobKind::kMove:
      spdlog::info("trajectory: {} planned, {:.3f} s", j.name, result.trajectory->duration());
      begin_run(result.trajectory, Activity::kMoving, now);
      return answer(id, true, {});
  }
}

// With force sensors the first hold is the forward kinematics with the elastic correction (ROMP's
// cables stretch by up to ~45 mm under the platform): a hold latched before the first CableTension
// would sit that far from the platform. The first tensions may arrive a few cycles after the first
// DriveState (discovery); the start waits for them, at most kStartTensionWaitCycles.
bool TrajectoryService::Impl::ready_to_start(const cdpr_DriveState& s) {
  if (!cell.force_sensors.present) return true;
  if (have_tension && s.cycle >= tension.cycle && s.cycle - tension.cycle <= 5) return true;
  if (++start_wait_cycles <= kStartTensionWaitCycles) return false;
  spdlog::warn("trajectory: no CableTension within {} cycles of the first DriveState: holding the pose of the "
               "encoders without the elastic correction",
               kStartTensionWaitCycles);
  return true;
}

void TrajectoryService::Impl::take_side_topics(const cdpr_DriveState& s) {
  cdpr_CableTension t{};
  if (tension_reader.take_latest(t).count > 0) {
    tension = t;
    have_tension = true;
  }
  cdpr_PoseEstimate pe{};
  if (pose_reader.take_latest(pe).count > 0) {
    pose_estimate = pe;
    have_pose_estimate = true;
  }
  cdpr_PayloadEstimate pl{};
  if (payload_reader.take_latest(pl).count > 0 && pl.valid) {
    parts.on_payload(PayloadSample{pl.cycle, pl.mass,
                                   Vec3(pl.center_of_mass[0], pl.center_of_mass[1], pl.center_of_mass[2])});
  }
  std::array<cdpr_IoState, 4> ios{};
  for (;;) {
    const dds::TakeResult r = io_reader.take_all(ios);
    for (std::size_t i = 0; i < r.count; ++i) {
      if (ios[i].unit == 0) {
        io_state = ios[i];
        have_io_state = true;
      }
    }
    if (r.count < ios.size()) break;
  }
  cdpr_TeleopCommand tc{};
  if (teleop_reader.take_latest(tc).count > 0) {
    teleop_command = tc;
    teleop_command.operator_id[sizeof teleop_command.operator_id - 1] = '\0';
    have_teleop = true;
    teleop_rx_cycle = s.cycle;
  }
  if (safety_reader.take_latest(safety_sample).count > 0) have_safety = true;
}

void TrajectoryService::Impl::handle_safety(const cdpr_DriveState& s, double now) {
  const cdpr_SafetyStateKind next = have_safety ? safety_sample->state : cdpr_SAFETY_NORMAL;
  if (next != safety) {
    spdlog::warn("trajectory: SafetyState {} -> {} at cycle {}", safety_name(safety), safety_name(next), s.cycle);
    const cdpr_SafetyStateKind previous = safety;
    safety = next;
    status_dirty = true;
    if (job && job->kind != JobKind::kLoad && next != cdpr_SAFETY_NORMAL) {
      job->discard = true;
      refuse(job->request_id, motion_refusal(job->kind == JobKind::kStart ? "start" : "move"));
    }
    if (next == cdpr_SAFETY_STOPPING) {
      if (in_motion(activity) && activity != Activity::kSafetyStop) {
        begin_safety_stop(now);
      } else if (activity == Activity::kPaused) {
        begin_safety_stop(now);  // at rest: the profile is empty; the program is dropped to LOADED
      }
    } else if (next == cdpr_SAFETY_STOPPED || next == cdpr_SAFETY_FAULT) {
      if (activity != Activity::kIdle) {
        if (activity != Activity::kSafetyStop) begin_safety_stop(now);
        finish_run("safety STOPPED/FAULT: holding at the measured pose");
      }
      hold_after_stop = true;
    } else if (next == cdpr_SAFETY_NORMAL &&
               (previous == cdpr_SAFETY_STOPPED || previous == cdpr_SAFETY_FAULT)) {
      hold_at(measured_pose(s));  // the drives restart from where the platform is (no jump)
    }
  }
  const bool was_sto = sto;
  sto = s.sto;
  if (sto) {
    if (activity != Activity::kIdle) {
      if (activity != Activity::kSafetyStop) {
        status.error_text = "drives in STO at cycle " + std::to_string(s.cycle) + ": motion stopped";
      }
      running.reset();
      cursor.reset();
      running_program = false;
      finish_run("drives in STO");
      status.teleop_operator.clear();
    }
    hold_after_stop = true;
  }
  // While the drives cannot hold (STO, STOPPED, FAULT) the hold follows the measured pose, so the
  // restart is bumpless.
  if (sto || was_sto || safety == cdpr_SAFETY_STOPPED || safety == cdpr_SAFETY_FAULT) {
    hold_at(measured_pose(s));
  }
}

void TrajectoryService::Impl::handle_requests(const cdpr_DriveState& s, double now) {
  for (;;) {
    const dds::TakeResult r = request_reader.take_all(std::span(requests));
    for (std::size_t i = 0; i < r.count; ++i) handle_request(*requests[i], s, now);
    if (r.count < requests.size()) break;
  }
}

void TrajectoryService::Impl::fire_events(std::span<const TrajectoryEvent> events, const cdpr_DriveState& s,
                                          double now) {
  for (const TrajectoryEvent& e : events) {
    switch (e.kind) {
      case EventKind::kMagnetOn:
      case EventKind::kMagnetOff:
        spdlog::info("trajectory: line {}: {} {} at cycle {}", e.line, to_string(e.kind), e.index, s.cycle);
        send_io(e.io_after, cdpr_IO_APPLY_MAGNETS, s.cycle);
        break;
      case EventKind::kJetOn:
      case EventKind::kJetOff:
        spdlog::info("trajectory: line {}: {} at cycle {}", e.line, to_string(e.kind), s.cycle);
        send_io(e.io_after, cdpr_IO_APPLY_WATER_JET, s.cycle);
        break;
      case EventKind::kPause:
        if (activity == Activity::kRunning) {
          spdlog::info("trajectory: line {}: M0 pause at cycle {}", e.line, s.cycle);
          scale = TimeScale{0.0, 0.0, now, 0.0};
          set_activity(Activity::kPaused);
        }
        break;
      case EventKind::kProgramEnd:
        break;
    }
  }
}

void TrajectoryService::Impl::step_runner(double now, double dt) {
  const double r0 = scale.value(now - dt);
  const double r1 = scale.value(now);
  program_time = std::min(program_time + 0.5 * (r0 + r1) * dt, running->duration());
  const std::span<const TrajectoryEvent> events = cursor->advance(program_time, raw);
  const double rd = scale.rate(now);
  current = raw;
  current.twist = raw.twist * r1;
  current.acceleration = raw.acceleration * (r1 * r1) + raw.twist * rd;
  current.tool_axis_speed = raw.tool_axis_speed * r1;
  current.path_speed = raw.path_speed * r1;
  pending_events = events;
}

void TrajectoryService::Impl::compute_setpoint(const cdpr_DriveState& s, double now, double dt) {
  pending_events = {};
  switch (activity) {
    case Activity::kIdle:
    case Activity::kPaused:
      if (activity == Activity::kPaused && running) break;  // keep the path pose exactly
      hold_at(hold_pose);
      break;
    case Activity::kRunning:
    case Activity::kPausing:
    case Activity::kAborting:
    case Activity::kMoving: {
      step_runner(now, dt);
      if (running_program) {
        status.line = raw.line;
        set_work_frame(raw.frame);
        status.progress = running->duration() > 0.0 ? program_time / running->duration() : 1.0;
      }
      break;
    }
    case Activity::kTeleop:
    case Activity::kTeleopStopping: {
      TeleopInput in;
      if (have_teleop) {
        for (int k = 0; k < 6; ++k) in.command(k) = teleop_command.twist[k];
        in.dead_man = teleop_command.dead_man && !teleop_off;
        in.command_age = static_cast<double>(s.cycle - teleop_rx_cycle) / rate;
      }
      TeleopOutput out;
      (void)teleop.update(in, dt, out);
      current.pose = out.pose;
      current.twist = out.twist;
      current.acceleration = out.acceleration;
      current.line = 0;
      break;
    }
    case Activity::kSafetyStop:
      stop.sample(now - stop_start, current);
      break;
  }
}

void TrajectoryService::Impl::track_tool_axis(std::uint64_t cycle) {
  if (!cell.tool_axis.present) return;
  const bool moved = std::abs(current.tool_axis - sent_tool) > 5e-4;
  const bool settled = current.tool_axis_speed == 0.0 && current.tool_axis != sent_tool;
  if ((moved && cycle >= sent_tool_cycle + 10) || settled) {
    send_io(commanded_io, cdpr_IO_APPLY_TOOL_AXIS, cycle);
    sent_tool = current.tool_axis;
    sent_tool_cycle = cycle;
  }
}

void TrajectoryService::Impl::write_part(const PartRecord& r) {
  dds::OwnedSample<cdpr_PartEvent> e;
  e->id = r.id;
  e->kind = r.kind == PartEventKind::kPicked   ? cdpr_PART_EVENT_PICKED
            : r.kind == PartEventKind::kPlaced ? cdpr_PART_EVENT_PLACED
                                               : cdpr_PART_EVENT_DROPPED;
  e->cycle = r.cycle;
  e->stamp_ns = r.stamp_ns;
  dds::assign_string(e->plate_id, r.plate_id);
  dds::assign_string(e->category, r.category);
  e->mass = r.mass;
  for (int k = 0; k < 3; ++k) e->center_of_mass[k] = r.center_of_mass(k);
  const Vec6 pick = xyz_rpy_from_pose(r.pick_pose);
  const Vec6 place = r.place_pose ? xyz_rpy_from_pose(*r.place_pose) : Vec6::Zero();
  for (int k = 0; k < 6; ++k) {
    e->pick_pose[k] = pick(k);
    e->place_pose[k] = place(k);
  }
  e->program_line = r.program_line;
  (void)part_writer.write(*e);
  spdlog::info("trajectory: part {} {} plate '{}' ({}) {:.3f} kg at cycle {}, line {}", r.id, to_string(r.kind),
               r.plate_id, r.category, r.mass, r.cycle, r.program_line);
  if (parts_log.is_open()) {
    nlohmann::json j;
    j["id"] = r.id;
    j["event"] = to_string(r.kind);
    j["cycle"] = r.cycle;
    j["time_s"] = static_cast<double>(r.cycle) / rate;
    j["stamp_ns"] = r.stamp_ns;
    j["cell"] = cell.name;
    j["plate_id"] = r.plate_id;
    j["category"] = r.category;
    j["mass_kg"] = r.mass;
    j["mass_estimated"] = r.mass_estimated;
    j["mass_settled"] = r.mass_settled;
    j["center_of_mass_m"] = {r.center_of_mass.x(), r.center_of_mass.y(), r.center_of_mass.z()};
    j["pick_pose"] = pose_json(r.pick_pose);
    j["place_pose"] = r.place_pose ? pose_json(*r.place_pose) : nlohmann::json(nullptr);
    j["program"] = status.program_name;
    j["program_line"] = r.program_line;
    parts_log << j.dump() << '\n';
    parts_log.flush();
  }
}

void TrajectoryService::Impl::track_parts(const cdpr_DriveState& s) {
  if (!have_io_state || cell.magnets.empty()) return;
  bool holding = false;
  bool on = false;
  const std::size_t n = std::min<std::size_t>(io_state.magnet_count, cdpr_MAX_MAGNETS);
  for (std::size_t i = 0; i < n; ++i) {
    holding = holding || io_state.magnet_holding[i];
    on = on || io_state.magnet_on[i];
  }
  const bool commanded_on = commanded_io.magnets != 0 || on;
  if (auto record = parts.update(s.cycle, s.stamp_ns, holding, commanded_on, current.line,
                                 [&]() { return measured_pose(s); })) {
    write_part(*record);
  }
}

void TrajectoryService::Impl::publish_setpoint(const cdpr_DriveState& s) {
  setpoint.cycle = s.cycle;
  for (int k = 0; k < 3; ++k) setpoint.position[k] = current.pose.position(k);
  const Eigen::Quaterniond q(current.pose.rotation);
  setpoint.orientation[0] = q.w();
  setpoint.orientation[1] = q.x();
  setpoint.orientation[2] = q.y();
  setpoint.orientation[3] = q.z();
  for (int k = 0; k < 6; ++k) {
    setpoint.twist[k] = current.twist(k);
    setpoint.acceleration[k] = current.acceleration(k);
  }
  setpoint.tool_axis = current.tool_axis;
  setpoint.tool_axis_speed = current.tool_axis_speed;
  setpoint.program_line = running_program ? raw.line : 0;
  switch (activity) {
    case Activity::kIdle: setpoint.mode = hold_after_stop ? cdpr_MOTION_MODE_HOLD : cdpr_MOTION_MODE_IDLE; break;
    case Activity::kPaused: setpoint.mode = cdpr_MOTION_MODE_HOLD; break;
    case Activity::kRunning: setpoint.mode = cdpr_MOTION_MODE_PROGRAM; break;
    case Activity::kPausing:
    case Activity::kAborting:
    case Activity::kSafetyStop:
    case Activity::kTeleopStopping: setpoint.mode = cdpr_MOTION_MODE_STOPPING; break;
    case Activity::kMoving: setpoint.mode = cdpr_MOTION_MODE_MOVE_TO; break;
    case Activity::kTeleop: setpoint.mode = cdpr_MOTION_MODE_TELEOP; break;
  }
  (void)setpoint_writer.write(setpoint);
}

void TrajectoryService::Impl::publish_status(std::uint64_t cycle) {
  switch (activity) {
    case Activity::kIdle:
      if (status.state != cdpr_MOTION_STATE_ERROR || loaded) {
        status.state = loaded ? cdpr_MOTION_STATE_LOADED : cdpr_MOTION_STATE_IDLE;
      }
      break;
    case Activity::kRunning: status.state = cdpr_MOTION_STATE_RUNNING; break;
    case Activity::kPaused: status.state = cdpr_MOTION_STATE_PAUSED; break;
    case Activity::kMoving: status.state = cdpr_MOTION_STATE_MOVING; break;
    case Activity::kTeleop: status.state = cdpr_MOTION_STATE_TELEOP; break;
    case Activity::kPausing:
    case Activity::kAborting:
    case Activity::kTeleopStopping:
    case Activity::kSafetyStop: status.state = cdpr_MOTION_STATE_STOPPING; break;
  }
  cdpr_MotionStatus& m = *status_sample;
  m.cycle = cycle;
  m.state = status.state;
  dds::assign_string(m.program_name, status.program_name);
  m.line = status.line;
  m.line_count = status.line_count;
  m.progress = std::clamp(status.progress, 0.0, 1.0);
  dds::assign_string(m.error_text, status.error_text);
  m.error_line = status.error_line;
  m.error_column = status.error_column;
  m.last_request_id = status.last_request_id;
  m.last_request_accepted = status.last_request_accepted;
  dds::assign_string(m.last_request_reason, status.last_request_reason);
  dds::assign_string(m.teleop_operator, status.teleop_operator);
  m.work_offset = status.work_offset;
  for (std::size_t k = 0; k < 4; ++k) m.work_origin[k] = status.work_origin[k];
  dds::assign_string(m.work_piece, status.work_piece);
  (void)status_writer.write(m);
  status_dirty = false;
  status_cycle = cycle;
}

void TrajectoryService::Impl::on_state(const cdpr_DriveState& s) {
  const std::int64_t t0 = runtime::monotonic_now_ns();
  const double now = static_cast<double>(s.cycle) / rate;
  if (started && s.cycle <= last_cycle) return;  // an old or repeated cycle
  const double dt = started ? static_cast<double>(s.cycle - last_cycle) / rate : 1.0 / rate;
  take_side_topics(s);
  if (!started) {
    if (!ready_to_start(s)) return;
    hold_at(measured_pose(s));
    started = true;
    spdlog::info("trajectory: started at cycle {}, holding {}", s.cycle, format_pose(hold_pose));
    status_dirty = true;
  }
  last_cycle = s.cycle;
  handle_safety(s, now);
  handle_requests(s, now);
  poll_job(s, now);
  compute_setpoint(s, now, dt);
  publish_setpoint(s);
  fire_events(pending_events, s, now);
  pending_events = {};
  // Transitions at the end of ramps / programs / stops.
  switch (activity) {
    case Activity::kRunning:
    case Activity::kMoving:
      if (running && cursor->finished(program_time)) {
        if (running_program) status.progress = 1.0;
        finish_run(running_program ? "program finished" : "move finished");
      }
      break;
    case Activity::kPausing:
      if (scale.done(now)) set_activity(Activity::kPaused);
      break;
    case Activity::kAborting:
      if (scale.done(now) || (running && cursor->finished(program_time))) {
        if (commanded_io.jet) {
          IoState io = commanded_io;
          io.jet = false;
          send_io(io, cdpr_IO_APPLY_WATER_JET, s.cycle);
        }
        const bool was_program = running_program;
        finish_run("aborted");
        if (was_program) {
          loaded.reset();
          status.program_name.clear();
          status.line_count = 0;
        }
      }
      break;
    case Activity::kTeleopStopping:
      if (teleop.at_rest()) {
        status.teleop_operator.clear();
        hold_at(teleop.pose());
        set_activity(Activity::kIdle);
      }
      break;
    case Activity::kSafetyStop:
      if (now - stop_start >= stop.duration()) {
        hold_at(current.pose);
        hold_after_stop = true;
        set_activity(Activity::kIdle);
      }
      break;
    case Activity::kIdle:
    case Activity::kPaused:
    case Activity::kTeleop:
      break;
  }
  track_tool_axis(s.cycle);
  track_parts(s);
  const std::uint64_t period = static_cast<std::uint64_t>(options.status_period) * (activity == Activity::kIdle ? 10U : 1U);
  if (status_dirty || s.cycle >= status_cycle + period) publish_status(s.cycle);
  host.statistics().record_against(std::chrono::nanoseconds(runtime::monotonic_now_ns() - t0),
                                   std::chrono::nanoseconds(std::llround(1e9 / rate)));
  host.set_last_cycle(s.cycle);
}

int TrajectoryService::Impl::run() {
  host.set_state(runtime::LifecycleState::ready);
  std::array<dds::WaitSet::Token, 2> fired{};
  bool active = false;
  while (!host.stop_requested()) {
    (void)waitset.wait(std::chrono::milliseconds(100), fired);
    cdpr_DriveState s{};
    if (state_reader.take_latest(s).count == 0) continue;
    on_state(s);
    if (!active) {
      host.set_state(runtime::LifecycleState::active);
      active = true;
    }
  }
  host.set_state(runtime::LifecycleState::stopping);
  return host.finish();
}

TrajectoryService::TrajectoryService(TrajectoryServiceOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
TrajectoryService::~TrajectoryService() = default;
int TrajectoryService::run() { return impl_->run(); }

}  // namespace cdpr::trajectory_service
