#pragma once
// cdpr-estimation: payload mass / centre of mass and platform pose of a cell. It reacts to every
// DriveState (processed in cycle order, none skipped while it keeps up) with the CableTension of
// the same cycle when the cell has force sensors, and publishes per cycle:
//
//  - PoseEstimate: forward kinematics (cdpr/estimation/forward_kinematics.hpp, the cell's IGM)
//    from the encoder lengths, warm-started from the previous solution (cold start from the fresh
//    PlatformSetpoint, else the cell's home), with the elastic correction from the measured
//    tensions when the force sensors are healthy. valid = converged and residual <= max_pose_residual
//    (at least 5 mm on a cell without force sensors: no elastic correction there);
//    failure NOT_CONVERGED / SINGULAR / NO_INPUT (encoder fault, too few cables, IGM failure) /
//    RESIDUAL_TOO_LARGE.
//  - PayloadEstimate: cdpr/estimation/payload_estimator.hpp with model I (points) or II (pulleys)
//    (the cell's estimation model, --model overrides) and tensions from the force sensors, the
//    motor torques minus friction and motor inertia, or the raw torques (t = (N/r_w) tau), the cell's
//    source by default (--source overrides), low-pass filtered. W is evaluated at the FK pose when
//    it is valid, else at the fresh PlatformSetpoint's pose (the log says which, once per change).
//    valid = false while: the sensors used report SENSOR_FAULT / OUT_OF_RANGE / ABSENT or are stale
//    (> 5 cycles), the drives used for torques are faulty, disabled, in STO or braked, no pose is
//    available, or the PayloadEstimator says so (speed, acceleration, low tension...). The
//    dynamics checked are the largest (linear norm) of the setpoint's and two measured ones: the
//    twist from the motor speeds by least squares on W^T v = (r_w/N) qdot with its filtered
//    derivative, and the vertical velocity / acceleration of the FK position
//    (state_variable_filter.hpp, pose_motion_filter_cutoff), which also sees the platform bouncing
//    on the elastic cables while the motors stand still (a plate drop); vertical only, because
//    that is what corrupts the mass (relative error a_z / g0), while a horizontal elastic sway
//    moves the centre of mass by millimetres only. After a speed / acceleration violation the
//    estimate stays invalid for the memory of the tension filter (PayloadEstimatorOptions::
//    dynamics_hold). The reason is logged once per change.
//
// Lifecycle on ServiceStatus: READY until the first DriveState, ACTIVE while estimating, STOPPING
// on SIGINT/SIGTERM, FINISHED. Cycle compute time in ServiceStatus (host statistics).

#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/runtime/service/service_options.hpp"

namespace cdpr::estimation_service {

// Where the payload estimate takes its tensions from.
enum class PayloadSource {
  kSensors,     // CableTension (force sensors)
  kTorques,     // measured torques minus the friction model and the motor inertia term
  kRawTorques,  // (N / r_w) * measured torque, uncompensated
};

struct EstimationServiceOptions {
  runtime::ServiceOptions service;
  std::optional<std::string> model;   // --model points|pulleys (default: the cell's estimation model)
  std::optional<std::string> source;  // --source sensors|torques|raw-torques (default: the cell's)
  std::string calibration_file;       // --calibration FILE (pre-tensions, home angles, friction)
  double max_pose_residual = 1e-3;    // [m] PoseEstimate valid only below this RMS length residual
  double dynamics_filter_cutoff = 5.0;  // [Hz] low-pass of the measured twist and acceleration
  // [Hz] second-order filter of the FK position for its velocity and acceleration: 2 Hz keeps the
  // acceleration noise of the FK pose (ROMP ~0.07 mm -> ~0.012 m/s^2) far below max_acceleration.
  double pose_motion_filter_cutoff = 2.0;
};

// Adds --cell --domain --partition --log-level --log-file, --model, --source and --calibration.
void add_estimation_options(CLI::App& app, EstimationServiceOptions& options);

// Checks the override spellings without a cell; throws std::invalid_argument naming the option.
void validate_overrides(const EstimationServiceOptions& options);

// The payload model and source of the options on top of `cell`. payload_source throws
// std::invalid_argument for --source sensors on a cell without force sensors.
[[nodiscard]] KinematicModel payload_model(const EstimationServiceOptions& options, const CellModel& cell);
[[nodiscard]] PayloadSource payload_source(const EstimationServiceOptions& options, const CellModel& cell);

[[nodiscard]] const char* to_string(PayloadSource source);

class EstimationService {
 public:
  // Loads the cell (and calibration) and creates the DDS entities. Throws on configuration errors.
  explicit EstimationService(EstimationServiceOptions options);
  ~EstimationService();
  EstimationService(const EstimationService&) = delete;
  EstimationService& operator=(const EstimationService&) = delete;

  // Runs until SIGINT/SIGTERM; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdpr::estimation_service
