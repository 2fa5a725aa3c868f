#pragma once

#include <cstddef>
#include <cstdint>

#include "cdpr/proto/hmi.pb.h"

// Deterministic example messages of every HMI channel, shaped like a ROMP cell (8 cables,
// 4 magnets). Test data only: the golden files in tests/data/hmi and the synthetic test source
// are built from them.
namespace cdpr::gateway::testing {

// The snapshot of drive cycle `cycle` (500 Hz): the platform moves on a slow circle.
[[nodiscard]] hmi::CellSnapshot example_snapshot(std::uint64_t cycle, std::size_t plate_count = 3);
[[nodiscard]] hmi::CellGeometry example_geometry();
[[nodiscard]] hmi::ProgramText example_program();
[[nodiscard]] hmi::PartEvent example_part_event(std::uint32_t plate_id);
[[nodiscard]] hmi::SessionState example_session_state();

[[nodiscard]] hmi::TeleopInput example_teleop(std::uint64_t seq, bool dead_man);
[[nodiscard]] hmi::MagnetCommand example_magnet_command();
[[nodiscard]] hmi::ProgramCommand example_program_command();
[[nodiscard]] hmi::SafetyCommand example_safety_command(hmi::SafetyAction action);
[[nodiscard]] hmi::IoCommand example_io_command();
// START at 1 N·m with the home stops confirmed.
[[nodiscard]] hmi::CalibrationCommand example_calibration_command();

} // namespace cdpr::gateway::testing
