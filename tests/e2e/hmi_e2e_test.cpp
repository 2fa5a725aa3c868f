// End-to-end tests of the operator HMI in a real browser against the whole simulated cell.
//
// The suite starts the launcher (cdpr-launch romp --lockstep, with cdpr-gateway serving the built
// HMI on a free port and a token file of this run: operator, maintainer, viewer) in the test's own
// DDS domain and partition, reads SimTruth / DriveState / SafetyState / MotionStatus itself, and
// runs each browser step of hmi_steps.mjs (Node + playwright-core + Debian Chromium) as a child
// process with a bounded timeout. The steps print time-stamped events (wall clock, ms); the test
// lines its DDS samples up with them and checks the physical effect:
//   1. Render:      the page loads and connects, the 3D canvas is not blank, cables show tension colours;
//   2. Viewer:      a viewer gets a read-only UI (every operator control disabled, e-stop enabled) and
//                   its joystick drag moves nothing;
//   3. GcodeError:  a program with an error shows "line L:C: message" and marks line L (= MotionStatus);
//   4. Joystick:    dead-man (Space) + joystick drag to +x moves the platform (SimTruth) in +x, letting
//                   go of the dead-man brings it to rest (stick still deflected);
//   5. EmergencyStop: the e-stop button stops the cell (SafetyState STOPPED, brakes, STO) and the
//                   HMI shows the cause text of SafetyState.
// The cell is shared by the tests of the suite, which run in this order (the e-stop last).
//
// Pacing: lockstep. The realtime cell supervises 5-cycle (10 ms) deadlines of DriveCommand,
// PlatformSetpoint and DriveState; its services are ordinary (not SCHED_FIFO) processes, and on the
// 2-core CI machine, where Chromium renders the three.js scene in software (SwiftShader) beside
// them, a 10 ms scheduling gap is routine: measured here, the realtime cell stopped itself with
// "DriveCommand missed its 10 ms deadline" within 0.4 s of every reset (load 2 to 7 from other
// builds), so the joystick step never found a cell that moves. In lockstep the sim advances a cycle only once
// control, trajectory, safety and estimation have answered it (cdpr-sim --lockstep-follow), so every
// cycle-derived deadline holds whatever the load; the HMI side is the product's unchanged: the same
// gateway, Foxglove channels, tokens, teleop lease (wall clock, 1 s in this test), dead-man and e-stop path.
// What differs is only the pace: drive time runs at the speed the services manage (measured
// 1.2x real time on the loaded machine, slower while Chromium renders), so durations of the cell
// (stop times) are measured in drive cycles, and the steps wait on what the HMI shows (cell ready,
// "You have control", MotionStatus TELEOP / IDLE), with bounded waits, not on wall-clock sleeps.
// A lockstep cell takes every free cycle of the CPU, so it runs at nice +5 and yields to the
// browser; Chromium runs without CAP_SYS_NICE (see run_step).
// $CDPR_E2E_PACING=realtime runs the suite against the realtime cell (a machine with real-time
// scheduling for the services).
//
// Screenshots: <build>/tests/e2e/screenshots/*.png. Summaries: results_dir()/HmiE2e.*.json.
// Development overrides: $CDPR_E2E_LAUNCHER (another cdpr-launch), $CDPR_E2E_BIN_DIR (--bin-dir),
// $CDPR_HMI_DIR (HMI files, read by the launcher), $CDPR_CHROMIUM (browser).

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"

namespace cdpr::integration {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr double kRateHz = 500.0;                 // [Hz] ROMP drive rate (cell file default)
constexpr double kMinDisplacement = 0.005;        // [m] joystick drag: at least this far along +x
constexpr double kRestSpeed = 0.005;              // [m/s] "at rest" after the e-stop; "moving" before the release
constexpr int kTeleopLeaseMs = 3000;              // [ms] the gateway's teleop lease in this test (see Cell::start)
constexpr double kMaxStopDistance = 0.05;         // [m] travel after the dead-man release: at <= 0.1 m/s, the
                                                  //     release message's stop ramp (the release is an input, not
                                                  //     a stall: the lease does not delay it)
constexpr double kSettleTime = 1.0;               // [s] of drive time after the release: the motion has stopped
constexpr double kSettleBand = 0.005;             // [m] from then on the platform stays this close to where it
                                                  //     settled (ROMP sways ~±2 mm, decaying over seconds)
constexpr double kViewerMaxDisplacement = 0.001;  // [m] a viewer's drag moves nothing
constexpr auto kStepTimeout = 240s;               // one browser step (Chromium start + page + step)
constexpr const char* kSetpriv = "/usr/bin/setpriv";
constexpr const char* kNice = "/usr/bin/nice";
constexpr int kCellNice = 5;                        // niceness of the lockstep cell (see SetUpTestSuite)

std::int64_t wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

fs::path screenshot_dir() { return fs::path(CDPR_E2E_BINARY_DIR) / "screenshots"; }

// A TCP port that was free a moment ago (bind to port 0, read it, close).
std::uint16_t free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof address;
  std::uint16_t port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

std::string random_token() {
  std::random_device device;
  std::ostringstream text;
  for (int i = 0; i < 6; ++i) {
    char part[9];
    std::snprintf(part, sizeof part, "%08x", static_cast<unsigned>(device()));
    text << part;
  }
  return text.str();
}

std::size_t count_lines(const std::string& text, const std::string& needle) {
  std::size_t count = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++count;
  return count;
}

std::string tail(const std::string& text, std::size_t max_lines) {
  std::size_t position = text.size();
  for (std::size_t lines = 0; position > 0 && lines <= max_lines; --position) {
    if (text[position - 1] == '\n') ++lines;
  }
  return text.substr(position);
}

// One SimTruth / DriveState / SafetyState observation with the wall clock of its arrival.
struct TruthSample {
  std::int64_t t_ms = 0;
  std::uint64_t cycle = 0;    // drive cycle
  std::array<double, 3> p{};  // [m]
  double speed = 0.0;         // [m/s] |linear twist|
};
struct DriveSample {
  std::int64_t t_ms = 0;
  std::uint64_t cycle = 0;  // drive cycle
  bool all_brakes = false;
  bool sto = false;
};
struct SafetySample {
  std::int64_t t_ms = 0;
  int state = -1;
  std::vector<std::string> causes;
};

// What a browser step printed and what the test saw on DDS meanwhile.
struct StepRun {
  int exit_code = -1;
  bool timed_out = false;
  std::vector<json> events;
  json result;  // the step's final {"result": ..., "ok": ...}
  std::string stderr_text;
  std::vector<TruthSample> truth;
  std::vector<DriveSample> drives;
  std::vector<SafetySample> safety;
  std::vector<std::string> resets;  // stops the test reset before the step's action (their causes)
  int motion_error_line = 0;
  int motion_error_column = 0;
  std::string motion_error_text;

