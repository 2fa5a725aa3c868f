#pragma once
// SimService: the cdpr-sim process logic (main.cpp only parses the command line and calls run()).
// The plant (cdpr/plant/plant.hpp) with its drives behind the product's DDS topics.
//
// Topics (partition = the cell name unless --partition):
//   writes  DriveState    every cycle: cycle (+1 per period, 0 at start), stamp_ns = cycle * period
//                         (the one clock, both modes), q, qdot, measured torque, brakes, enabled,
//                         STO, DRIVE_FAULT_* bits (MOTOR injected, OVERCURRENT while a command is
//                         clamped, COMMAND_WATCHDOG / SAFETY_WATCHDOG from the drive supervisor)
//           CableTension  every cycle, only on cells with force sensors (OUT_OF_RANGE when clipped)
//           SimTruth      every cycle (labelled simulation truth)
//           IoState       unit 0, at start and whenever it changes (transient-local)
//           ServiceStatus through ServiceHost ("sim")
//         Order within a cycle: SimTruth, CableTension, IoState, then DriveState last.
//   reads   DriveCommand  torque for the step after the cycle it answers (drive_supervisor.hpp)
//           PlatformSetpoint, PayloadEstimate  lockstep followers only (their cycle)
//           SafetyState   STO / stale policy (drive_supervisor.hpp)
//           IoCommand     magnets, water jet, tool axis (apply_mask), applied at the next step
//           SimCommand    fault injection (fault_injector.hpp), applied at the next step
//
// Lockstep protocol:
//   1. publish cycle k (SimTruth, CableTension, IoState, DriveState);
//   2. wait for the DriveCommand answering k: at most --lockstep-timeout-ms while a controller is
//      commanding (its newest command is fresh: answers one of the last 5 cycles), one period
//      while none is (never seen, or stale: then the sim runs at real-time pace);
//      at k = 0 wait up to --lockstep-start-timeout-ms for the first command, re-publishing cycle 0
//      every 100 ms for late joiners;
//   2b. with --lockstep-follow: wait until each follower (PlatformSetpoint, SafetyState,
//      PayloadEstimate) has published its output for k, at most --lockstep-follow-timeout-ms each;
//      a follower more than 25 cycles behind (killed, hung) is not waited for until it catches up,
//      so every live service sees every cycle however loaded the machine is;
//   3. drain SafetyState, IoCommand and SimCommand (so anything acknowledged before the DriveCommand
//      answering k applies to the step k -> k+1: deterministic);
//   4. step the plant one period with the supervisor's decision; k <- k + 1; go to 1.
// Paced (the default of deploy/run): the lockstep protocol with --paced-bound-ms (200) for the
// DriveCommand and each follower, and step 4 no earlier than the cycle's wall-clock due time
// (paced_schedule.hpp). An OS stall or a briefly stopped service makes the cell wait; the schedule
// then shifts by the stall instead of catching up in a burst. A service silent beyond the bound is
// late for real: the unanswered cycles then pass at the wall-clock pace (no further bounded waits
// until it answers again), so the drives' 5-cycle command watchdog and the safety chain see it
// after the same number of drive cycles as in realtime. ServiceStatus carries the real-time factor
// and the longest stall.
// Realtime: the same step at every period of a PeriodicTimer (absolute sleeps on CLOCK_MONOTONIC);
// periods the loop overran are caught up at once (up to 10), beyond that the drive clock slips.
// Strict: an OS stall longer than the command deadline trips the drives (a PREEMPT_RT cell PC).
//
// Lifecycle: CONFIGURING (cell, plant, DDS) -> READY (publishing, no fresh command) <-> ACTIVE
// (a controller answers within the deadline) -> STOPPING (SIGINT/SIGTERM: STO, brakes engaged
// after the brake delay, final DriveState) -> FINISHED. FAULT if the physics fails (the state is
// frozen, STO reported).

#include <memory>
#include <optional>

#include "cdpr/plant/plant.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/sim/sim_options.hpp"

namespace cdpr::runtime {
class ServiceHost;
}

namespace cdpr::sim {

struct SimServiceSettings {
  SimOptions options{};
  std::optional<runtime::dds::DomainConfig> domain{};  // default: from the options / environment
  bool handle_signals = true;                         // one per process (ServiceHost)
};

class SimService {
 public:
  // Loads the cell (and calibration), builds the plant in its start state and the DDS entities.
  // Throws on configuration errors (std::invalid_argument, CellFileError, DdsError).
  explicit SimService(SimServiceSettings settings);
  ~SimService();
  SimService(const SimService&) = delete;
  SimService& operator=(const SimService&) = delete;

  // Runs until a stop request (signal or request_stop()); returns the process exit code.
  int run();
  void request_stop() noexcept;

  [[nodiscard]] const Plant& plant() const noexcept;
  [[nodiscard]] runtime::ServiceHost& host() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::sim
