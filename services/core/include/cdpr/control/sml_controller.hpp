#pragma once
// Balancing sliding-mode / linear controller (SML, seed §4.4.2, docs/design/control.md "Controllers"), one per motor:
//   sigma      = e_qdot + lambda e_q                           [deg/s]
//   sigma_dot  = low-pass( (sigma_k - sigma_{k-1}) / T )        [deg/s^2], cut-off
//                SmlGains::sigma_dot_filter_hz (<= 0: raw difference)
//   alpha      = max(1 - beta (|sigma|/(|sigma|+eps_s) + |sigma_dot|/(|sigma_dot|+eps_sd)), 0)
//   tau_c_dot  = K1 |sigma|^(alpha/(2-alpha)) sgn(sigma) + K2 |sigma_dot|^alpha sgn(sigma_dot)
//   tau_c     += T tau_c_dot   (explicit Euler at the loop rate), clamped to +-torque_limit
//                (anti-windup: the integrator never leaves the torque the drive can produce).
// Units: the seed's gains are in degrees, motor side (seed table 4.2, docs/design/cells.md "ROMP"), so the joint errors
// e_q [rad] and e_qdot [rad/s] are converted to degrees inside update(); tau_c stays in N·m.
// Sign: with e = q_d - q the plant's input gain is negative in the seed's convention, so the
// stable law has PLUS signs (docs/design/control.md "Controllers"); sml_controller_test proves it in closed loop.
// alpha -> 0: twisting algorithm (robust); alpha -> 1: linear law tau = K2 sigma + K1 int sigma.
// With eps_s = eps_sd = 0 (and beta >= 1/2) alpha = 0 whenever sigma, sigma_dot != 0: twisting.
// 0/0 in the alpha terms counts as 0. Allocation-free.

#include <cstdint>

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

struct SmlOutput {
  CableVector tau_c = CableVector::Zero();      // [N·m] controller torque after the clamp
  CableVector tau_c_dot = CableVector::Zero();  // [N·m/s] torque derivative of this cycle
  CableVector sigma = CableVector::Zero();      // [deg/s]
  CableVector sigma_dot = CableVector::Zero();  // [deg/s^2] filtered
  CableVector alpha = CableVector::Zero();      // [-] in [0, 1]
  std::uint32_t saturated = 0;                  // bit i-1: motor i clamped this cycle
};

enum class SmlStatus {
  kOk,
  kSaturated,  // at least one integrator was clamped to the torque limit (anti-windup active)
};

class SmlController {
 public:
  SmlController() = default;
  // gains: the seed's degree units; period [s] > 0; torque_limit [N·m] > 0 per motor.
  // Throws std::invalid_argument naming the gain and its range on invalid values.
  SmlController(const SmlGains& gains, double period, const CableVector& torque_limit);

  // Bumpless start: the integrator state becomes tau_c0 (clamped), sigma_{k-1} the sigma of the
  // given errors and the filtered sigma_dot zero.
  void reset(const CableVector& e_q, const CableVector& e_qdot, const CableVector& tau_c0);

  // One control period. e_q [rad], e_qdot [rad/s].
  [[nodiscard]] SmlStatus update(const CableVector& e_q, const CableVector& e_qdot, SmlOutput& out);

  [[nodiscard]] const CableVector& tau_c() const { return tau_; }
  [[nodiscard]] const SmlGains& gains() const { return gains_; }
  [[nodiscard]] double period() const { return period_; }

  // alpha of the adaptation law (exposed for tests and analysis).
  [[nodiscard]] static double adaptation(const SmlGains& gains, double sigma, double sigma_dot);
  // |x|^a sgn(x), sgn(0) = 0.
  [[nodiscard]] static double signed_power(double x, double a);

 private:
  SmlGains gains_;
  double period_ = 0.002;
  double filter_gain_ = 1.0;
  CableVector limit_ = CableVector::Constant(1e300);
  CableVector tau_ = CableVector::Zero();
  CableVector sigma_previous_ = CableVector::Zero();
  CableVector sigma_dot_ = CableVector::Zero();
  bool started_ = false;
};

}  // namespace cdpr
