#pragma once
// Cartesian stiffness K = dw_e/dX = K_p + K_a of the elastic cable system (docs/design/model.md "Cartesian stiffness"), with
// increments X = (dp, dphi). K_p = sum k_i w_i w_i^T;
// K_a = -sum t_i [ -Q_i, Q_i [b_i]x ; -[b_i]x Q_i, ([e_i]x + [b_i]x Q_i) [b_i]x ],
// where Q_i = -d e_i / d B_i. For exit points Q_i = (I - e_i e_i^T) / l_i (P_i / l_i, P_i = I - e_i e_i^T);
// with swivel pulleys Q_i = f f^T / l_c + n n^T / rho (in-plane and out-of-plane rotation of the
// cable, see CableGeometry::inverse_swivel_lever), which the finite-difference tests confirm.

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

struct CartesianStiffness {
  Mat6 K = Mat6::Zero();          // [N/m, N/rad, N·m/m, N·m/rad]
  Mat6 K_p = Mat6::Zero();        // passive (elastic) part, symmetric positive semi-definite
  Mat6 K_a = Mat6::Zero();        // active (tension) part, not symmetric
  CableVector k = CableVector::Zero();  // [N/m] cable stiffnesses used
};

// K at the geometry `geometry` with cable tensions `tensions` [N]; cable stiffnesses from
// cable_stiffnesses() (dead lengths included). Allocation-free.
void compute_cartesian_stiffness(const CellModel& cell, const CableGeometry& geometry,
                                 const CableVector& tensions, CartesianStiffness& out);

}  // namespace cdpr
