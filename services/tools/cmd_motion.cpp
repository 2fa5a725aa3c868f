// cdpr motion: operate cdpr-trajectory over DDS (MotionRequest -> MotionStatus).
//   cdpr motion load FILE|BUILTIN   check and load a G-code file or a built-in program
//   cdpr motion start | pause | resume | abort | home
//   cdpr motion move-to x,y,z,roll,pitch,yaw     [m, deg]  (use `--` before negative values)
//   cdpr motion status [--json]                  the last MotionStatus
//   cdpr motion wait [--timeout s]               until the running program / move ends
// Common options: --cell --domain --partition (live_cell.hpp: the convention of every subcommand
// that talks to a running cell)
// --timeout s (answer wait, default 30 s; wait: default 3600 s) --speed f (move-to/home) --json.
// A request is written once and the MotionStatus echoing its request_id is awaited (bounded):
// prints accepted / refused with the reason. Exit 0 accepted, 1 refused or error (wait: the program
// ended on an error or was stopped), 2 bad usage, 4 timeout / no cdpr-trajectory.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "cdpr/runtime/service/service_options.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"
#include "cli_support.hpp"
#include "live_cell.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

namespace dds = runtime::dds;
using Clock = std::chrono::steady_clock;

struct MotionCliOptions {
  runtime::ServiceOptions service;
  std::string action;
  std::string argument;
  std::optional<double> timeout;  // [s]
  std::optional<double> speed;    // [-]
  std::string operator_id = "cdpr-cli";
  bool json = false;
};

const char* state_name(cdpr_MotionState s) {
  switch (s) {
    case cdpr_MOTION_STATE_IDLE: return "IDLE";
    case cdpr_MOTION_STATE_LOADED: return "LOADED";
    case cdpr_MOTION_STATE_RUNNING: return "RUNNING";
    case cdpr_MOTION_STATE_PAUSED: return "PAUSED";
    case cdpr_MOTION_STATE_MOVING: return "MOVING";
    case cdpr_MOTION_STATE_TELEOP: return "TELEOP";
    case cdpr_MOTION_STATE_STOPPING: return "STOPPING";
    case cdpr_MOTION_STATE_ERROR: return "ERROR";
  }
  return "UNKNOWN";
}

nlohmann::json status_json(const cdpr_MotionStatus& s) {
  nlohmann::json j;
  j["cycle"] = s.cycle;
  j["state"] = state_name(s.state);
  j["program_name"] = std::string(dds::view(s.program_name));
  j["line"] = s.line;
  j["line_count"] = s.line_count;
  j["progress"] = s.progress;
  j["error_text"] = std::string(dds::view(s.error_text));
  j["error_line"] = s.error_line;
  j["error_column"] = s.error_column;
  j["last_request_id"] = s.last_request_id;
  j["last_request_accepted"] = static_cast<bool>(s.last_request_accepted);
  j["last_request_reason"] = std::string(dds::view(s.last_request_reason));
  j["teleop_operator"] = std::string(dds::view(s.teleop_operator));
  return j;
}

void print_status(const cdpr_MotionStatus& s) {
  std::printf("state %s, program '%s', line %d of %d, progress %.1f %%, cycle %llu\n", state_name(s.state),
              std::string(dds::view(s.program_name)).c_str(), s.line, s.line_count, 100.0 * s.progress,
              static_cast<unsigned long long>(s.cycle));
  if (!dds::view(s.error_text).empty()) {
    std::printf("error (line %d, column %d):\n%s\n", s.error_line, s.error_column,
                std::string(dds::view(s.error_text)).c_str());
  }
  if (!dds::view(s.teleop_operator).empty()) {
    std::printf("teleop lease: %s\n", std::string(dds::view(s.teleop_operator)).c_str());
  }
}

bool running_state(cdpr_MotionState s) {
  return s == cdpr_MOTION_STATE_RUNNING || s == cdpr_MOTION_STATE_PAUSED || s == cdpr_MOTION_STATE_MOVING ||
         s == cdpr_MOTION_STATE_STOPPING;
}

class MotionClient {
 public:
  MotionClient(const MotionCliOptions& o, const std::string& partition, double rate)
      : participant_(dds::resolve_domain_config(o.service.domain_id), "cdpr-motion"),
        publisher_(participant_, partition),
        subscriber_(participant_, partition),
        requests_(publisher_, dds::qos_for(dds::TopicKind::motion_request, rate)),
        statuses_(subscriber_, dds::qos_for(dds::TopicKind::motion_status, rate)) {}

