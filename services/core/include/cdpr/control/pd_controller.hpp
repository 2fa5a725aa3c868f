#pragma once
// Decentralised PD joint controller, one per motor (docs/design/control.md "Controllers"):
//   tau_c = K_p e_q + K_d e_qdot,   e_q = q_d - q [rad],  e_qdot = qdot_d - qdot [rad/s].
// Gains are per radian (the cell loader converts the seed's per-degree table 4.1 values once).
// Positive tau_c winds the cable in, which raises q: the law is stable with positive gains.

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

struct PdControllerGains {
  CableVector kp = CableVector::Zero();  // [N·m/rad]
  CableVector kd = CableVector::Zero();  // [N·m·s/rad]

  // The same gains on every motor (cell.control.pd). Throws std::invalid_argument on negative
  // or non-finite gains.
  [[nodiscard]] static PdControllerGains uniform(const PdGains& gains);
};

class PdController {
 public:
  PdController() = default;
  explicit PdController(const PdControllerGains& gains);

  // [N·m] tau_c for the joint errors. Stateless, allocation-free.
  [[nodiscard]] CableVector update(const CableVector& e_q, const CableVector& e_qdot) const {
    return gains_.kp.cwiseProduct(e_q) + gains_.kd.cwiseProduct(e_qdot);
  }

  [[nodiscard]] const PdControllerGains& gains() const { return gains_; }

 private:
  PdControllerGains gains_;
};

}  // namespace cdpr
