#pragma once
// Command line of cdpr-launch (deploy/run): which cell, how the simulation is paced, what to run,
// the experiment overrides handed to the services, and where the run's files go.
//
//   deploy/run CELL [--paced|--lockstep|--realtime] [--program NAME|FILE] [--load M0|M1|M2|MP...]
//              [--sim-start-motors elastic|rigid]
//              [--duration s] [--repeat] [--report PATH.json] [--headless] [--port N]
//              [--architecture PC1|PC2|PC2+|PC3|PCE|TC1|TC2] [--controller PD|SML]
//              [--tda barycenter|sotda] [--nu NU] [--known-mass KG]
//              [--estimator-model points|pulleys] [--estimator-source sensors|torques|raw-torques]
//              [--require-reset] [--restart-services|--no-restart-services] [--record] [--record-max-total-mb N]
//              [--record-max-file-mb N] [--run-dir DIR] [--domain N] [--log-level LEVEL] [--bind ADDRESS]
//              [--print-plan [--json] [--container-paths | --system-paths] [--systemd DIR [--prefix DIR]]]
//
// CELL is a reference cell name (romp, rowc: deploy/cells/<name>.textproto) or a cell file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace cdpr::launcher {

// How the simulated drives pace the drive clock (cdpr-sim --mode):
//   paced     (default) every service sees every cycle in order and no cycle starts before its
//             wall-clock time; an OS stall slows the cell for a moment instead of tripping it;
//   lockstep  as fast as the services go, deterministic (experiments, tests);
//   realtime  strict wall-clock periods: the drives' watchdog trips on a stall longer than the
//             command deadline (a cell PC with a PREEMPT_RT kernel, timing tests).
enum class Pacing : std::uint8_t { paced, lockstep, realtime };

struct LaunchOptions {
  std::string cell{"romp"};                  // reference cell name or cell file
  Pacing pacing{Pacing::paced};
  std::string program;                       // built-in program name or G-code file; empty = none
  std::string load;                          // sim --load (M0 = the platform alone)
  bool home_stops{false};                    // sim --home-stops (manual calibration at home)
  std::optional<std::string> sim_start_motors;  // sim --start-motors elastic|rigid (default: the sim's, elastic)
  std::optional<double> duration;            // [s] drive time to run (default: the program's end)
  bool repeat{false};                        // start the program again when it completes, until
                                             // --duration (soak runs)
  std::filesystem::path report;              // report JSON; empty = <run dir>/report.json
  bool headless{false};                      // no gateway / HMI
  std::uint16_t port{8765};                  // gateway HTTP + WebSocket port
  std::string bind_address;                  // cdpr-gateway --bind (empty: the gateway's default, loopback)
  std::optional<unsigned> teleop_lease_timeout_ms;  // cdpr-gateway --teleop-lease-timeout-ms (default 250)
  std::filesystem::path tokens_file;         // gateway tokens; empty = generated in the run dir
  std::optional<std::string> architecture;   // control overrides (cdpr-control flags)
  std::optional<std::string> controller;
  std::optional<std::string> tda;
  std::optional<double> nu;
  std::optional<double> known_mass;          // [kg] total moving mass for PC2+/PCE/TC1/TC2
  std::optional<std::string> pce_mass;       // cdpr-control --pce-mass known|estimate
  std::optional<std::string> estimator_model;   // cdpr-estimation --model
  std::optional<std::string> estimator_source;  // cdpr-estimation --source
  std::string calibration_file;              // calibration file given to every service
  bool require_reset{false};                 // keep the power-on interlock until an operator resets
  bool record{false};                        // also run cdpr-recorder into <run dir>/recordings
  std::uint32_t record_max_total_mb{4096};   // [MiB] disk budget of the recordings (oldest deleted)
  std::uint32_t record_max_file_mb{256};     // [MiB] rotation size of one MCAP file
  int rt_priority{0};                        // realtime: SCHED_FIFO base priority of the cell services
                                             // (sim N, control N-1, safety N-2, trajectory and
                                             // estimation N-3); 0: normal scheduling
  std::optional<bool> restart_services;       // restart a service that exits (not the sim) after
                                             // its delay, like compose's restart policy; the safety
                                             // latch stays. Default: on for an interactive run (no
                                             // --program, no --duration), off for experiments
  std::filesystem::path run_dir;             // logs, report, parts log; empty = runs/<cell>-<time>
  std::optional<std::uint32_t> domain_id;    // DDS domain (default: CDPR_DOMAIN, else 0)
  std::string partition;                     // DDS partition (default: the cell name)
  std::string log_level{"info"};
  std::filesystem::path bin_dir;             // where the service executables are; empty = found
  double ready_timeout_s{60.0};              // [s] process start to READY
  bool print_plan{false};                    // print the process list and exit
  bool json_plan{false};                     // ... as JSON
  bool container_paths{false};               // ... with the container paths of deploy/compose.yaml
  bool system_paths{false};                  // ... with the paths of a cell PC (systemd units)
  std::filesystem::path systemd_dir;         // ... written as systemd units into this directory
  std::filesystem::path install_prefix;      // prefix of the units' executables (default: cdpr-launch's)
};

// Registers the options on `app` (CELL as the first positional argument).
void add_launch_options(CLI::App& app, LaunchOptions& options);

// Whether a service that exits is restarted: --restart-services / --no-restart-services, else on
// for an interactive run (no --program and no --duration: the operator's session with the HMI).
[[nodiscard]] bool restarts_services(const LaunchOptions& options) noexcept;

// Checks the values that CLI11 cannot (override spellings, ranges). Throws std::invalid_argument
// naming the option and the value.
void validate(const LaunchOptions& options);

}  // namespace cdpr::launcher
