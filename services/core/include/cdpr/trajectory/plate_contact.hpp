#pragma once
// Which plate a pick picks: the workspace check of a program adds the plate's mass to the payload
// from the magnet switch-on that picks it until the magnets are switched off (M62-M65 events).
// The rule is the plant's (plant.cpp): an energized magnet whose face centre lies on the plate's
// top face (inside its x-y extent, within `tolerance` of its plane) holds the plate. Plates are
// taken at their rest positions of the cell file, axis-aligned with F_b.

#include <cstdint>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/pose.hpp"

namespace cdpr {

// Index in cell.plates of the plate touched by an energized magnet of `magnets` (bit i = magnet i)
// with the platform at `pose`, or -1 when none.
[[nodiscard]] int plate_in_contact(const CellModel& cell, const Pose& pose, std::uint32_t magnets,
                                   double tolerance);

// Plate `plate` at rest, picked with the platform at `pose`, as a body fixed to the platform:
// mass [kg], centre of mass [m] in F_p relative to P, inertia at the centre of mass in F_p axes.
[[nodiscard]] MassProperties carried_plate(const Plate& plate, const Pose& pose);

}  // namespace cdpr