  // The newest MotionStatus within `timeout` (nullopt if none).
  bool wait_status(Clock::time_point deadline, dds::OwnedSample<cdpr_MotionStatus>& out) {
    for (;;) {
      if (statuses_.take_latest(out).count > 0) return true;
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      (void)statuses_.wait_for_data(std::min<Clock::duration>(left, std::chrono::milliseconds(100)));
    }
  }
  bool wait_service(Clock::time_point deadline) {
    return requests_.wait_for_readers(1, std::max<Clock::duration>(deadline - Clock::now(), Clock::duration::zero()));
  }
  bool send(const dds::OwnedSample<cdpr_MotionRequest>& request) {
    return requests_.write(*request) == dds::WriteResult::ok;
  }

 private:
  dds::Participant participant_;
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
  dds::Writer<cdpr_MotionRequest> requests_;
  dds::Reader<cdpr_MotionStatus> statuses_;
};

Clock::time_point deadline_after(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

int run_motion(const MotionCliOptions& o) {
  static const char* const kActions[] = {"load", "start", "pause", "resume", "abort", "home", "move-to",
                                         "status", "wait", "teleop-on", "teleop-off"};
  bool known = false;
  for (const char* a : kActions) known = known || o.action == a;
  if (!known) {
    throw CommandFailure("motion: unknown action '" + o.action +
                             "', expected load, start, pause, resume, abort, home, move-to, status, wait, "
                             "teleop-on or teleop-off",
                         2);
  }
  const bool needs_argument = o.action == "load" || o.action == "move-to";
  if (needs_argument && o.argument.empty()) {
    throw CommandFailure("motion " + o.action + ": missing argument (" +
                             (o.action == "load" ? std::string("FILE or built-in program name")
                                                 : std::string("x,y,z,roll,pitch,yaw in m and deg")) + ")",
                         2);
  }
  if (!needs_argument && !o.argument.empty()) {
    throw CommandFailure("motion " + o.action + ": unexpected argument '" + o.argument + "'", 2);
  }
  if (o.timeout && !(*o.timeout > 0.0 && *o.timeout <= 86400.0)) {
    throw CommandFailure("--timeout: " + std::to_string(*o.timeout) + " s, expected in (0, 86400]", 2);
  }
  if (o.speed && !(*o.speed > 0.0 && *o.speed <= 1.0)) {
    throw CommandFailure("--speed: " + std::to_string(*o.speed) + ", expected in (0, 1]", 2);
  }

  // Build the request before touching DDS (usage errors first).
  dds::OwnedSample<cdpr_MotionRequest> request;
  std::string what = o.action;
  if (o.action == "load") {
    namespace fs = std::filesystem;
    request->kind = cdpr_MOTION_REQUEST_LOAD_PROGRAM;
    if (fs::is_regular_file(o.argument)) {
      std::ifstream in(o.argument, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      if (!in) throw CommandFailure("motion load: cannot read '" + o.argument + "'", 2);
      dds::assign_string(request->program_name, o.argument);
      dds::assign_string(request->program_text, ss.str());
    } else if (builtin_program_text(o.argument)) {
      dds::assign_string(request->program_name, o.argument);
      dds::assign_string(request->program_text, "");
    } else {
      throw CommandFailure("motion load: '" + o.argument +
                               "' is not a file nor a built-in program (romp-test-trajectory, rowc-test-line, "
                               "rowc-cleaning, romp-pick-place)",
                           2);
    }
  } else if (o.action == "move-to") {
    request->kind = cdpr_MOTION_REQUEST_MOVE_TO;
    const Pose target = parse_pose(o.argument, "move-to");
    const Vec6 v = xyz_rpy_from_pose(target);
    for (int k = 0; k < 6; ++k) request->target_pose[k] = v(k);
  } else if (o.action == "start") {
    request->kind = cdpr_MOTION_REQUEST_START;
  } else if (o.action == "pause") {
    request->kind = cdpr_MOTION_REQUEST_PAUSE;
  } else if (o.action == "resume") {
    request->kind = cdpr_MOTION_REQUEST_RESUME;
  } else if (o.action == "abort") {
    request->kind = cdpr_MOTION_REQUEST_ABORT;
  } else if (o.action == "home") {
    request->kind = cdpr_MOTION_REQUEST_HOME;
  } else if (o.action == "teleop-on") {
    request->kind = cdpr_MOTION_REQUEST_TELEOP_ON;
  } else if (o.action == "teleop-off") {
    request->kind = cdpr_MOTION_REQUEST_TELEOP_OFF;
  }
  request->speed_fraction = o.speed.value_or(0.0);
  dds::assign_string(request->operator_id, o.operator_id);
  if (request->program_name == nullptr) dds::assign_string(request->program_name, "");
  if (request->program_text == nullptr) dds::assign_string(request->program_text, "");

  const CellModel cell = load_cell_argument(resolve_live_cell(o.service.cell_file, o.service.partition, o.service.domain_id).cell);
  const std::string cell_name = cell.name;
  const double rate = cell.control.rate;
  MotionClient client(o, runtime::resolve_partition(o.service, cell_name), rate);
  dds::OwnedSample<cdpr_MotionStatus> status;

  if (o.action == "status") {
    if (!client.wait_status(deadline_after(o.timeout.value_or(5.0)), status)) {
      throw CommandFailure("motion status: no MotionStatus from cdpr-trajectory within " +
                               std::to_string(o.timeout.value_or(5.0)) + " s",
                           4);
    }
    if (o.json) {
      print_json(status_json(*status));
    } else {
      print_status(*status);
    }
    return 0;
  }
  if (o.action == "wait") {
    const auto deadline = deadline_after(o.timeout.value_or(3600.0));
    bool seen_running = false;
    for (;;) {
      if (!client.wait_status(deadline, status)) {
        throw CommandFailure(std::string("motion wait: ") +
                                 (seen_running ? "timeout while the program runs" : "no MotionStatus from cdpr-trajectory"),
                             4);
      }
      const cdpr_MotionStatus& s = *status;
      if (running_state(s.state)) {
        seen_running = true;
        continue;
      }
      if (o.json) print_json(status_json(s));
      if (s.state == cdpr_MOTION_STATE_ERROR || !dds::view(s.error_text).empty()) {
        if (!o.json) print_status(s);
        throw CommandFailure("motion wait: program ended on an error: " + std::string(dds::view(s.error_text)), 1);
      }
      if (s.progress >= 1.0 || (seen_running && s.state == cdpr_MOTION_STATE_IDLE)) {
        if (!o.json) std::printf("finished: %s\n", std::string(dds::view(s.program_name)).c_str());
        return 0;
      }
      throw CommandFailure(std::string("motion wait: nothing running (state ") + state_name(s.state) + ")", 1);
    }
  }

  const auto deadline = deadline_after(o.timeout.value_or(30.0));
  if (!client.wait_service(deadline)) {
    throw CommandFailure("motion " + what + ": no cdpr-trajectory found (no MotionRequest reader)", 4);
  }
  const auto id = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
  request->request_id = id;
  if (!client.send(request)) throw CommandFailure("motion " + what + ": writing the MotionRequest failed", 1);
  for (;;) {
    if (!client.wait_status(deadline, status)) {
      throw CommandFailure("motion " + what + ": no answer from cdpr-trajectory within the timeout", 4);
    }
    if (status->last_request_id == id) break;
  }
  const cdpr_MotionStatus& s = *status;
  const bool accepted = s.last_request_accepted;
  if (o.json) {
    nlohmann::json j = status_json(s);
    j["request"] = what;
    j["accepted"] = accepted;
    print_json(j);
  } else {
    if (accepted) {
      std::printf("%s accepted\n", what.c_str());
    } else {
      std::printf("%s refused: %s\n", what.c_str(), std::string(dds::view(s.last_request_reason)).c_str());
    }
    print_status(s);
  }
  if (!accepted) throw CommandFailure(what + " refused: " + std::string(dds::view(s.last_request_reason)), 1);
  return 0;
}

void setup(CLI::App& cmd) {
  auto options = std::make_shared<MotionCliOptions>();
  cmd.add_option("action", options->action,
                 "load | start | pause | resume | abort | home | move-to | status | wait | teleop-on | teleop-off")
      ->required();
  cmd.add_option("argument", options->argument, "load: FILE or built-in name; move-to: x,y,z,roll,pitch,yaw [m, deg]");
  cmd.add_option("--cell", options->service.cell_file, kLiveCellHelp);
  cmd.add_option("--domain", options->service.domain_id, "DDS domain id (default: env CDPR_DOMAIN, else 0)")
      ->check(CLI::Range(0U, dds::kMaxDomainId));
  cmd.add_option("--partition", options->service.partition, "DDS partition (default: the cell name)");
  cmd.add_option("--timeout", options->timeout, "[s] bound of the wait (answer: 30, status: 5, wait: 3600)");
  cmd.add_option("--speed", options->speed, "move-to / home: fraction of the cell speed limit, (0, 1]");
  cmd.add_option("--operator", options->operator_id, "operator id sent with the request (default cdpr-cli)");
  cmd.add_flag("--json", options->json, "print the MotionStatus as one JSON object");
  cmd.callback([options] {
    const int code = run_motion(*options);
    if (code != 0) throw CommandFailure("motion failed", code);
  });
}

const CommandRegistration registration{"motion", "Operate cdpr-trajectory (load, start, pause, status, wait...)",
                                       &setup};

}  // namespace
}  // namespace cdpr::tools
