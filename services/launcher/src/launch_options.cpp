#include "cdpr/launcher/launch_options.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string_view>

namespace cdpr::launcher {
namespace {

template <std::size_t N>
void check_choice(std::string_view option, const std::optional<std::string>& value,
                  const std::array<std::string_view, N>& allowed) {
  if (!value) return;
  if (std::find(allowed.begin(), allowed.end(), *value) != allowed.end()) return;
  std::string list;
  for (const std::string_view choice : allowed) {
    if (!list.empty()) list += "|";
    list += choice;
  }
  throw std::invalid_argument(std::string(option) + " '" + *value + "': expected " + list);
}

}  // namespace

void add_launch_options(CLI::App& app, LaunchOptions& options) {
  app.add_option("cell", options.cell, "cell: romp, rowc or a cell file (textproto)")->capture_default_str();
  app.add_flag_callback("--paced", [&options] { options.pacing = Pacing::paced; },
                        "simulation at wall-clock pace that waits out OS stalls instead of tripping (default)");
  app.add_flag_callback("--lockstep", [&options] { options.pacing = Pacing::lockstep; },
                        "simulation paced by the controller (as fast as the services go, deterministic; experiments)");
  app.add_flag_callback("--realtime", [&options] { options.pacing = Pacing::realtime; },
                        "strict wall-clock drive periods: a stall over the 5-cycle command deadline trips the drives "
                        "(cell PC with a PREEMPT_RT kernel, timing tests)");
  app.add_option("--program", options.program, "built-in program name or G-code file to run once ready");
  app.add_option("--load", options.load, "load attached at start: M0 (platform alone), a plate id (M1, M2) or a named load");
  app.add_option("--sim-start-motors", options.sim_start_motors,
                 "where the simulated motors start: elastic (the platform at rest exactly at home) or rigid (at the "
                 "rigid-cable angles a controller without elastic compensation holds; the platform sagged)");
  app.add_flag("--home-stops", options.home_stops,
               "simulated home stops: the platform rests on seats at the home pose (`cdpr calibrate manual`)");
  app.add_option("--duration", options.duration, "[s] drive time to run (default: until the program ends, or Ctrl-C)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--repeat", options.repeat, "start the program again each time it completes, until --duration (soak runs)");
  app.add_option("--report", options.report, "report JSON (default: <run dir>/report.json)");
  app.add_flag("--headless", options.headless, "no gateway and HMI");
  app.add_option("--port", options.port, "gateway HTTP + WebSocket port")->capture_default_str();
  app.add_option("--bind", options.bind_address,
                 "gateway: IP address to listen on (default the gateway's, 127.0.0.1; any other needs tokens)");
  app.add_option("--teleop-lease-timeout-ms", options.teleop_lease_timeout_ms,
                 "gateway: stale teleop input releases the lease after [ms] (50-5000; default the gateway's, 250)")
      ->check(CLI::Range(50U, 5000U));
  app.add_option("--tokens", options.tokens_file, "gateway token file (default: generated in the run directory)");
  app.add_option("--architecture", options.architecture, "control architecture override: PC1|PC2|PC2+|PC3|PCE|TC1|TC2");
  app.add_option("--controller", options.controller, "controller override: PD|SML");
  app.add_option("--tda", options.tda, "tension distribution override: barycenter|sotda|closed-form|closed-form-improved|pinv");
  app.add_option("--nu", options.nu, "SOTDA intermediate solution nu in [0, 1)");
  app.add_option("--known-mass", options.known_mass, "[kg] total moving mass known to PC2+, PCE, TC1, TC2");
  app.add_option("--pce-mass", options.pce_mass, "PCE: known (on PC2+) or estimate (on PC3: the payload estimate)");
  app.add_option("--estimator-model", options.estimator_model, "payload estimator model override: points|pulleys");
  app.add_option("--estimator-source", options.estimator_source, "payload tension source override: sensors|torques|raw-torques");
  app.add_option("--calibration", options.calibration_file, "calibration file given to every service")
      ->check(CLI::ExistingFile);
  app.add_flag("--require-reset", options.require_reset,
               "keep the power-on interlock: the cell stays STOPPED until a maintainer resets it");
  app.add_flag("--record", options.record,
               "record the cell's topics into MCAP files in <run dir>/recordings (cdpr-recorder)");
  app.add_option("--record-max-total-mb", options.record_max_total_mb,
                 "[MiB] disk budget of the recordings: the oldest files are deleted beyond it")
      ->check(CLI::Range(1U, 1048576U))
      ->capture_default_str();
  app.add_option("--record-max-file-mb", options.record_max_file_mb, "[MiB] rotate to a new MCAP file at this size")
      ->check(CLI::Range(1U, 65536U))
      ->capture_default_str();
  app.add_option("--rt-priority", options.rt_priority,
                 "realtime: SCHED_FIFO priority of cdpr-sim (control one below, safety two, trajectory and estimation "
                 "three; 5-99, needs CAP_SYS_NICE, else a warning; 0: off)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_flag_callback("--restart-services", [&options] { options.restart_services = true; },
                        "restart a service that exits (not the sim) 2 s later; the cell stays stopped until a reset "
                        "(default for an interactive run: no --program and no --duration)");
  app.add_flag_callback("--no-restart-services", [&options] { options.restart_services = false; },
                        "end the run when a service exits (default for a --program or --duration run)");
  app.add_option("--run-dir", options.run_dir, "directory of the run's logs and report (default: runs/<cell>-<time>)");
  app.add_option("--domain", options.domain_id, "DDS domain id (default: $CDPR_DOMAIN, else 0)")->check(CLI::Range(0, 232));
  app.add_option("--partition", options.partition, "DDS partition (default: the cell name)");
  app.add_option("--log-level", options.log_level, "trace|debug|info|warn|error|critical|off")->capture_default_str();
  app.add_option("--bin-dir", options.bin_dir, "directory tree of the service executables (default: next to cdpr-launch)");
  app.add_option("--ready-timeout", options.ready_timeout_s, "[s] longest wait for the services to be ready")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_flag("--print-plan", options.print_plan, "print the processes and their command lines, start nothing");
  app.add_flag("--json", options.json_plan, "with --print-plan: as JSON");
  app.add_flag("--container-paths", options.container_paths,
               "with --print-plan: the paths inside the containers of deploy/compose.yaml");
  app.add_flag("--system-paths", options.system_paths,
               "with --print-plan: the paths of a cell PC (/etc/cdpr, /var/lib/cdpr, <prefix>/share/cdpr)");
  app.add_option("--systemd", options.systemd_dir,
                 "with --print-plan: write one systemd unit per service and cdpr.target into this directory");
  app.add_option("--prefix", options.install_prefix,
                 "with --systemd: install prefix of the executables (default: the prefix of this cdpr-launch)");
}

bool restarts_services(const LaunchOptions& options) noexcept {
  if (options.restart_services) return *options.restart_services;
  return options.program.empty() && !options.duration;
}

void validate(const LaunchOptions& options) {
  check_choice("--architecture", options.architecture,
               std::array<std::string_view, 7>{"PC1", "PC2", "PC2+", "PC3", "PCE", "TC1", "TC2"});
  check_choice("--controller", options.controller, std::array<std::string_view, 2>{"PD", "SML"});
  check_choice("--pce-mass", options.pce_mass, std::array<std::string_view, 2>{"known", "estimate"});
  check_choice("--tda", options.tda,
               std::array<std::string_view, 5>{"barycenter", "sotda", "closed-form", "closed-form-improved", "pinv"});
  check_choice("--sim-start-motors", options.sim_start_motors, std::array<std::string_view, 2>{"elastic", "rigid"});
  check_choice("--estimator-model", options.estimator_model, std::array<std::string_view, 2>{"points", "pulleys"});
  check_choice("--estimator-source", options.estimator_source,
               std::array<std::string_view, 3>{"sensors", "torques", "raw-torques"});
  if (options.repeat && (options.program.empty() || !options.duration)) {
    throw std::invalid_argument("--repeat: needs --program and --duration (the run would never end)");
  }
  if (options.nu && !(*options.nu >= 0.0 && *options.nu < 1.0)) {
    throw std::invalid_argument("--nu " + std::to_string(*options.nu) + ": expected a value in [0, 1)");
  }
  if (options.known_mass && !(*options.known_mass > 0.0 && std::isfinite(*options.known_mass))) {
    throw std::invalid_argument("--known-mass " + std::to_string(*options.known_mass) + ": expected a mass > 0 kg");
  }
  if (options.container_paths && options.system_paths) {
    throw std::invalid_argument("--container-paths and --system-paths: choose one");
  }
  if (!options.systemd_dir.empty() && !options.print_plan) {
    throw std::invalid_argument("--systemd " + options.systemd_dir.string() + ": needs --print-plan");
  }
  if (!options.systemd_dir.empty() && options.container_paths) {
    throw std::invalid_argument("--systemd: the units use the cell PC's paths, not --container-paths");
  }
  if (!options.install_prefix.empty() && !options.install_prefix.is_absolute()) {
    throw std::invalid_argument("--prefix " + options.install_prefix.string() + ": expected an absolute path");
  }
  const std::array<std::string_view, 7> levels{"trace", "debug", "info", "warn", "error", "critical", "off"};
  if (std::find(levels.begin(), levels.end(), options.log_level) == levels.end()) {
    throw std::invalid_argument("--log-level '" + options.log_level + "': expected trace|debug|info|warn|error|critical|off");
  }
}

}  // namespace cdpr::launcher