  [[nodiscard]] std::optional<std::int64_t> event_ms(const std::string& name) const {
    for (const json& event : events) {
      if (event.value("event", "") == name) return event.value("t_ms", std::int64_t{0});
    }
    return std::nullopt;
  }
  // Last truth sample at or before t (the first one if none).
  [[nodiscard]] const TruthSample* truth_at(std::int64_t t_ms) const {
    const TruthSample* best = truth.empty() ? nullptr : &truth.front();
    for (const TruthSample& sample : truth) {
      if (sample.t_ms <= t_ms) best = &sample;
    }
    return best;
  }
  // Drive cycle of the newest DriveState at or before t (0 if none).
  [[nodiscard]] std::uint64_t cycle_at(std::int64_t t_ms) const {
    std::uint64_t cycle = 0;
    for (const DriveSample& sample : drives) {
      if (sample.t_ms <= t_ms) cycle = sample.cycle;
    }
    return cycle;
  }
  [[nodiscard]] std::string describe() const {
    std::ostringstream text;
    text << "exit " << exit_code << (timed_out ? " (timed out)" : "") << ", result " << result.dump();
    if (!stderr_text.empty()) text << "\nstderr:\n" << tail(stderr_text, 15);
    return text.str();
  }
};

class HmiE2e : public ::testing::Test {
 protected:
  // The shared cell.
  struct Cell {
    TestEnvironment env{"romp"};
    std::unique_ptr<launch::ProcessGroup> group;
    std::unique_ptr<DdsProbe> probe;
    struct Readers {
      explicit Readers(const DdsProbe& probe)
          : truths(probe.reader<cdpr_SimTruth>()),
            drives(probe.reader<cdpr_DriveState>()),
            safety(probe.reader<cdpr_SafetyState>()),
            motion(probe.reader<cdpr_MotionStatus>()) {}
      dds::Reader<cdpr_SimTruth> truths;
      dds::Reader<cdpr_DriveState> drives;
      dds::Reader<cdpr_SafetyState> safety;
      dds::Reader<cdpr_MotionStatus> motion;
    };
    std::unique_ptr<Readers> readers;
    std::unique_ptr<dds::Writer<cdpr_SafetyRequest>> reset_writer;  // RESET as the maintainer would press it
    std::uint64_t reset_id = 0;
    std::chrono::steady_clock::time_point next_reset{};
    dds::OwnedSample<cdpr_SafetyState> safety_sample;
    dds::OwnedSample<cdpr_MotionStatus> motion_sample;
    cdpr_SimTruth last_truth{};
    cdpr_DriveState last_drive{};
    bool have_truth = false;
    bool have_drive = false;
    int safety_state = -1;
    std::vector<std::string> safety_causes;
    std::uint16_t port = 0;
    std::string url;
    std::string operator_token, maintainer_token, viewer_token;
    fs::path run_dir;
    std::string startup_error;  // non-empty: the cell did not come up (every test fails with it)
    int step_counter = 0;
  };
  static inline std::unique_ptr<Cell> cell_;

