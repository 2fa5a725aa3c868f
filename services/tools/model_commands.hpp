#pragma once
// JSON of the model subcommands, shared by `igm`, `model` and the tests of the tool.

#include <nlohmann/json.hpp>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::tools {

// IGM at `pose`: lengths, directions, wrench_matrix, swivel_angles, wrap_angles, motor_angles.
[[nodiscard]] nlohmann::json igm_json(const CellModel& cell, KinematicModel model, const Pose& pose);

}  // namespace cdpr::tools
