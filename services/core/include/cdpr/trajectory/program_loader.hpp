#pragma once
// The whole pipeline of a motion program, as the trajectory service and `cdpr gcode` use it:
// interpret (gcode_interpreter.hpp) -> plan (motion_planner.hpp) -> check every sample at the cell
// rate (workspace_checker.hpp). A program that fails anything is rejected whole: no trajectory.

#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "cdpr/trajectory/gcode_interpreter.hpp"
#include "cdpr/trajectory/workspace_checker.hpp"

namespace cdpr {

struct ProgramOptions {
  GcodeOptions gcode;
  std::optional<Pose> start;              // default cell.home
  double start_tool = 0.0;                // [m]
  double rate = 0.0;                      // [Hz] check rate; 0 = cell.control.rate
  std::optional<MassProperties> payload;  // default cell.platform (TensionWorkspaceChecker)
  bool dynamic_check = true;              // include the inertial wrench in the check
  double max_duration = 8.0 * 3600.0;     // [s] longer plans are rejected
  // Checker to use instead of the default TensionWorkspaceChecker(cell, payload) (not owned).
  const WorkspaceChecker* checker = nullptr;
};

struct LoadedProgram {
  std::shared_ptr<const Trajectory> trajectory;  // null when rejected
  std::vector<GcodeError> errors;                // empty when accepted
  [[nodiscard]] bool ok() const { return trajectory != nullptr && errors.empty(); }
};

[[nodiscard]] LoadedProgram load_gcode_program(std::string_view text, std::string_view name,
                                               const CellModel& cell,
                                               const ProgramOptions& options = {});

// Checks an already planned trajectory (built-in programs); errors name `name` and the step's
// source when `program` is given.
[[nodiscard]] std::vector<GcodeError> check_planned_trajectory(const Trajectory& trajectory,
                                                               std::string_view name,
                                                               const CellModel& cell,
                                                               const ProgramOptions& options,
                                                               const GcodeProgram* program);

}  // namespace cdpr
