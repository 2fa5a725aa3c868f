#include "cdpr/launcher/launcher.hpp"

#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <stdexcept>
#include <thread>

#include "cdpr/launcher/run_recorder.hpp"
#include "cdpr/launcher/service_plan.hpp"
#include "cdpr/launcher/systemd_units.hpp"
#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/launch/process_group.hpp"
#include "cdpr/control/control_cycle.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/sim/sim_setup.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"

#ifndef CDPR_SOURCE_DIR
#define CDPR_SOURCE_DIR ""
#endif

namespace cdpr::launcher {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr int kExitCompleted = 0;
constexpr int kExitNotCompleted = 1;
constexpr int kExitUsage = 2;
constexpr int kExitConfiguration = 3;
constexpr int kExitRejected = 4;
constexpr auto kRestartDelay = std::chrono::seconds(2);  // --restart-services: exit -> new start
// A service lost in an experiment run: longest wait for cdpr-safety's cause naming it (liveliness
// lease 250 ms and the topic deadlines are far inside).
constexpr auto kSafetyCauseWait = std::chrono::milliseconds(3000);

struct StartupError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

fs::path self_directory() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::current_path() : exe.parent_path();
}

// The installation prefix of this cdpr-launch (<prefix>/bin/cdpr-launch).
fs::path install_prefix() { return fs::weakly_canonical(self_directory() / ".."); }

// romp / rowc -> <prefix>/share/cdpr/cells/<name>.textproto when installed, else the source
// tree's deploy/cells/<name>.textproto (build tree).
fs::path resolve_cell_file(const std::string& cell) {
  if (fs::exists(cell)) return fs::absolute(cell);
  const bool plain_name = !cell.empty() && cell.find('/') == std::string::npos && cell.find('.') == std::string::npos;
  if (plain_name) {
    const std::array<fs::path, 2> candidates{install_prefix() / "share" / "cdpr" / "cells" / (cell + ".textproto"),
                                             fs::path(CDPR_SOURCE_DIR) / "deploy" / "cells" / (cell + ".textproto")};
    for (const fs::path& candidate : candidates) {
      if (fs::exists(candidate)) return fs::weakly_canonical(candidate);
    }
  }
  throw std::invalid_argument("cell '" + cell + "': neither a cell file nor a reference cell (romp, rowc)");
}

// The service executable `name` (cdpr-sim ...): next to cdpr-launch (installed), else in the build
// tree (<bin>/services/<service>/, <bin>/gateway/).
fs::path find_executable(const LaunchOptions& options, const ServiceLaunch& service) {
  const fs::path bin = options.bin_dir.empty() ? self_directory() / ".." / ".." : options.bin_dir;
  const std::array<fs::path, 4> candidates{self_directory() / service.executable,
                                           bin / "services" / service.name / service.executable,
                                           bin / "gateway" / service.executable, bin / service.executable};
  for (const fs::path& candidate : candidates) {
    if (fs::exists(candidate) && ::access(candidate.c_str(), X_OK) == 0) return fs::weakly_canonical(candidate);
  }
  throw StartupError("executable " + service.executable + " not found (looked next to cdpr-launch and under " +
                     bin.string() + "); build it with deploy/build");
}

fs::path find_hmi_dir(const LaunchOptions& options) {
  if (const char* env = std::getenv("CDPR_HMI_DIR"); env != nullptr && *env != '\0') return env;
  const fs::path bin = options.bin_dir.empty() ? self_directory() / ".." / ".." : options.bin_dir;
  const std::array<fs::path, 2> candidates{install_prefix() / "share" / "cdpr" / "hmi", bin / "hmi" / "dist"};
  for (const fs::path& candidate : candidates) {
    if (fs::exists(candidate / "index.html")) return fs::weakly_canonical(candidate);
  }
  return {};
}

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  std::ostringstream text;
  text << std::put_time(&local, "%Y%m%d-%H%M%S");
  return text.str();
}

std::string random_token() {
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  std::array<unsigned char, 24> bytes{};
  urandom.read(reinterpret_cast<char*>(bytes.data()), bytes.size());
  if (!urandom) throw StartupError("cannot read /dev/urandom for the gateway tokens");
  std::ostringstream text;
  for (const unsigned char b : bytes) text << std::hex << std::setw(2) << std::setfill('0') << static_cast<int>(b);
  return text.str();
}

struct Tokens {
  fs::path file;
  std::string operator_token;
  std::string maintainer_token;
};

