#pragma once
// Second-order state-variable filter of a measured position: the filtered position, its velocity
// and its acceleration, per axis
//   xddot = w^2 (u - x) - 2 zeta w xdot,   w = 2 pi f_c,
// i.e. x = H(s) u with H(s) = w^2 / (s^2 + 2 zeta w s + w^2) (unit DC gain), xdot = s H u and
// xddot = s^2 H u: the derivatives of a low-passed position, without differentiating noise twice.
// The high-frequency gain from u to xddot is w^2, so white position noise sigma [m] gives an
// acceleration noise of about w^2 sigma (ROMP forward kinematics with the elastic correction:
// sigma ~ 0.07 mm, f_c = 2 Hz -> ~0.012 m/s^2). A constant velocity or acceleration is tracked
// without steady-state error in xdot / xddot.
// Discretisation: semi-implicit (symplectic) Euler at the sample period T, stable for w T < 2
// (checked by the constructor with a margin: w T <= 1). The first sample after construction or
// reset() initialises x = u, xdot = xddot = 0 (no transient from zero).
// Used by cdpr-estimation to see the platform motion in the forward-kinematics pose, which (with
// the elastic correction from the force sensors) includes the platform bouncing on the elastic
// cables while the motors stand still. Allocation-free.

#include "cdpr/model/types.hpp"

namespace cdpr {

struct StateVariableFilterOptions {
  double cutoff = 2.0;    // [Hz] f_c, > 0
  double damping = 0.7;   // [-] zeta, > 0 (0.7: flat amplitude response, little overshoot)
  double period = 0.002;  // [s] T, > 0 (1 / control rate)
};

struct StateVariableFilterOutput {
  Vec3 position = Vec3::Zero();      // [m] x, low-passed u
  Vec3 velocity = Vec3::Zero();      // [m/s] xdot
  Vec3 acceleration = Vec3::Zero();  // [m/s^2] xddot
};

class StateVariableFilter {
 public:
  // Throws std::invalid_argument naming the option for cutoff, damping or period <= 0, or w T > 1.
  explicit StateVariableFilter(const StateVariableFilterOptions& options = {});

  // Filters one sample u [m] (one period after the previous one) into `output`.
  void update(const Vec3& sample, StateVariableFilterOutput& output);
  // Forgets the state: the next sample initialises it.
  void reset() { initialized_ = false; }

  [[nodiscard]] bool initialized() const { return initialized_; }
  [[nodiscard]] const StateVariableFilterOptions& options() const { return options_; }

 private:
  StateVariableFilterOptions options_;
  double omega_ = 0.0;  // [rad/s] w
  Vec3 position_ = Vec3::Zero();  // [m]
  Vec3 velocity_ = Vec3::Zero();  // [m/s]
  bool initialized_ = false;
};

}  // namespace cdpr
