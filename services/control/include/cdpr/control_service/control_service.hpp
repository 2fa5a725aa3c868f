#pragma once
// cdpr-control: the real-time loop of a cell. It reacts to every DriveState, runs the cell's
// ControlCycle (cdpr/control/control_cycle.hpp) with the latest PlatformSetpoint, CableTension and
// PayloadEstimate, and answers with DriveCommand{cycle} and ControlStatus.
//
// Behaviour (docs/design/architecture.md "Safety chain"):
//  - Start: the pose is found by forward kinematics from the encoders and held; the cycle is reset
//    from the measured state (bumpless: the holding torque comes from the measured tensions).
//  - A PlatformSetpoint for another cycle than the DriveState's (one cycle late, or ahead) is
//    moved to the DriveState's cycle along its twist and acceleration.
//  - A PlatformSetpoint older than 5 drive cycles is stale: the reference comes to rest from the
//    last one followed, along its twist at stop.deceleration_limit, and holds (stale_setpoint.hpp;
//    before any setpoint: the start pose); control says so once in the log.
//  - PC3: a PayloadEstimate that stops arriving leaves the last valid estimate in use (ControlCycle).
//  - Drives: enable = true while the SafetyState (once seen) is NORMAL or STOPPING. After an STO the
//    drives need an enable edge: control sends enable = false while DriveState reports STO (the
//    drives leave the trip on a disable received while *they* see safety allowing motion), then
//    restarts the cycle from the measured state and enables when safety allows.
//  - Calibration (CalibrationTorque, calibration_torque_mode.hpp): a maintainer tool's request drives
//    the motor torques directly while the guard allows it (home pose, at rest, safety allowing
//    motion, requests within 200 ms, no motion started); ControlStatus.mode / calibration_refusal
//    tell the tool. Leaving torque mode restarts position control from the measured state.
//
// Lifecycle on ServiceStatus: READY until the first DriveState, ACTIVE while answering, STOPPING on
// SIGINT/SIGTERM, FINISHED.

#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cdpr/control/control_cycle.hpp"
#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::control_service {

struct ControlServiceOptions {
  runtime::ServiceOptions service;
  std::optional<std::string> architecture;  // PC1|PC2|PC2+|PC3|PCE|TC1|TC2 (default: the cell's)
  std::optional<std::string> controller;    // PD|SML
  std::optional<std::string> tda;           // barycenter|sotda|closed-form|...
  std::optional<double> nu;                 // SOTDA intermediate solution
  std::optional<double> known_mass;         // [kg] total moving mass for PC2+ / PCE / TC1 / TC2
  std::optional<std::string> pce_mass;      // PCE: known (on PC2+) | estimate (on PC3: PayloadEstimate)
  std::string calibration_file;             // calibration file (pre-tensions, home angles)
};

// Adds --cell --domain --partition --log-level --log-file and the control overrides.
void add_control_options(CLI::App& app, ControlServiceOptions& options);

// The ControlCycleOptions of the command-line overrides on top of `cell`; throws
// std::invalid_argument naming the option and the value.
[[nodiscard]] ControlCycleOptions cycle_options(const ControlServiceOptions& options, const CellModel& cell);

// Checks the override spellings without a cell (for usage errors before anything starts).
void validate_overrides(const ControlServiceOptions& options);

class ControlService {
 public:
  explicit ControlService(ControlServiceOptions options);
  ~ControlService();
  ControlService(const ControlService&) = delete;
  ControlService& operator=(const ControlService&) = delete;

  // Runs until SIGINT/SIGTERM; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::control_service