  static void SetUpTestSuite() {
    cell_ = std::make_unique<Cell>();
    Cell& c = *cell_;
    fs::create_directories(screenshot_dir());
    fs::create_directories(c.env.log_directory());
    c.run_dir = c.env.log_directory() / "run";
    c.operator_token = random_token();
    c.maintainer_token = random_token();
    c.viewer_token = random_token();
    const fs::path tokens = c.env.log_directory() / "e2e.tokens";
    {
      std::ofstream out(tokens);
      out << "# tokens of the HMI e2e test run\noperator e2e-operator " << c.operator_token << "\nmaintainer e2e-maintainer "
          << c.maintainer_token << "\nviewer e2e-viewer " << c.viewer_token << "\n";
    }
    fs::permissions(tokens, fs::perms::owner_read | fs::perms::owner_write);  // the gateway refuses 0644
    c.port = free_port();
    if (c.port == 0) {
      c.startup_error = "no free TCP port on 127.0.0.1";
      return;
    }
    c.url = "http://127.0.0.1:" + std::to_string(c.port) + "/";
    c.group = std::make_unique<launch::ProcessGroup>(c.env.group_options());
    // Lockstep unless $CDPR_E2E_PACING=realtime (see the header comment).
    const char* pacing = std::getenv("CDPR_E2E_PACING");
    const std::string mode = pacing != nullptr && std::string(pacing) == "realtime" ? "--realtime" : "--lockstep";
    std::printf("[ pacing   ] the cell runs %s\n", mode.c_str());
    // The headless browser renders in software on the 2 cores it shares with the cell, and its main
    // thread (which also sends the teleop stream) stalls for several hundred milliseconds at times:
    // with the gateway's default 250 ms lease the cell stopped and restarted under the stick 6 times
    // in a 9 s drag, and a 1 s lease still timed out twice in a 25 s drag of a clean-clone CI run
    // (the motion then stayed idle under the held stick). An operator's panel PC draws with its GPU
    // and keeps the default; here the lease (and the bridge's repetition of held input) is
    // kTeleopLeaseMs.
    std::vector<std::string> arguments{mode, "--port", std::to_string(c.port), "--tokens", tokens.string(),
                                       "--run-dir", c.run_dir.string(), "--teleop-lease-timeout-ms",
                                       std::to_string(kTeleopLeaseMs)};
    if (const char* bin = std::getenv("CDPR_E2E_BIN_DIR"); bin != nullptr && *bin != '\0') {
      arguments.insert(arguments.end(), {"--bin-dir", bin});
    }
    launch::ProcessSpec spec = launcher_process(c.env, arguments);
    if (const char* launcher = std::getenv("CDPR_E2E_LAUNCHER"); launcher != nullptr && *launcher != '\0') {
      spec.executable = launcher;
    }
    if (!fs::exists(spec.executable)) {
      c.startup_error = "launcher " + spec.executable.string() + " missing (build cdpr-launch)";
      return;
    }
    // The lockstep cell runs as fast as the CPU lets it, and its pace does not change its results;
    // the browser is interactive (the gateway's teleop lease, the page's timers). On the
    // 2 cores they share, the cell (launcher and services) yields to the browser: nice +kCellNice,
    // as if the HMI ran on its own panel PC.
    if (mode == "--lockstep" && fs::exists(kNice)) {
      spec.arguments.insert(spec.arguments.begin(), {"-n", std::to_string(kCellNice), spec.executable.string()});
      spec.executable = kNice;
    }
    c.group->start(spec);
    const auto ready = c.group->wait_ready({"launcher"}, 240s);
    if (!ready) {
      c.startup_error = "the launcher did not report READY: " + ready.message + "\nlauncher stderr:\n" +
                        c.group->stderr_tail("launcher", 30) + "\ngateway stderr:\n" + gateway_log_tail(40);
      return;
    }
    c.probe = std::make_unique<DdsProbe>(c.env, kRateHz);
    c.readers = std::make_unique<Cell::Readers>(*c.probe);
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < deadline && !(c.have_truth && c.have_drive && c.safety_state == cdpr_SAFETY_NORMAL)) {
      poll(nullptr);
      std::this_thread::sleep_for(20ms);
    }
    if (!c.have_truth || !c.have_drive) {
      c.startup_error = "no SimTruth / DriveState from the cell within 60 s";
    } else if (c.safety_state != cdpr_SAFETY_NORMAL) {
      // Not fatal: the steps that need motion reset first (ensure_normal), the others run anyway.
      std::string causes;
      for (const std::string& cause : c.safety_causes) causes += "\n  " + cause;
      std::printf("[ warning  ] the cell is not NORMAL after start (SafetyState %d):%s\n", c.safety_state, causes.c_str());
    }
  }

  static void TearDownTestSuite() {
    if (cell_ && cell_->group) {
      cell_->group->kill("launcher", SIGTERM);
      (void)cell_->group->wait_exit("launcher", 60s);
    }
    cell_.reset();
  }

  void SetUp() override {
    ASSERT_TRUE(cell_ != nullptr);
    ASSERT_TRUE(cell_->startup_error.empty()) << "the cell did not start: " << cell_->startup_error;
  }

  // The causes of the newest SafetyState, "; "-separated.
  static std::string causes_text() {
    std::string causes;
    for (const std::string& cause : cell_->safety_causes) causes += (causes.empty() ? "" : "; ") + cause;
    return causes.empty() ? "(no cause listed)" : causes;
  }

