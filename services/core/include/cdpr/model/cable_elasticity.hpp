#pragma once
// Linear elastic straight cables with dead lengths (docs/design/model.md "Elastic cables"): geometric length from the winch
// g_i = L_WA,i + l_i, unstrained length s_i, tension t_i = max(0, E S (g_i - s_i) / s_i).

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// [N] tensions of cables of unstrained lengths s [m] at geometric lengths l [m] (exit to anchor).
[[nodiscard]] CableVector elastic_tensions(const CellModel& cell, const CableVector& lengths,
                                           const CableVector& unstrained_lengths);

// [m] unstrained lengths s = E S g / (E S + t) that give tensions t [N] at lengths l [m].
[[nodiscard]] CableVector unstrained_lengths(const CellModel& cell, const CableVector& lengths,
                                             const CableVector& tensions);

// [N/m] axial stiffness dt/dg of each cable at lengths l and tensions t:
// k = E S / s = (E S + t) / (L_WA + l); for t -> 0 this is E S / (l + L_WA).
[[nodiscard]] CableVector cable_stiffnesses(const CellModel& cell, const CableVector& lengths,
                                            const CableVector& tensions);

// [m] elastic elongation from the calibration state, (l + L_WA)(t - t_cal) / (E S) (PCE, M3).
[[nodiscard]] CableVector elastic_elongations(const CellModel& cell, const CableVector& lengths,
                                              const CableVector& tensions,
                                              const CableVector& reference_tensions);

}  // namespace cdpr
