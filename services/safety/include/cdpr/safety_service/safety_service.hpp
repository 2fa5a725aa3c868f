#pragma once
// cdpr-safety: the supervision of a cell. It feeds cdpr::SafetyStateMachine
// (cdpr/safety/safety_state_machine.hpp) once per DriveState with the latest samples of the
// supervised topics, publishes SafetyState and serves SafetyRequest (e-stop, reset, acknowledge).
//
// Inputs (docs/design/architecture.md "Topics and QoS"):
//  - DriveState (every cycle, the one clock): drive enable / brake / STO, motor speeds, drive
//    faults. DRIVE_FAULT_OVERCURRENT is NOT a fault (cdpr-sim sets it while a torque command is
//    clamped). DRIVE_FAULT_COMMAND_WATCHDOG (rising edge) is reported as the drives' own
//    "DriveCommand missed its deadline" (DEADLINE_MISSED DriveCommand) and
//    DRIVE_FAULT_SAFETY_WATCHDOG (rising edge) as a one-shot DRIVE_FAULT: both bits stay set while
//    the drives are tripped, and the drives only leave the trip once SafetyState is NORMAL, so a
//    present condition on them would block every reset.
//  - CableTension (cells with force sensors) -> tensions; cells without sensors: (N/r_w) *
//    DriveState.torque_measured while every drive is powered (no news otherwise, so that an STO
//    does not look like a sudden tension loss).
//  - DriveCommand, PlatformSetpoint, PayloadEstimate, TeleopCommand, CableTension: ages on the
//    drive clock (stamp of the cycle they answer / are for; TeleopCommand: the DriveState stamp
//    when it arrived). A topic is late only when its drive-clock age exceeds its deadline AND it
//    has not arrived for max(deadline, --wall-tolerance-ms, default 50 ms) on the wall clock: a
//    lockstep run faster than real time would otherwise turn DDS delivery jitter of a few ms into
//    a missed deadline (the same two-clock rule as the drives' SafetyState watchdog; in realtime
//    the clocks coincide). PlatformSetpoint also gives the setpoint pose / twist (workspace, speed).
//  - PoseEstimate (content only: workspace box, estimated speed, validity), ControlStatus
//    (tda_feasible), PayloadEstimate (payload limit, magnets' capacity with IoState), MotionStatus
//    (teleop active: TeleopCommand supervised only then).
//  - ServiceStatus (keyed by name, liveliness lease 250 ms): a supervised service is lost when its
//    instance has no live writer (liveliness lost: SIGKILL, crash), when it reports STOPPING or
//    FINISHED, and reports a fault in state FAULT. Names: drives = "sim" (--drives-service),
//    control, trajectory, estimation, gateway.
//  - DriveState itself: no DriveState for --drive-state-timeout-ms on the wall clock (the drive
//    clock stops with it) raises DEADLINE_MISSED DriveState through a timer update. The middleware
//    deadline (5 cycles = 10 ms) is not used for it: a lockstep run legitimately pauses the drive
//    clock while the controller computes.
// Which services are supervised: --services (default all five). Topics follow their writer:
// DriveState, CableTension (sensors only) <- drives; DriveCommand <- control; PlatformSetpoint <-
// trajectory; PayloadEstimate <- estimation when the cell's architecture is PC3 (it uses the
// estimate); TeleopCommand only while MotionStatus says TELEOP. PoseEstimate and ControlStatus have
// no deadline in the topic table and control does not publish ControlStatus during an STO: they
// are not deadline-supervised.
//
// Stops: every cause takes the category of the cell file (StopCategoryTable). SS1: STOPPING for
// the cell's fixed window (SafetyOptions::ss1_min_time = window; time-optimal profiles: until at
// rest), then STOPPED. STO + brakes are applied by the drives from SafetyState (cdpr-sim
// --require-safety, drive_supervisor.hpp); cdpr-control disables the drives unless NORMAL/STOPPING.
//
// Startup choice (restart interlock, IEC 60204-1 9.2.5.4): power-on -> STOPPED with the cause
// "Safety supervision started: a reset is required before motion". By default an explicit
// operator reset is required. A reset (manual or automatic) is refused until every supervised
// input is present: a DriveState, every supervised service alive, every supervised topic seen.
// --auto-reset-at-start (deploy-style launches): the service resets once by itself, as operator
// "auto-reset-at-start", as soon as every supervised input is present and no cause is active;
// later stops always need an operator. The choice is logged at start.
//
// Requests (SafetyRequest): EMERGENCY_STOP (category NONE = the cell's operator stop), RESET
// (operator_id mandatory; refused while a cause is present, during the SS1, without operator or
// while inputs are missing), ACKNOWLEDGE. Each answer is logged and written, with the request id,
// into ServiceStatus.message of "safety" ("request 17 RESET by alice: refused: ...") and a
// SafetyState is published at once (the IDL has no request echo in SafetyState; see the report).
//
// SafetyState: reliable, transient-local; published on every change (state, category, causes,
// active flags, reset_allowed) and at least every --heartbeat-ms of wall clock and every
// --heartbeat-cycles drive cycles (deadline 100 ms; the drives stop on a stale SafetyState).
// Cause texts come from describe() of the core (quantity, value and limit). On shutdown a final
// STOPPED (STO) is published. Per-cycle work is allocation-free; logs are per event only.
//
// Lifecycle on ServiceStatus: READY until the first DriveState, ACTIVE afterwards, STOPPING on
// SIGINT/SIGTERM, FINISHED.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cdpr/runtime/service/service_options.hpp"
#include "cdpr/safety/safety_cause.hpp"

namespace cdpr::safety_service {

struct SafetyServiceOptions {
  runtime::ServiceOptions service;
  // Supervised services, comma separated: drives, control, trajectory, estimation, gateway.
  std::string services = "drives,control,trajectory,estimation,gateway";
  std::string drives_service = "sim";  // ServiceStatus name of the drive bridge
  bool auto_reset_at_start = false;    // reset once when every input is present (see above)
  int drive_state_timeout_ms = 500;    // [ms] wall clock without DriveState = DriveState lost
  int heartbeat_ms = 40;               // [ms] wall-clock period of SafetyState at the latest
  int heartbeat_cycles = 25;           // [cycles] drive-clock period of SafetyState at the latest
  int wall_tolerance_ms = 50;          // [ms] a topic is late only if also silent this long (wall)
  std::optional<double> startup_grace;  // [s] drive time a never-seen input is tolerated (core: 5)
};

// Adds --cell --domain --partition --log-level --log-file and the options above.
void add_safety_options(CLI::App& app, SafetyServiceOptions& options);

// Checks the values; throws std::invalid_argument naming the option and the value.
void validate_options(const SafetyServiceOptions& options);

// The supervised services of a --services value (index SafetyService); throws
// std::invalid_argument naming --services and the unknown word.
[[nodiscard]] std::array<bool, kSafetyServiceCount> parse_services(const std::string& list);

class SafetyService {
 public:
  explicit SafetyService(SafetyServiceOptions options);
  ~SafetyService();
  SafetyService(const SafetyService&) = delete;
  SafetyService& operator=(const SafetyService&) = delete;

  // Runs until SIGINT/SIGTERM; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::safety_service