  // One RESET (at most one a second) when the cell is stopped and safety allows a reset; true if sent.
  static bool reset_if_stopped(const char* why) {
    Cell& c = *cell_;
    if (c.safety_state == cdpr_SAFETY_NORMAL || !c.safety_sample->reset_allowed) return false;
    if (std::chrono::steady_clock::now() < c.next_reset) return false;
    if (!c.reset_writer) {
      c.reset_writer = std::make_unique<dds::Writer<cdpr_SafetyRequest>>(c.probe->writer<cdpr_SafetyRequest>());
      (void)c.reset_writer->wait_for_readers(1, kDiscoveryTimeout);
    }
    dds::OwnedSample<cdpr_SafetyRequest> reset;
    reset->request_id = ++c.reset_id;
    reset->kind = cdpr_SAFETY_REQUEST_RESET;
    dds::assign_string(reset->operator_id, "e2e-maintainer");
    dds::assign_string(reset->reason, why);
    (void)c.reset_writer->write(*reset);
    c.next_reset = std::chrono::steady_clock::now() + 1s;
    return true;
  }

  // The cell NORMAL again after a stop the test did not cause (on a loaded machine a service can
  // miss a deadline or a liveliness lease): a RESET as the maintainer would press it, once every
  // cause has cleared. Returns the causes of the stop that was reset ("" when the cell was NORMAL).
  static std::string ensure_normal(std::chrono::seconds timeout) {
    Cell& c = *cell_;
    poll(nullptr);
    if (c.safety_state == cdpr_SAFETY_NORMAL) return {};
    const std::string causes = causes_text();
    std::printf("[ warning  ] the cell is not NORMAL before the step (%s); resetting it\n", causes.c_str());
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline && c.safety_state != cdpr_SAFETY_NORMAL) {
      (void)reset_if_stopped("HMI e2e test: reset before the next step");
      std::this_thread::sleep_for(20ms);
      poll(nullptr);
    }
    return causes;
  }

  static std::string gateway_log_tail(std::size_t lines) {
    if (!cell_) return {};
    const std::string text = read_text(cell_->run_dir / "gateway.stderr.log") + read_text(cell_->run_dir / "gateway.stdout.log");
    return text.empty() ? "(no gateway log in " + cell_->run_dir.string() + ")" : tail(text, lines);
  }

  // Takes the newest samples of every topic; records them into `run` when given.
  static void poll(StepRun* run) {
    Cell& c = *cell_;
    const std::int64_t now = wall_ms();
    cdpr_SimTruth truth{};
    if (c.readers->truths.take_latest(truth).count > 0) {
      c.last_truth = truth;
      c.have_truth = true;
      if (run) {
        run->truth.push_back({now, truth.cycle, {truth.position[0], truth.position[1], truth.position[2]},
                              std::hypot(truth.twist[0], truth.twist[1], truth.twist[2])});
      }
    }
    cdpr_DriveState drive{};
    if (c.readers->drives.take_latest(drive).count > 0) {
      c.last_drive = drive;
      c.have_drive = true;
      if (run) {
        bool brakes = true;
        for (bool engaged : drive.brake_engaged) brakes = brakes && engaged;
        run->drives.push_back({now, drive.cycle, brakes, drive.sto});
      }
    }
    if (c.readers->safety.take_latest(c.safety_sample).count > 0) {
      c.safety_state = static_cast<int>(c.safety_sample->state);
      c.safety_causes.clear();
      for (std::uint32_t i = 0; i < c.safety_sample->causes._length; ++i) {
        c.safety_causes.emplace_back(dds::view(c.safety_sample->causes._buffer[i].text));
      }
      if (run) run->safety.push_back({now, c.safety_state, c.safety_causes});
    }
    if (c.readers->motion.take_latest(c.motion_sample).count > 0 && run && c.motion_sample->error_line > 0) {
      run->motion_error_line = c.motion_sample->error_line;
      run->motion_error_column = c.motion_sample->error_column;
      run->motion_error_text = std::string(dds::view(c.motion_sample->error_text));
    }
  }

  // Runs `node hmi_steps.mjs STEP ...` with `token`, sampling DDS until it ends (bounded), then
  // `extra_ms` more. With `keep_normal_until` (an event of the step): until the step prints it, a
  // stop of the cell (not of the test's making: the steps that need a NORMAL cell act only once
  // the page shows it ready) is reset as the maintainer would, and recorded in StepRun::resets;
  // from the event on the cell is left alone and the test checks it stays NORMAL.
  static StepRun run_step(const std::string& step, const std::string& token, std::vector<std::string> extra = {},
                          std::int64_t extra_ms = 0, const std::string& keep_normal_until = {}) {
    Cell& c = *cell_;
    StepRun run;
    launch::ProcessSpec spec;
    spec.name = "browser-" + std::to_string(++c.step_counter) + "-" + step;
    spec.executable = CDPR_E2E_NODE;
    spec.arguments = {(fs::path(CDPR_E2E_SOURCE_DIR) / "hmi_steps.mjs").string(), step, "--url", c.url, "--screenshots",
                      screenshot_dir().string()};
    spec.arguments.insert(spec.arguments.end(), extra.begin(), extra.end());
    spec.environment = {"CDPR_E2E_TOKEN=" + token};
    // Chromium raises its browser and GPU processes to nice -8 when it may (root with CAP_SYS_NICE, as
    // on a CI runner as root; not in a default Docker container, not for an operator's desktop session),
    // and its software rasterizer then takes the CPU from the cell. Run it as an operator's PC
    // would: without CAP_SYS_NICE.
    if (::geteuid() == 0 && fs::exists(kSetpriv)) {
      spec.arguments.insert(spec.arguments.begin(), {"--bounding-set=-sys_nice", "--inh-caps=-sys_nice", spec.executable.string()});
      spec.executable = kSetpriv;
    }
    c.group->start(spec);
    const auto deadline = std::chrono::steady_clock::now() + kStepTimeout;
    bool guarding = !keep_normal_until.empty();
    const std::string marker = "\"event\":\"" + keep_normal_until + "\"";
    const fs::path step_stdout = c.group->info(spec.name).stdout_log;
    bool reported = false;
    while (c.group->running(spec.name)) {
      if (std::chrono::steady_clock::now() > deadline) {
        run.timed_out = true;
        c.group->kill(spec.name, SIGKILL);
        break;
      }
      poll(&run);
      const bool reset_due = c.safety_sample->reset_allowed && std::chrono::steady_clock::now() >= c.next_reset;
      if (guarding && c.safety_state != cdpr_SAFETY_NORMAL && (!reported || reset_due)) {
        // The step prints the marker (synchronously, to a file) before it acts: read right before
        // each reset, so a stop the step caused (the e-stop) is never reset.
        if (read_text(step_stdout).find(marker) != std::string::npos) {
          guarding = false;
        } else {
          if (!reported) {
            run.resets.push_back(causes_text());
            std::printf("[ warning  ] the cell stopped before the step's '%s' (%s); resetting it\n", keep_normal_until.c_str(),
                        causes_text().c_str());
            reported = true;
          }
          (void)reset_if_stopped("HMI e2e test: the cell stopped before the step's action; reset");
        }
      } else if (c.safety_state == cdpr_SAFETY_NORMAL) {
        reported = false;
      }
      std::this_thread::sleep_for(4ms);
    }
    const auto status = c.group->wait_exit(spec.name, 10s);
    run.exit_code = exit_code(status);
    const std::int64_t end = wall_ms() + extra_ms;
    while (wall_ms() < end) {
      poll(&run);
      std::this_thread::sleep_for(4ms);
    }
    const launch::ProcessInfo info = c.group->info(spec.name);
    std::istringstream out(read_text(info.stdout_log));
    for (std::string line; std::getline(out, line);) {
      if (line.empty() || line.front() != '{') continue;
      json parsed = json::parse(line, nullptr, false);
      if (parsed.is_discarded()) continue;
      if (parsed.contains("result")) {
        run.result = parsed;
      } else {
        run.events.push_back(std::move(parsed));
      }
    }
    run.stderr_text = read_text(info.stderr_log);
    return run;
  }

  static json problems(const StepRun& run) { return run.result.value("result", json::object()).value("problems", json::array()); }
};

