#pragma once
// The processes of one cell and their command lines: the single source of truth of `deploy/run`
// (native processes), `deploy/compose.yaml` (one container per process) and the systemd units of
// a cell PC (systemd_units.hpp, generated at install time). All are produced from service_plan();
// the compose file and the installed units are checked against `cdpr-launch --print-plan --json`
// with the container / system paths (tests/deploy).
//
// Start order (each waits for the previous to be READY in deploy/run; compose uses depends_on):
//   sim, safety, estimation, control, trajectory, recorder (with --record), gateway (not when
//   headless).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "cdpr/launcher/launch_options.hpp"

namespace cdpr::launcher {

// Where the files of a run are, as seen by the processes (host paths for deploy/run, container
// paths for compose).
struct PlanPaths {
  std::filesystem::path cell_file;     // the cell's textproto
  std::filesystem::path run_dir;       // logs, parts log
  std::filesystem::path tokens_file;   // gateway tokens (empty: none)
  std::filesystem::path hmi_dir;       // built HMI served by the gateway (empty: none)
};

// The paths of deploy/compose.yaml's containers: the cell file mounted at
// /etc/cdpr/cell.textproto, the run volume /var/lib/cdpr/run, the token secret
// /run/secrets/gateway_tokens and the HMI installed in /opt/cdpr/share/cdpr/hmi.
[[nodiscard]] PlanPaths container_plan_paths();

// The paths of a cell PC (systemd units, the Debian package): the cell file
// /etc/cdpr/cell.textproto, the run directory /var/lib/cdpr/run, the tokens
// /etc/cdpr/gateway.tokens and the HMI installed in <prefix>/share/cdpr/hmi.
[[nodiscard]] PlanPaths system_plan_paths(const std::filesystem::path& prefix);

struct ServiceLaunch {
  std::string name;                    // service name = ServiceStatus name ("sim")
  std::string executable;              // executable name ("cdpr-sim")
  std::vector<std::string> arguments;  // argv[1..]
};

// The processes for `options` with `paths`, in start order. `domain_id` and `partition` are the
// resolved DDS domain and partition.
[[nodiscard]] std::vector<ServiceLaunch> service_plan(const LaunchOptions& options, const PlanPaths& paths,
                                                      std::uint32_t domain_id, const std::string& partition);

// The plan as JSON text ({"services": [{"name", "executable", "arguments"}...]}).
[[nodiscard]] std::string plan_json(const std::vector<ServiceLaunch>& plan);

}  // namespace cdpr::launcher
