#pragma once
// `cdpr calibrate manual` against the running cell: the guided home-pose procedure
// (cdpr/calibration/manual_calibration.hpp) fed from DriveState and CableTension, its torques
// applied by cdpr-control through CalibrationTorque requests (idl/dds/control.idl). Control's
// guard (calibration_torque_mode.hpp) refuses a platform away from home, a moving one, a stopped
// cell; control returns to position control when the tool stops sending (killed: 200 ms).
//
// Tensions: the force sensors (CableTension); on a cell without them the drives' measured torque
// divided by r_w / N (friction included).

#include <cstdint>
#include <optional>
#include <string>

#include "cdpr/calibration/manual_calibration.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr::tools {

struct LiveCalibrationOptions {
  std::optional<std::uint32_t> domain;
  std::string partition;          // empty: the cell name
  double torque = 1.0;            // [N·m] pre-tension torque per motor
  double timeout = 60.0;          // [s] the whole procedure at most
  double connect_timeout = 5.0;   // [s] for the first DriveState and ControlStatus
  bool print_steps = true;        // one line per step on stdout
};

// Runs the procedure; returns the record. Throws CommandFailure: exit 1 refused or aborted (the
// reason named), 3 no running cell (no DriveState / ControlStatus within connect_timeout).
[[nodiscard]] calibration::CalibrationRecord run_manual_calibration_live(const CellModel& cell,
                                                                        const LiveCalibrationOptions& options);

}  // namespace cdpr::tools