TEST_F(HmiE2e, PageLoadsAndRendersTheCellWithTensionColours) {
  TestSummary summary;
  const StepRun run = run_step("render", cell_->operator_token);
  summary["browser"] = run.result;
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  const json& r = run.result["result"];
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe() << "\ngateway log:\n"
                              << gateway_log_tail(20);
  EXPECT_GE(r.value("canvas", json::object()).value("count", 0), 2000) << "3D canvas blank";
  const json cables = r.value("cable_pixels", json::object());
  EXPECT_GE(cables.value("ok", 0) + cables.value("near", 0) + cables.value("limit", 0), 50)
      << "no cable drawn in a tension colour (grey = the snapshot has no tensions): " << cables.dump()
      << ", levels: " << r.value("cable_levels", json()).dump();
  // The safety panel shows the cell's SafetyState (NORMAL unless the loaded machine already made a
  // realtime service miss a deadline).
  EXPECT_NE(r.value("safety_state", "SAFETY_STATE_UNKNOWN"), "SAFETY_STATE_UNKNOWN") << "the HMI shows no SafetyState";
  summary["dds_safety_state"] = cell_->safety_state;
}

TEST_F(HmiE2e, ViewerGetsAReadOnlyUiAndCannotMoveTheCell) {
  TestSummary summary;
  const StepRun run = run_step("viewer", cell_->viewer_token, {"--hold-ms", "2000"}, 500);
  summary["browser"] = run.result;
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe();
  const json& r = run.result["result"];
  EXPECT_NE(r.value("role", "").find("Viewer"), std::string::npos) << r.dump();
  const auto down = run.event_ms("drag_start");
  const auto end = run.event_ms("drag_end");
  ASSERT_TRUE(down && end) << run.describe();
  const TruthSample* a = run.truth_at(*down);
  const TruthSample* b = run.truth_at(*end + 300);
  ASSERT_TRUE(a && b) << "no SimTruth during the step";
  const double moved = std::hypot(b->p[0] - a->p[0], b->p[1] - a->p[1], b->p[2] - a->p[2]);
  summary["viewer_drag_displacement_m"] = moved;
  EXPECT_LT(moved, kViewerMaxDisplacement) << "the platform moved while a viewer dragged the joystick";
}

