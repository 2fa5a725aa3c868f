#pragma once
// Guided manual calibration at the home pose (docs/design/calibration.md "Manual calibration", seed §3.2),
// the procedure logic without any transport: the caller (the cdpr tool over DDS, the HMI) feeds
// the measured tensions and motor states and applies the torque command it returns.
//
// Steps:
//   kWaitHome   the operator confirms that the platform rests against the home stops; no torque.
//   kRelease    when the drives held torques at the confirmation (applied_torques, e.g. the
//               position control holding the platform at home), each ramps linearly to zero in
//               release_time and stays there for release_settle_time: the cables pay out until
//               friction holds them and the stops carry the platform, so that the pre-tension is
//               measured winding in (skipped when no torque was applied).
//   kRamp       the motor torques ramp linearly from 0 to pretension_torque in ramp_time (positive
//               torque winds cable in: the cables are straightened without lifting the platform).
//   kSettle     hold the torque until the mean tension of every cable over a window of
//               settle_time differs from the previous window's by at most stability_tolerance
//               (means, so that sensor noise does not count as drift) and every motor is slower
//               than max_motor_speed; settle_timeout without that -> aborted (kNotSettled).
//   kRecord     hold and average the tensions (t_cal) and motor angles (q_home) for record_time.
//   kDone       the record is available (CalibrationRecord); the torque is still commanded.
//   kAborted    fault() tells why; the torque command is zero and torque_enabled is false.
// A motor faster than max_motor_speed in kSettle/kRecord means the platform lifts or a cable
// slips (kPlatformMoved); recorded tensions outside [min_tension, max_tension] give
// kTensionOutOfRange. The operator may abort in any step.

#include <optional>
#include <string>

#include "cdpr/model/types.hpp"

namespace cdpr::calibration {

// Content of the cell's calibration file (idl/proto/cell.proto CalibrationFile, format 1), loaded
// by the services at start. Absent entries keep the cell file's values.
struct CalibrationRecord {
  std::string cell;                               // name of the cell it was measured on
  std::string created;                            // ISO 8601 time stamp (informational)
  std::string method;                             // how it was measured (informational)
  std::optional<CableVector> calibration_tensions;  // [N] t_cal at home, > 0
  std::optional<CableVector> home_motor_angles;     // [rad] q_home
  std::optional<CableVector> coulomb_friction;      // [N·m] F_c per motor, >= 0
  std::optional<CableVector> viscous_friction;      // [N·m·s/rad] F_v per motor, >= 0
};

// Throws std::invalid_argument naming the field ("calibration_tensions[3] = -2 N, expected > 0").
void validate(const CalibrationRecord& record);

struct ManualCalibrationOptions {
  double pretension_torque = 1.0;     // [N·m] per motor (ROMP: 1 N·m = 667 N per cable)
  double ramp_time = 2.0;             // [s]
  double release_time = 2.0;          // [s] applied torques -> 0
  double release_settle_time = 1.0;   // [s] at zero torque before the ramp
  double settle_time = 1.0;           // [s] stability window
  double settle_timeout = 15.0;       // [s] from the end of the ramp
  double record_time = 1.0;           // [s] averaging time
  double stability_tolerance = 5.0;   // [N] change of each window-mean tension between windows
  double max_motor_speed = 0.05;      // [rad/s] while settling and recording
  double min_tension = 50.0;          // [N] recorded pre-tension bounds
  double max_tension = 2000.0;        // [N]
};

enum class ManualCalibrationStep { kWaitHome, kRelease, kRamp, kSettle, kRecord, kDone, kAborted };
enum class ManualCalibrationFault {
  kNone,
  kOperatorAbort,
  kPlatformMoved,
  kNotSettled,
  kTensionOutOfRange,
  kInvalidInput,  // non-finite measurement or time going backwards
};
[[nodiscard]] const char* to_string(ManualCalibrationStep step);
[[nodiscard]] const char* to_string(ManualCalibrationFault fault);

struct ManualCalibrationInput {
  double time = 0.0;                             // [s] monotonic
  CableVector tensions = CableVector::Zero();    // [N] measured
  CableVector motor_angles = CableVector::Zero();  // [rad]
  CableVector motor_speeds = CableVector::Zero();  // [rad/s]
  CableVector applied_torques = CableVector::Zero();  // [N·m] torques the drives apply now
  bool home_confirmed = false;                   // operator: the platform is at the home stops
  bool abort = false;                            // operator abort
};

struct ManualCalibrationOutput {
  ManualCalibrationStep step = ManualCalibrationStep::kWaitHome;
  CableVector torque_command = CableVector::Zero();  // [N·m] motor torques to apply
  bool torque_enabled = false;
  double progress = 0.0;                  // [0, 1] of the current step
  const char* instruction = "";           // operator text of the current step
};

class ManualCalibrationProcedure {
 public:
  explicit ManualCalibrationProcedure(std::string cell_name, ManualCalibrationOptions options = {});

  // One cycle (any rate, e.g. 50 Hz). Allocation-free.
  [[nodiscard]] ManualCalibrationStep update(const ManualCalibrationInput& input,
                                             ManualCalibrationOutput& output);

  [[nodiscard]] ManualCalibrationStep step() const { return step_; }
  [[nodiscard]] ManualCalibrationFault fault() const { return fault_; }
  // The record (t_cal, q_home) once step() == kDone; std::nullopt before.
  [[nodiscard]] std::optional<CalibrationRecord> record() const;

 private:
  void enter(ManualCalibrationStep step, double time);
  void abort(ManualCalibrationFault fault);

  std::string cell_;
  ManualCalibrationOptions options_;
  ManualCalibrationStep step_ = ManualCalibrationStep::kWaitHome;
  ManualCalibrationFault fault_ = ManualCalibrationFault::kNone;
  double step_start_ = 0.0;    // [s]
  double window_start_ = 0.0;  // [s]
  double last_time_ = -1e300;  // [s]
  CableVector window_sum_ = CableVector::Zero();
  CableVector previous_window_mean_ = CableVector::Zero();
  int window_samples_ = 0;
  bool has_previous_window_ = false;
  CableVector tension_sum_ = CableVector::Zero();
  CableVector angle_sum_ = CableVector::Zero();
  int samples_ = 0;
  CableVector t_cal_ = CableVector::Zero();
  CableVector q_home_ = CableVector::Zero();
  CableVector release_from_ = CableVector::Zero();  // [N·m] applied at the confirmation
};

}  // namespace cdpr::calibration
