#pragma once
// The reference cdpr-control follows while PlatformSetpoint is stale (docs/design/control.md "Stops": control
// holds on a stale setpoint). Holding the last setpoint pose at once is a velocity step from the
// path speed to zero: the position loop then asks for the whole braking wrench in one cycle (ROWC
// at 0.1 m/s: an infeasible tension distribution and an STO after a 12 ms gap of the trajectory
// service). Instead the reference comes to rest from the last one control used, along its twist,
// at the cell's stop deceleration, and holds where it stops; when the setpoints come back they
// differ from it by a(t)^2-small amounts (0.5 * a * t^2: 0.1 mm after 10 ms at 2 m/s^2).
//
// Frames: pose of F_p in F_b, twist [v (m/s); omega (rad/s)] in F_b (omega applied on the left of
// the rotation, as the setpoints). One stop time for both parts: t_s = max(|v|, |omega| * 1 m) / a,
// an angular speed counting as its travel at 1 m from the axis; the twist falls linearly to zero
// in t_s, so the platform keeps its path direction while it stops.

#include "cdpr/model/pose.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

struct StaleSetpointReference {
  Pose pose;
  Twist twist = Twist::Zero();         // [m/s, rad/s]
  Twist acceleration = Twist::Zero();  // [m/s^2, rad/s^2]
  bool at_rest = true;
};

// `elapsed` [s] since the reference (pose, twist) was last followed (>= 0), `deceleration`
// [m/s^2] > 0 (cell.stop.deceleration_limit).
[[nodiscard]] StaleSetpointReference stop_from(const Pose& pose, const Twist& twist, double elapsed,
                                               double deceleration) noexcept;

}  // namespace cdpr