// A token file of this run only (mode 0600): an operator, a maintainer and a viewer.
Tokens write_tokens(const fs::path& run_dir) {
  Tokens tokens{run_dir / "gateway.tokens", random_token(), random_token()};
  {
    std::ofstream out(tokens.file);
    out << "# tokens of this run only (generated by deploy/run); role name token\n"
        << "operator operator " << tokens.operator_token << "\n"
        << "maintainer maintainer " << tokens.maintainer_token << "\n"
        << "viewer viewer " << random_token() << "\n";
    if (!out) throw StartupError("cannot write " + tokens.file.string());
  }
  ::chmod(tokens.file.c_str(), S_IRUSR | S_IWUSR);
  return tokens;
}

// A program argument: an existing file, else a built-in name.
std::pair<std::string, std::string> program_request(const std::string& program) {
  if (fs::exists(program)) {
    std::ifstream in(program, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) throw std::invalid_argument("--program " + program + ": cannot read the file");
    return {fs::path(program).filename().string(), text.str()};
  }
  const auto names = builtin_program_names();
  if (std::find(names.begin(), names.end(), program) != names.end()) return {program, ""};
  std::string list;
  for (const std::string_view name : names) {
    if (!list.empty()) list += ", ";
    list += name;
  }
  throw std::invalid_argument("--program " + program + ": neither a G-code file nor a built-in program (" + list + ")");
}

template <class Predicate>
bool wait_until(Predicate predicate, std::chrono::milliseconds timeout, const runtime::ServiceHost& host) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (predicate()) return true;
    if (host.wait_for_stop(20ms)) return false;
  }
  return predicate();
}

bool is_motion_done(int state) {
  return state == cdpr_MOTION_STATE_IDLE || state == cdpr_MOTION_STATE_LOADED;
}

// How cdpr-safety names a supervised service in its causes (safety_cause.cpp); empty for the
// processes it does not supervise (recorder) or that cannot report their own loss (safety).
std::string_view safety_phrase(const std::string& service) {
  if (service == "control") return "The control service";
  if (service == "trajectory") return "The trajectory service";
  if (service == "estimation") return "The estimation service";
  if (service == "gateway") return "The operator gateway";
  if (service == "sim") return "The drive";
  return {};
}

// The cause text of the current SafetyState that names `service`, waiting for it up to `timeout`.
std::optional<std::string> wait_for_named_cause(const RunRecorder& recorder, const std::string& service,
                                                std::chrono::milliseconds timeout) {
  const std::string_view phrase = safety_phrase(service);
  if (phrase.empty()) return std::nullopt;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    for (const std::string& text : recorder.safety().cause_texts) {
      if (text.find(phrase) != std::string::npos) return text;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(10ms);
  }
}

// A controller that feeds forward a known mass (PC2+, PCE on PC2+, TC1, TC2) without --known-mass
// uses the platform alone; in simulation the launcher knows the load, so a difference is said.
std::optional<std::string> feedforward_mass_warning(const LaunchOptions& options, const CellModel& cell) {
  const std::string architecture = options.architecture.value_or(architecture_name(cell.control.architecture));
  const bool pce_known = architecture == "PCE" && options.pce_mass.value_or("known") == "known";
  const bool known_mass_architecture = architecture == "PC2+" || architecture == "TC1" || architecture == "TC2" || pce_known;
  if (!known_mass_architecture || options.known_mass) return std::nullopt;
  const sim::StartLoad load = sim::resolve_load(cell, options.load);
  const double total = cell.platform.mass + load.payload.mass;
  if (std::abs(load.payload.mass) < 1.0) return std::nullopt;  // [kg] the platform alone
  char text[512];
  std::snprintf(text, sizeof text,
                "%s feeds forward the platform's %.1f kg (no --known-mass) while the simulated load %s makes "
                "%.1f kg: give --known-mass %.1f%s",
                architecture.c_str(), cell.platform.mass, options.load.c_str(), total, total,
                architecture == "PCE" ? " or --architecture PCE --pce-mass estimate (the payload estimate)" : "");
  return std::string(text);
}

