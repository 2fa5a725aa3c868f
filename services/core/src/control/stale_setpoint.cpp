#include "cdpr/control/stale_setpoint.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

StaleSetpointReference stop_from(const Pose& pose, const Twist& twist, double elapsed, double deceleration) noexcept {
  constexpr double kAngularArm = 1.0;  // [m] an angular speed counts as its travel at this distance
  StaleSetpointReference out;
  out.pose = pose;
  const double speed = std::max(twist.head<3>().norm(), twist.tail<3>().norm() * kAngularArm);  // [m/s]
  if (!(deceleration > 0.0) || speed <= 0.0) return out;
  const double stop_time = speed / deceleration;  // [s]
  const double t = std::clamp(elapsed, 0.0, stop_time);
  const double travelled = t - t * t / (2.0 * stop_time);  // [s] of the initial twist
  out.pose.position = pose.position + travelled * twist.head<3>();
  out.pose.rotation = rotation_exp(Vec3(travelled * twist.tail<3>())) * pose.rotation;
  out.at_rest = elapsed >= stop_time;
  if (!out.at_rest) {
    out.twist = (1.0 - t / stop_time) * twist;
    out.acceleration = -twist / stop_time;
  }
  return out;
}

}  // namespace cdpr
