#pragma once
// Dynamic feedforward of the PC architectures (docs/design/control.md "Architectures"):
//   w_ff  = I_p vdot_d + C v_d - w_g - w_e           (required_cable_wrench, platform_dynamics.hpp)
//   tau_da = (r_w / N) W+ w_ff,   W+ = W^T (W W^T)^-1 (minimum-norm tensions)
// and the friction compensation tau_fc = F_c tanh(qdot_d / v_s) + F_v qdot_d (smoothed sign,
// friction_model.hpp). Allocation-free.

#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

// [N] t = W+ w. Returns false (and t = 0) when W W^T is not positive definite (singular pose).
[[nodiscard]] bool pseudo_inverse_tensions(const WrenchMatrix& W, const Wrench& w, CableVector& t);

}  // namespace cdpr
