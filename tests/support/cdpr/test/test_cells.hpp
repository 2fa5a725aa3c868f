#pragma once
// The reference cells and random poses for tests and benchmarks.

#include <filesystem>
#include <random>
#include <string>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::test {

// deploy/cells/<name>.textproto of the source tree.
[[nodiscard]] std::filesystem::path cell_path(const std::string& name);

// The cell `name` ("romp" or "rowc"), loaded once and cached.
[[nodiscard]] const CellModel& cell(const std::string& name);

// A pose drawn uniformly in the inner part of the cell's workspace box (`margin` [m] from each
// face) with roll, pitch, yaw uniform in [-max_angle, max_angle] [rad].
[[nodiscard]] Pose random_pose(const CellModel& cell, std::mt19937& rng, double margin = 0.2,
                               double max_angle = 0.1);

}  // namespace cdpr::test
