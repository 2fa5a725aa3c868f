#pragma once
// The seed's test trajectories as built-in programs (docs/design/cells.md "Test trajectories"), under the names
//   romp-test-trajectory  ROMP A -> E -> A (60 s), each segment a rest-to-rest s-curve
//   rowc-test-line        ROWC straight line x 0.8 -> 2.2 m at 0.1 m/s, 0.2 m/s^2
//   rowc-cleaning         ROWC raster with tool-axis depths and the jet on while cleaning
//   romp-pick-place       ROMP pick-and-place of plates M1 and M2 with the magnets
// Their G-code is embedded here and is identical to deploy/programs/<name>.ngc (a test checks).
// "In 4 s / in 11 s" cannot be written in G-code (feeds, not durations): the built-in
// romp-test-trajectory is planned directly from PlanSteps with prescribed durations (the exact
// arc B-C-D, exact stops at A..E), after an approach from the start pose to A at 0.25 m/s; its
// G-code file is the equivalent with feeds (cruise speeds of the same s-curves; the arc as chords).
// The core takes program text + name; mapping a name to a file is the tool's / service's job:
// a program argument that is one of these names (and not an existing file) means the built-in.

#include <optional>
#include <span>
#include <string_view>

#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {

[[nodiscard]] std::span<const std::string_view> builtin_program_names();
// The G-code text of a built-in program, or nullopt for an unknown name.
[[nodiscard]] std::optional<std::string_view> builtin_program_text(std::string_view name);
// Plans and checks the built-in `name` (romp-test-trajectory: the exact prescribed-duration
// version; the others: their G-code). Unknown name: an error "NAME:1:1: unknown built-in program".
[[nodiscard]] LoadedProgram load_builtin_program(std::string_view name, const CellModel& cell,
                                                 const ProgramOptions& options = {});
// The prescribed-duration plan steps of the ROMP test trajectory from `start` (approach to A
// first when start is more than 1 mm away), with the cell's limits.
[[nodiscard]] std::vector<PlanStep> romp_test_trajectory_steps(const CellModel& cell,
                                                               const Pose& start);

}  // namespace cdpr