// --print-plan --systemd DIR: the plan as systemd units (systemd_units.hpp), partition from the
// units' environment.
int write_systemd_units(const LaunchOptions& options, const PlanPaths& paths, const fs::path& prefix,
                        std::uint32_t domain_id, const std::string& cell_name) {
  const auto plan = service_plan(options, paths, domain_id, kSystemdPartition);
  const auto units = systemd_units(plan, {.prefix = prefix, .default_partition = cell_name});
  std::error_code error;
  fs::create_directories(options.systemd_dir, error);
  for (const UnitFile& unit : units) {
    const fs::path file = options.systemd_dir / unit.name;
    std::ofstream out(file);
    out << unit.text;
    if (!out) {
      std::fprintf(stderr, "deploy/run: --systemd: cannot write %s\n", file.c_str());
      return kExitConfiguration;
    }
    std::cout << file.string() << "\n";
  }
  return kExitCompleted;
}

}  // namespace

int run_cell(const LaunchOptions& options) {
  // 1. Cell, program, run directory.
  fs::path cell_file;
  CellModel cell;
  std::pair<std::string, std::string> program;
  std::string feedforward_warning;
  try {
    cell_file = resolve_cell_file(options.cell);
    cell = runtime::load_cell(cell_file);
    if (!options.program.empty()) program = program_request(options.program);
    if (const auto warning = feedforward_mass_warning(options, cell)) {
      std::fprintf(stderr, "deploy/run: warning: %s\n", warning->c_str());
      feedforward_warning = *warning;
    }
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return kExitUsage;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return kExitConfiguration;
  }

  const std::uint32_t domain_id = runtime::dds::resolve_domain_id(options.domain_id);
  const std::string partition = options.partition.empty() ? cell.name : options.partition;
  const fs::path run_dir =
      fs::absolute(options.run_dir.empty() ? fs::path("runs") / (cell.name + "-" + timestamp()) : options.run_dir);

  PlanPaths paths{cell_file, run_dir, options.tokens_file, {}};
  if (!options.headless) paths.hmi_dir = find_hmi_dir(options);
  if (options.print_plan) {
    const fs::path prefix = options.install_prefix.empty() ? install_prefix() : options.install_prefix;
    if (options.container_paths) paths = container_plan_paths();
    if (options.system_paths || !options.systemd_dir.empty()) {
      paths = system_plan_paths(prefix);
      // The gateway serves the HMI only where it is installed (beside this cdpr-launch).
      if (options.headless || !fs::exists(install_prefix() / "share" / "cdpr" / "hmi" / "index.html")) paths.hmi_dir.clear();
    }
    if (!options.systemd_dir.empty()) return write_systemd_units(options, paths, prefix, domain_id, cell.name);
    const auto plan = service_plan(options, paths, domain_id, partition);
    if (options.json_plan) {
      std::cout << plan_json(plan) << "\n";
    } else {
      for (const ServiceLaunch& service : plan) {
        std::cout << service.executable;
        for (const std::string& argument : service.arguments) std::cout << " " << argument;
        std::cout << "\n";
      }
    }
    return kExitCompleted;
  }

  try {
    fs::create_directories(run_dir);
    Tokens tokens;
    if (!options.headless && options.tokens_file.empty()) {
      tokens = write_tokens(run_dir);
      paths.tokens_file = tokens.file;
    }
    const auto plan = service_plan(options, paths, domain_id, partition);

    // 2. The launcher's own participant (ServiceStatus "launcher", SIGINT/SIGTERM handling).
    runtime::ServiceOptions host_options{cell_file.string(), domain_id, partition, options.log_level, {}};
    runtime::ServiceHost host({.name = "launcher", .options = host_options, .cell_name = cell.name,
                               .rate_hz = cell.control.rate});
    RunRecorder recorder(host, cell);
    if (!feedforward_warning.empty()) recorder.note_event("launcher", "warning: " + feedforward_warning);

    // 3. The processes.
    runtime::launch::ProcessGroup group({.log_directory = run_dir,
                                         .domain = runtime::dds::resolve_domain_config(domain_id),
                                         .partition = partition});
    std::vector<std::string> environment;
    // Started by systemd, the launcher is the unit's service: its children must not notify for it.
    std::vector<std::string> unset{"NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID"};
    const char* user_uri = std::getenv("CYCLONEDDS_URI");
    if (user_uri == nullptr || *user_uri == '\0') {
      if (const auto local = runtime::dds::find_local_config()) environment.push_back("CDPR_CYCLONEDDS_CONFIG=" + local->string());
    }
    std::vector<std::string> names;
    std::map<std::string, runtime::launch::ProcessSpec> specs;
    for (const ServiceLaunch& service : plan) {
      runtime::launch::ProcessSpec spec{.name = service.name, .executable = find_executable(options, service),
                                        .arguments = service.arguments, .environment = environment,
                                        .unset_environment = unset, .status_name = service.name};
      group.start(spec);
      specs.emplace(service.name, std::move(spec));
      names.push_back(service.name);
    }
    spdlog::info("deploy/run: {} services of cell {} started (domain {}, partition {}), logs in {}", plan.size(),
                 cell.name, domain_id, partition, run_dir.string());
    const auto ready = group.wait_ready(names, std::chrono::milliseconds(static_cast<long>(options.ready_timeout_s * 1000)));
    if (!ready) {
      std::fprintf(stderr, "deploy/run: the services did not become ready: %s\n", ready.message.c_str());
      return kExitConfiguration;
    }
    host.set_state(runtime::LifecycleState::ready);
    if (!options.headless) {
      std::printf("HMI: http://localhost:%u/", static_cast<unsigned>(options.port));
      if (!tokens.operator_token.empty()) {
        std::printf("?token=%s  (operator; maintainer token in %s)", tokens.operator_token.c_str(),
                    tokens.file.c_str());
      }
      std::printf("\n");
      std::fflush(stdout);
    }

    // 4. Power-on interlock: cdpr-safety resets it itself (--auto-reset-at-start) unless
    //    --require-reset; wait for the cell to be NORMAL before starting a program.
    if (!program.first.empty()) {
      const bool normal = wait_until([&] { return recorder.safety().state == cdpr_SAFETY_NORMAL && recorder.safety().seen; },
                                     30s, host);
      if (!normal) {
        const SafetyView safety = recorder.safety();
        std::string causes;
        for (const std::string& text : safety.cause_texts) causes += "\n  " + text;
        std::fprintf(stderr, "deploy/run: the cell is not NORMAL (%s), the program is not started%s\n",
                     safety.seen ? "safety stop active" : "no SafetyState", causes.c_str());
        return host.stop_requested() ? kExitCompleted : kExitNotCompleted;
      }
    }

    // 5. Run.
    const auto wall_start = std::chrono::steady_clock::now();
    bool completed = program.first.empty();
    recorder.mark_window_start();
    host.set_state(runtime::LifecycleState::active);
    if (!program.first.empty()) {
      const std::uint64_t load_id = recorder.load_program(program.first, program.second);
      if (!wait_until([&] { return recorder.motion().last_request_id == load_id; }, 30s, host)) {
        std::fprintf(stderr, "deploy/run: cdpr-trajectory did not answer the program load\n");
        return kExitNotCompleted;
      }
      const MotionView loaded = recorder.motion();
      if (!loaded.last_request_accepted) {
        std::fprintf(stderr, "deploy/run: program %s rejected: %s\n", program.first.c_str(),
                     loaded.last_request_reason.c_str());
        if (!loaded.error_text.empty()) std::fprintf(stderr, "  %s\n", loaded.error_text.c_str());
        return kExitRejected;
      }
      const std::uint64_t start_id = recorder.start_program();
      if (!wait_until([&] { return recorder.motion().last_request_id == start_id; }, 30s, host) ||
          !recorder.motion().last_request_accepted) {
        std::fprintf(stderr, "deploy/run: start refused: %s\n", recorder.motion().last_request_reason.c_str());
        return kExitNotCompleted;
      }
      recorder.mark_window_start();
    }
    const std::uint64_t start_cycle = recorder.last_cycle();
    const auto duration_cycles = options.duration ? static_cast<std::uint64_t>(*options.duration * cell.control.rate) : 0;
    bool running_seen = false;
    int program_runs = program.first.empty() ? 0 : 1;
    std::map<std::string, std::chrono::steady_clock::time_point> dead_since_by_name;
    std::string end_reason = "stopped by the operator";
    const bool restart = restarts_services(options);
    while (!host.wait_for_stop(20ms)) {
      bool died = false;
      for (const std::string& name : names) {
        if (group.running(name)) continue;
        const auto info = group.info(name);
        const std::string how = info.term_signal ? "killed by signal " + std::to_string(*info.term_signal)
                                                 : "exit code " + std::to_string(info.exit_code.value_or(-1));
        if (restart && name != "sim") {
          // Restart after a delay (as compose's restart policy): the supervision sees the loss
          // (liveliness lease, topic deadlines) and the drives stop before a new process answers.
          const auto now = std::chrono::steady_clock::now();
          auto [dead_since, first] = dead_since_by_name.try_emplace(name, now);
          (void)first;
          if (now - dead_since->second < kRestartDelay) continue;
          dead_since_by_name.erase(dead_since);
          spdlog::warn("deploy/run: service {} ended ({}); restarting it (start #{})", name, how, info.starts + 1);
          recorder.note_event("launcher", "service " + name + " ended (" + how + "), restarted");
          // A restarted cdpr-safety never clears the latch by itself: the power-on reset is for
          // the first start only, a maintainer resets after a restart.
          runtime::launch::ProcessSpec spec = specs.at(name);
          std::erase(spec.arguments, std::string("--auto-reset-at-start"));
          (void)group.start(spec);
          continue;
        }
        end_reason = "service " + name + " ended (" + how + ")";
        spdlog::error("deploy/run: {}", end_reason);
        // The run ends, but only once cdpr-safety has published the loss, so the report names it.
        if (const auto cause = wait_for_named_cause(recorder, name, kSafetyCauseWait)) {
          end_reason += "; safety: " + *cause;
          std::this_thread::sleep_for(500ms);  // record the stop itself
        } else if (!safety_phrase(name).empty()) {
          end_reason += "; cdpr-safety did not name it within " + std::to_string(kSafetyCauseWait.count()) + " ms";
        }
        died = true;
        break;
      }
      if (died) {
        completed = false;
        break;
      }
      if (duration_cycles > 0 && recorder.last_cycle() >= start_cycle + duration_cycles) {
        end_reason = "duration reached";
        completed = completed || options.repeat;  // a soak run ends by its duration
        break;
      }
      if (program.first.empty()) continue;
      const MotionView motion = recorder.motion();
      const SafetyView safety = recorder.safety();
      if (motion.state == cdpr_MOTION_STATE_RUNNING) running_seen = true;
      if (motion.state == cdpr_MOTION_STATE_ERROR) {
        end_reason = "motion error: " + motion.error_text;
        break;
      }
      if (safety.state != cdpr_SAFETY_NORMAL) {
        end_reason = "safety stop";
        std::this_thread::sleep_for(1s);  // record the stop itself
        break;
      }
      if (running_seen && is_motion_done(motion.state)) {
        if (options.repeat) {
          // Soak: the same program again (loaded anew: a finished program is not restarted).
          running_seen = false;
          const std::uint64_t again = recorder.load_program(program.first, program.second);
          const bool loaded = wait_until([&] { return recorder.motion().last_request_id == again; }, 30s, host) &&
                              recorder.motion().last_request_accepted;
          const std::uint64_t start_again = loaded ? recorder.start_program() : 0;
          if (!loaded || !wait_until([&] { return recorder.motion().last_request_id == start_again; }, 30s, host) ||
              !recorder.motion().last_request_accepted) {
            end_reason = "repeat refused: " + recorder.motion().last_request_reason;
            break;
          }
          ++program_runs;
          recorder.note_event("launcher", "program started again (run " + std::to_string(program_runs) + ")");
          continue;
        }
        completed = true;
        end_reason = "program completed";
        break;
      }
    }
    const double wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    recorder.mark_window_end();  // the figures are the run's, not those of the shutdown's STO
    spdlog::info("deploy/run: {}; stopping the services", end_reason);

    // 6. Stop and report.
    host.set_state(runtime::LifecycleState::stopping);
    const auto killed = group.stop_all();
    for (const std::string& name : killed) spdlog::warn("deploy/run: {} needed SIGKILL", name);
    recorder.stop();
    nlohmann::json report = recorder.make_report(completed, wall_seconds);
    report["end_reason"] = end_reason;
    report["program"] = program.first;
    report["program_runs"] = program_runs;
    report["run_dir"] = run_dir.string();
    const fs::path report_path = options.report.empty() ? run_dir / "report.json" : fs::absolute(options.report);
    if (report_path.has_parent_path()) fs::create_directories(report_path.parent_path());
    std::ofstream(report_path) << report.dump(2) << "\n";
    std::printf("report: %s (%s, drive time %.1f s, realtime factor %.2f)\n", report_path.c_str(), end_reason.c_str(),
                report["drive_time_s"].get<double>(), report["realtime_factor"].get<double>());
    host.finish();
    return completed ? kExitCompleted : kExitNotCompleted;
  } catch (const StartupError& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return kExitConfiguration;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return kExitConfiguration;
  } catch (const std::system_error& error) {
    std::fprintf(stderr, "deploy/run: %s\n", error.what());
    return kExitConfiguration;
  }
}

}  // namespace cdpr::launcher
