#pragma once
// cdpr-trajectory: the motion source of a cell. It reacts to every DriveState (the one clock:
// time = cycle / rate) and publishes PlatformSetpoint{cycle} for that cycle, serves MotionRequest
// (load / start / pause / resume / abort / move-to / home / teleop on/off) and publishes MotionStatus
// (state, running line, progress, errors FILE:LINE:COL, last request accepted / reason).
//
// Behaviour:
//  - Measured pose: PoseEstimate when valid and at most `pose_estimate_max_age` cycles old, else
//    forward kinematics of the DriveState encoders (warm-started, CableTension for the elastic
//    correction when the cell has sensors), so the service works without cdpr-estimation.
//  - Idle: hold setpoint (MOTION_MODE_IDLE, zero twist) at the pose latched when the last motion
//    ended, or at the measured pose at start-up and after an STO (cdpr-control holds there).
//  - Programs: G-code text or a built-in name (empty text). Every program is checked completely
//    (cdpr/trajectory/program_loader.hpp) from the current hold pose before it is accepted; a
//    rejected program changes nothing (the previous one stays loaded). START re-plans from the
//    current hold pose when the platform moved since the check (a program starts from the current
//    pose: no jump). Planning runs on a worker thread; the hold setpoint keeps being published.
//  - I/O events (M62..M65, M7..M9) fire at their time in the program as IoCommand (apply_mask
//    IO_APPLY_MAGNETS / IO_APPLY_WATER_JET); the tool axis (W) goes out as IO_APPLY_TOOL_AXIS
//    targets while it moves. M0 pauses the program.
//  - Pause / abort: the program time is scaled down to rest along the path (smoothstep time scaling,
//    continuous acceleration); resume scales it back up. Abort then drops the program (jet off).
//  - SafetyState STOPPING: the motion is replaced by the cell's stop profile (CartesianStop, cell
//    stop settings), then held; STOPPED / FAULT: hold at the measured pose; every motion request is
//    refused until NORMAL ("start refused: safety state STOPPED (reset first)"). Back in NORMAL
//    nothing moves until a new request, which starts from the measured pose.
//  - Teleop: TELEOP_ON needs a recent TeleopCommand with the dead-man held; TeleopGenerator with
//    the dead-man / stale-command deceleration and workspace clipping; TELEOP_OFF decelerates.
//  - Part traceability: IoState.magnet_holding transitions give PICKED / PLACED / DROPPED
//    (released while commanded on) events on PartEvent and, with --parts-log, as JSON lines.
//
// Lifecycle on ServiceStatus: READY until the first DriveState, ACTIVE while publishing,
// STOPPING on SIGINT/SIGTERM, FINISHED.

#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::trajectory_service {

struct TrajectoryServiceOptions {
  runtime::ServiceOptions service;
  std::string parts_log;                   // JSON-lines part log (append-only); empty = none
  double teleop_speed_fraction = 0.25;     // [-] teleop speed at full deflection / cell limit, (0, 1]
  double move_speed_fraction = 0.5;        // [-] default speed of move-to / home, (0, 1]
  int pose_estimate_max_age = 10;          // [cycles] PoseEstimate older than this is not used
  int status_period = 50;                  // [cycles] MotionStatus period while moving (and on change)
  std::optional<double> mass;              // [kg] total moving mass for the program check (default: platform)
};

// Adds --cell --domain --partition --log-level --log-file and the trajectory options.
void add_trajectory_options(CLI::App& app, TrajectoryServiceOptions& options);

// Checks the option values; throws std::invalid_argument naming the option and the value.
void validate_options(const TrajectoryServiceOptions& options);

class TrajectoryService {
 public:
  explicit TrajectoryService(TrajectoryServiceOptions options);
  ~TrajectoryService();
  TrajectoryService(const TrajectoryService&) = delete;
  TrajectoryService& operator=(const TrajectoryService&) = delete;

  // Runs until SIGINT/SIGTERM; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::trajectory_service
