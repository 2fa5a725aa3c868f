#pragma once
// The client side of the guided manual calibration against a running cell (docs/design/calibration.md "Manual calibration"), shared
// by `cdpr calibrate manual` and the gateway's maintainer command: feeds the procedure
// (cdpr/calibration/manual_calibration.hpp) from DriveState, CableTension and ControlStatus and
// checks cdpr-control's answers to its CalibrationTorque requests (idl/dds/control.idl,
// cdpr/control/calibration_torque_mode.hpp). No I/O: the caller takes the samples, calls update()
// at about 50 Hz (control drops a session after 200 ms without a request) and writes the returned
// request; after finished() it writes release() a few times. The procedure's clock advances by
// at most kMaxProcedureStep per update: after a stall of the caller (a loaded tool or gateway) the
// ramps continue from where they were instead of jumping the torque by the stalled time's worth.
// The take-over timeout counts in `now`.
//
// Tensions: the force sensors; on a cell without them the drives' measured torque / (r_w / N).

#include <cstdint>
#include <optional>
#include <string>

#include "cdpr/calibration/manual_calibration.hpp"
#include "cdpr/model/cell_model.hpp"
#include "idl/dds/control.h"
#include "idl/dds/drive.h"

namespace cdpr::runtime {

inline constexpr double kMaxProcedureStep = 0.05;  // [s] largest advance of the procedure's clock per update

class ManualCalibrationClient {
 public:
  // `torque` [N·m] per motor; throws std::invalid_argument naming it when it is not in
  // (0, the torque of the cell's maximum tension].
  ManualCalibrationClient(const CellModel& cell, double torque, std::uint32_t session);

  // One step at `now` [s] (monotonic). `tension` may be null on a cell without force sensors.
  // Returns the request to write.
  [[nodiscard]] const cdpr_CalibrationTorque& update(double now, const cdpr_DriveState& drive,
                                                     const cdpr_CableTension* tension,
                                                     const cdpr_ControlStatus& status, bool abort);
  // The request that hands the motors back to position control.
  [[nodiscard]] cdpr_CalibrationTorque release();

  [[nodiscard]] bool finished() const { return finished_; }
  // Empty while running and after success; else why it stopped (the control refusal named).
  [[nodiscard]] const std::string& failure() const { return failure_; }
  [[nodiscard]] std::optional<calibration::CalibrationRecord> record() const { return procedure_.record(); }
  [[nodiscard]] const calibration::ManualCalibrationOutput& output() const { return out_; }
  [[nodiscard]] std::uint32_t session() const { return session_; }

  // A non-zero session id from the clock and the process id.
  [[nodiscard]] static std::uint32_t new_session();

 private:
  void fail(std::string why);

  const CellModel& cell_;
  CableVector rho_ = CableVector::Zero();
  std::uint32_t session_ = 0;
  calibration::ManualCalibrationProcedure procedure_;
  calibration::ManualCalibrationInput in_;
  calibration::ManualCalibrationOutput out_;
  cdpr_CalibrationTorque request_{};
  std::uint64_t counter_ = 0;
  double start_ = -1.0;  // [s]
  double last_now_ = 0.0;        // [s] `now` of the previous update
  double procedure_time_ = 0.0;  // [s] the procedure's clock
  bool taken_over_ = false;
  bool finished_ = false;
  std::string failure_;
};

}  // namespace cdpr::runtime
