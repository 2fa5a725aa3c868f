#pragma once
// systemd units of a cell PC, generated from the launcher's plan (service_plan.hpp): one
// Type=notify service per planned process with exactly the plan's command line, and cdpr.target
// that starts them all. `cdpr-launch CELL --print-plan --systemd DIR` writes them; `cmake --install`
// and the Debian package run it for <prefix>/lib/systemd/system (docs/install.md).
//
//  - ExecStart = <prefix>/bin/<executable> + the plan's arguments, the partition given as
//    ${CDPR_PARTITION} (Environment= default: the cell's name; /etc/cdpr/cdpr.env overrides it);
//  - Restart=on-failure (at most 3 restarts in 5 min) for every service but the drives' side (sim:
//    Restart=no, a restarted drive bridge is a new plant state); cdpr-safety runs without
//    --auto-reset-at-start, so after any restart it comes up STOPPED and latched until a RESET;
//  - sd_notify READY (services/runtime ServiceHost) orders the start (After= the previous service of
//    the plan), WatchdogSec= is fed by each service's cycle;
//  - a service with --rt-priority N in the plan gets CPUSchedulingPolicy=fifo,
//    CPUSchedulingPriority=N, LimitRTPRIO=N and LimitMEMLOCK=infinity (mlockall).

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "cdpr/launcher/service_plan.hpp"

namespace cdpr::launcher {

// The partition argument of the units, expanded by systemd from the unit's environment.
inline constexpr const char* kSystemdPartition = "${CDPR_PARTITION}";

struct SystemdSettings {
  std::filesystem::path prefix;            // install prefix: ExecStart=<prefix>/bin/<executable>
  std::string user{"cdpr"};                // system user and group of the services
  std::string default_partition;           // Environment=CDPR_PARTITION=... (the cell's name)
  std::chrono::seconds watchdog{10};       // WatchdogSec=
  std::filesystem::path environment_file{"/etc/cdpr/cdpr.env"};  // optional overrides
  std::filesystem::path state_directory{"/var/lib/cdpr"};        // working dir, the only writable path
};

struct UnitFile {
  std::string name;  // "cdpr-sim.service", "cdpr.target"
  std::string text;
};

// The units for `plan` (made with system_plan_paths(settings.prefix) and partition
// kSystemdPartition), in plan order, cdpr.target last.
[[nodiscard]] std::vector<UnitFile> systemd_units(const std::vector<ServiceLaunch>& plan, const SystemdSettings& settings);

// One ExecStart= argument as systemd reads it: `%` doubled, `$` doubled unless it is the
// partition variable, quoted when it has blanks, quotes or backslashes.
[[nodiscard]] std::string systemd_argument(const std::string& argument);

}  // namespace cdpr::launcher
