#pragma once
// Soft-stop (SS1) decelerations, docs/design/control.md "Stops":
//  (a) fixed window T: two constant-jerk phases of T/2 each taking (v0, a0) to (0, 0) in exactly
//      T: a_mid = -2 v0 / T - a0 / 2, j1 = 2 (a_mid - a0) / T, j2 = -2 a_mid / T. From a0 = 0 the
//      travel is v0 T / 2 (0.4 m/s in 0.5 s: 100 mm) with a peak deceleration 2 v0 / T.
//  (b) time-optimal under j_max, a_max: the three-phase velocity change (v0, a0) -> (0, 0)
//      (s_curve.hpp); from 0.4 m/s with 10 m/s^3 and 10 m/s^2: 0.4 s and 80 mm.
// CartesianStop applies a scalar profile along the current direction of motion u = v / |v|
// (the acceleration component along u is the a0 of the profile; the rest is dropped), the
// orientation is held: no new rotation is commanded, an existing angular velocity is brought to
// zero with the same normalized profile (omega(t) = omega0 v(t) / v0), likewise the tool axis.

#include <array>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/trajectory/s_curve.hpp"
#include "cdpr/trajectory/trajectory.hpp"

namespace cdpr {

enum class [[nodiscard]] StopStatus {
  kOk,
  kLimitsExceeded,  // fixed window: the profile needs more than the given jerk/deceleration
  kInvalidInput,
};
[[nodiscard]] const char* to_string(StopStatus status);

struct StopProfile {
  std::array<double, 3> duration{};  // [s]
  std::array<double, 3> jerk{};      // [m/s^3]
  double v0 = 0.0;                   // [m/s]
  double a0 = 0.0;                   // [m/s^2]
  double total = 0.0;                // [s]
  double distance = 0.0;             // [m]
  double peak_deceleration = 0.0;    // [m/s^2] max |a|
  double peak_jerk = 0.0;            // [m/s^3] max |j|
  // Scalar state at t [s] from the start of the stop (p from 0). Allocation-free.
  [[nodiscard]] SCurveState sample(double t) const;
};

// (a) within `window` [s]. Optional limits (> 0) only flag kLimitsExceeded; the profile is
// always produced (a stop must happen).
[[nodiscard]] StopStatus fixed_window_stop(double v0, double a0, double window, StopProfile& out,
                                           double j_max = 0.0, double a_max = 0.0);
// (b) time-optimal under j_max [m/s^3], a_max [m/s^2]; |a0| is clamped to a_max.
[[nodiscard]] StopStatus time_optimal_stop(double v0, double a0, double j_max, double a_max,
                                           StopProfile& out);

// Cartesian stop trajectory from the current setpoint state.
class CartesianStop {
 public:
  // Plans from `state` (pose, twist, acceleration, tool axis) with the cell's stop settings
  // (cell.stop: profile kind, window, jerk and deceleration limits).
  [[nodiscard]] StopStatus plan(const TrajectorySample& state, const StopSettings& settings,
                                const MotionLimits& limits);
  // Sample at t [s] from the start of the stop (t >= duration: at rest). Allocation-free.
  void sample(double t, TrajectorySample& out) const;
  [[nodiscard]] double duration() const { return profile_.total; }
  [[nodiscard]] const StopProfile& profile() const { return profile_; }

 private:
  TrajectorySample start_;
  Vec3 direction_ = Vec3::Zero();   // unit along the linear velocity (zero if not moving)
  Vec3 angular_rate_ = Vec3::Zero();  // [rad per unit of the scalar]
  Vec3 linear_rate_ = Vec3::Zero();   // [m per unit of the scalar]
  double tool_rate_ = 0.0;            // [m per unit of the scalar]
  StopProfile profile_;
};

}  // namespace cdpr