TEST_F(HmiE2e, ProgramWithAnErrorShowsTheErrorAndItsLine) {
  TestSummary summary;
  const fs::path program = fs::path(CDPR_E2E_GCODE_DIR) / "bad" / "unknown_word.ngc";
  const StepRun run = run_step("gcode-error", cell_->operator_token, {"--gcode", program.string()}, 300);
  summary["browser"] = run.result;
  summary["motion_error"] = {{"line", run.motion_error_line}, {"column", run.motion_error_column}, {"text", run.motion_error_text}};
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe() << "\ngateway log:\n"
                              << gateway_log_tail(20);
  const json& r = run.result["result"];
  const std::string shown = r.value("error_text", "");
  // The program's error is on line 2 (tests/data/gcode/bad/unknown_word.ngc, as the launcher test says: 2:15).
  EXPECT_NE(shown.find("line 2:"), std::string::npos) << "HMI error text: \"" << shown << "\"";
  EXPECT_EQ(r.value("error_line_mark", json()).dump(), "\"2\"") << "the editor does not mark line 2 in red";
  // cdpr-trajectory rejected it with the same position (MotionStatus).
  EXPECT_EQ(run.motion_error_line, 2) << "MotionStatus error line (0: no MotionStatus with an error seen; "
                                      << "the load may not have reached cdpr-trajectory)";
  if (run.motion_error_line > 0) {
    const std::string position = "line " + std::to_string(run.motion_error_line) + ":" + std::to_string(run.motion_error_column);
    EXPECT_NE(shown.find(position), std::string::npos) << "HMI shows \"" << shown << "\", MotionStatus says " << position << ": "
                                                       << run.motion_error_text;
  }
}

TEST_F(HmiE2e, JoystickWithTheDeadManMovesThePlatformAndLettingGoStopsIt) {
  TestSummary summary;
  summary["reset_before"] = ensure_normal(60s);
  ASSERT_EQ(cell_->safety_state, cdpr_SAFETY_NORMAL) << "the cell is not NORMAL before the joystick test";
  // Hold 3 s once the cell follows the stick; after the release wait (at most 20 s) for the HMI to
  // show the motion ended and the platform still for 2 s, the stick still deflected.
  const std::size_t lease_timeouts_before = count_lines(gateway_log_tail(100000), "teleop lease released: no input");
  const StepRun run = run_step("joystick", cell_->operator_token,
                               {"--hold-ms", "3000", "--after-ms", "2000", "--stop-timeout-ms", "20000"}, 300, "ready_shown");
  summary["browser"] = run.result;
  summary["resets_before_the_drag"] = run.resets;
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe() << "\ngateway log:\n"
                              << gateway_log_tail(20);
  const auto down = run.event_ms("deadman_down");
  const auto up = run.event_ms("deadman_up");
  const auto end = run.event_ms("drag_end");
  ASSERT_TRUE(down && up && end) << "missing events: " << run.describe();
  // Safety stayed NORMAL from the dead-man press to the end (no stop of the cell's own making).
  std::vector<std::string> stop_causes;
  for (const SafetySample& s : run.safety) {
    if (s.t_ms >= *down && s.state != cdpr_SAFETY_NORMAL && stop_causes.empty()) stop_causes = s.causes;
  }
  summary["stop_causes_during_step"] = stop_causes;
  EXPECT_TRUE(stop_causes.empty()) << "the cell stopped during the joystick step: " << json(stop_causes).dump();
  const TruthSample* start = run.truth_at(*down);
  const TruthSample* release = run.truth_at(*up);
  ASSERT_TRUE(start && release) << "no SimTruth during the step";
  const std::array<double, 3> d{release->p[0] - start->p[0], release->p[1] - start->p[1], release->p[2] - start->p[2]};
  double peak_speed = 0.0;
  for (const TruthSample& s : run.truth) {
    if (s.t_ms >= *down && s.t_ms <= *up) peak_speed = std::max(peak_speed, s.speed);
  }
  // Stop: after the release the platform travels at most kMaxStopDistance, and from kSettleTime
  // of drive time on, with the stick still deflected, it stays within kSettleBand of where it
  // settled (the suspended platform sways after the stop; the sway decays, it does not travel).
  const TruthSample* at_end = run.truth_at(*end);
  ASSERT_TRUE(at_end != nullptr);
  const auto distance = [](const TruthSample& a, const TruthSample& b) {
    return std::hypot(b.p[0] - a.p[0], b.p[1] - a.p[1], b.p[2] - a.p[2]);
  };
  const std::uint64_t settle_cycle = release->cycle + static_cast<std::uint64_t>(kSettleTime * kRateHz);
  double stop_distance = 0.0;  // [m] largest distance from the release position
  double band = 0.0;           // [m] largest distance from the position at the stick release, after settling
  std::size_t settled_samples = 0;
  double speed_at_end = 0.0;
  for (const TruthSample& s : run.truth) {
    if (s.t_ms < *up || s.t_ms > *end) continue;
    stop_distance = std::max(stop_distance, distance(*release, s));
    if (s.cycle >= settle_cycle) {
      band = std::max(band, distance(*at_end, s));
      ++settled_samples;
    }
    speed_at_end = s.speed;
  }
  const double drift = distance(*release, *at_end);
  const double observed_s = (static_cast<double>(at_end->cycle) - static_cast<double>(release->cycle)) / kRateHz;
  const double held_drive_s = (static_cast<double>(release->cycle) - static_cast<double>(start->cycle)) / kRateHz;
  summary["displacement_m"] = d;
  summary["held_drive_time_s"] = held_drive_s;
  summary["held_wall_time_s"] = (*up - *down) / 1000.0;
  summary["peak_speed_m_s"] = peak_speed;
  summary["stop_distance_m"] = stop_distance;
  summary["settled_band_m"] = band;
  summary["settled_samples"] = settled_samples;
  summary["observed_after_release_s"] = observed_s;
  summary["speed_at_stick_release_m_s"] = speed_at_end;
  summary["motion_after_release_m"] = drift;
  summary["samples"] = run.truth.size();
  // The motion after the release, every 0.1 s of drive time: [s, speed m/s, x m].
  json after_release = json::array();
  double next_t = 0.0;
  for (const TruthSample& s : run.truth) {
    if (s.cycle < release->cycle) continue;
    const double t = (static_cast<double>(s.cycle) - static_cast<double>(release->cycle)) / kRateHz;
    if (t + 1e-9 < next_t) continue;
    after_release.push_back({std::round(t * 1000.0) / 1000.0, s.speed, s.p[0]});
    next_t = t + 0.1;
  }
  summary["after_release"] = after_release;
  summary["hmi_displacement_m"] = run.result["result"].value("hmi_displacement_m", json());
  std::printf("[ figures  ] joystick: displacement (%.4f, %.4f, %.4f) m in %.2f s of drive time (%.2f s wall), peak speed "
              "%.4f m/s; after the dead-man release: %.4f m travel at most, then within %.4f m for %.2f s of drive time with "
              "the stick still deflected (%.4f m/s at the end)\n",
              d[0], d[1], d[2], held_drive_s, (*up - *down) / 1000.0, peak_speed, stop_distance, band,
              observed_s - kSettleTime, speed_at_end);
  // It was moving when the dead-man was let go (within the last 0.5 s of drive time before).
  double speed_before_release = 0.0;
  for (const TruthSample& s : run.truth) {
    if (s.t_ms <= *up && s.cycle + static_cast<std::uint64_t>(kRateHz / 2) >= release->cycle) {
      speed_before_release = std::max(speed_before_release, s.speed);
    }
  }
  summary["speed_before_release_m_s"] = speed_before_release;
  // The browser's teleop stream stalled for longer than the lease timeout this often (the gateway
  // released the lease and stopped the cell; the next input took it again).
  summary["lease_timeouts"] = count_lines(gateway_log_tail(100000), "teleop lease released: no input") - lease_timeouts_before;
  EXPECT_GT(d[0], kMinDisplacement) << "the platform did not move along +x while the joystick was dragged to the right";
  EXPECT_GT(speed_before_release, kRestSpeed) << "the platform was not moving when the dead-man was let go";
  EXPECT_GT(d[0], 2.0 * std::hypot(d[1], d[2])) << "the motion is not along the drag direction";
  EXPECT_LT(stop_distance, kMaxStopDistance) << "the platform travelled too far after the dead-man was let go";
  ASSERT_GE(observed_s, kSettleTime + 0.5) << "the stick was released too soon after the dead-man to see the platform settle";
  EXPECT_GT(settled_samples, 10U);
  EXPECT_LT(band, kSettleBand) << "the platform kept moving with the dead-man released and the stick still deflected";
  // The HMI's displayed pose (PoseEstimate of the snapshot) moved along +x as well.
  const json shown = run.result["result"].value("hmi_displacement_m", json());
  EXPECT_TRUE(shown.is_number() && shown.get<double>() > kMinDisplacement)
      << "the HMI's displayed pose did not follow the platform: " << shown.dump();
}

TEST_F(HmiE2e, EmergencyStopButtonStopsTheCellAndShowsTheCause) {
  TestSummary summary;
  summary["reset_before"] = ensure_normal(60s);
  ASSERT_EQ(cell_->safety_state, cdpr_SAFETY_NORMAL) << "the cell is not NORMAL before the e-stop test";
  const StepRun run = run_step("estop", cell_->operator_token, {}, 1500, "ready_shown");
  summary["browser"] = run.result;
  summary["resets_before_the_click"] = run.resets;
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe() << "\ngateway log:\n"
                              << gateway_log_tail(20);
  // From the moment the click starts (the HMI sends the e-stop on pointerdown, inside the click).
  const auto clicked = run.event_ms("estop_pressing");
  ASSERT_TRUE(clicked && run.event_ms("estop_clicked")) << run.describe();
  std::optional<std::int64_t> stopping_ms, stopped_ms, brakes_ms;
  std::vector<std::string> dds_causes;
  int state_before_click = -1;
  for (const SafetySample& s : run.safety) {
    if (s.t_ms < *clicked) state_before_click = s.state;
  }
  summary["state_before_click"] = state_before_click;
  EXPECT_NE(state_before_click, static_cast<int>(cdpr_SAFETY_STOPPING)) << "the cell was already stopping before the click";
  EXPECT_NE(state_before_click, static_cast<int>(cdpr_SAFETY_STOPPED))
      << "the cell was already STOPPED before the e-stop click: the e-stop's own effect is not measured";
  for (const SafetySample& s : run.safety) {
    if (s.t_ms + 50 < *clicked) continue;
    if ((s.state == cdpr_SAFETY_STOPPING || s.state == cdpr_SAFETY_STOPPED) && !stopping_ms) stopping_ms = s.t_ms;
    if (s.state == cdpr_SAFETY_STOPPED && !stopped_ms) stopped_ms = s.t_ms;
    if (s.state != cdpr_SAFETY_NORMAL) dds_causes = s.causes;
  }
  std::optional<std::uint64_t> brakes_cycle;
  for (const DriveSample& s : run.drives) {
    if (s.t_ms >= *clicked && s.all_brakes && s.sto && !brakes_ms) {
      brakes_ms = s.t_ms;
      brakes_cycle = s.cycle;
    }
  }
  const std::uint64_t click_cycle = run.cycle_at(*clicked);
  const auto seconds = [&](const std::optional<std::int64_t>& t) { return t ? json((*t - *clicked) / 1000.0) : json(); };
  const json brakes_drive_s =
      brakes_cycle && click_cycle > 0 ? json((static_cast<double>(*brakes_cycle) - static_cast<double>(click_cycle)) / kRateHz) : json();
  summary["stop_seen_s"] = seconds(stopping_ms);
  summary["stopped_s"] = seconds(stopped_ms);
  summary["brakes_and_sto_s"] = seconds(brakes_ms);
  summary["brakes_and_sto_drive_time_s"] = brakes_drive_s;
  summary["dds_causes"] = dds_causes;
  std::printf("[ figures  ] e-stop: SafetyState stop after %s s, STOPPED after %s s, all brakes + STO after %s s (wall clock from "
              "the click; %s s of drive time)\n",
              seconds(stopping_ms).dump().c_str(), seconds(stopped_ms).dump().c_str(), seconds(brakes_ms).dump().c_str(),
              brakes_drive_s.dump().c_str());
  ASSERT_TRUE(stopping_ms.has_value()) << "no SafetyState STOPPING/STOPPED after the e-stop click";
  EXPECT_TRUE(stopped_ms.has_value()) << "SafetyState never reached STOPPED";
  EXPECT_TRUE(brakes_ms.has_value()) << "DriveState never showed every brake engaged with STO";
  if (!run.truth.empty()) {
    EXPECT_LT(run.truth.back().speed, kRestSpeed) << "the platform is not at rest after the e-stop";
  }
  // The cause is the operator's e-stop, and the HMI shows the cause text of SafetyState.
  ASSERT_FALSE(dds_causes.empty()) << "SafetyState has no cause";
  const std::string estop_cause = "Operator e-stop pressed by e2e-operator";
  EXPECT_NE(std::find(dds_causes.begin(), dds_causes.end(), estop_cause), dds_causes.end())
      << "SafetyState does not name the operator's e-stop: " << json(dds_causes).dump();
  const json shown = run.result["result"].value("causes", json::array());
  bool found = false;
  bool estop_shown = false;
  for (const json& text : shown) {
    const std::string line = text.get<std::string>();
    for (const std::string& cause : dds_causes) {
      if (line.find(cause) != std::string::npos) found = true;
    }
    if (line.find(estop_cause) != std::string::npos) estop_shown = true;
  }
  EXPECT_TRUE(found) << "the HMI causes " << shown.dump() << " do not include the SafetyState causes " << json(dds_causes).dump();
  EXPECT_TRUE(estop_shown) << "the HMI does not show \"" << estop_cause << "\": " << shown.dump();
}

// A killed service (the launcher's interactive run restarts it): the Safety panel names it, with
// the time the cause began, the stop type and what is needed to resume, readable at 1366x768 and
// 1920x1080 (after the e-stop test: the cell is stopped already, the new cause joins the list).
TEST_F(HmiE2e, AKilledServiceIsNamedReadablyInTheSafetyPanel) {
  TestSummary summary;
  const int estimation = find_process("cdpr-estimation", cell_->env.partition());
  ASSERT_GT(estimation, 0) << "no cdpr-estimation of this cell";
  ASSERT_EQ(::kill(estimation, SIGKILL), 0);
  const StepRun run = run_step("cause", cell_->operator_token, {"--expect-cause", "The estimation service"});
  summary["browser"] = run.result;
  ASSERT_FALSE(run.result.is_null()) << "the browser step printed no result: " << run.describe();
  EXPECT_EQ(run.exit_code, 0) << "problems: " << problems(run).dump() << "\n" << run.describe();
  // The launcher brought the service back (interactive run).
  bool back = false;
  for (int i = 0; i < 300 && !back; ++i) {
    const int now = find_process("cdpr-estimation", cell_->env.partition());
    back = now > 0 && now != estimation;
    if (!back) std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(back) << "cdpr-estimation was not restarted";
}

}  // namespace
}  // namespace cdpr::integration
