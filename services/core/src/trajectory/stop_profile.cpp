#include "cdpr/trajectory/stop_profile.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

const char* to_string(StopStatus status) {
  switch (status) {
    case StopStatus::kOk: return "ok";
    case StopStatus::kLimitsExceeded: return "limits exceeded";
    case StopStatus::kInvalidInput: return "invalid input";
  }
  return "unknown";
}

namespace {

void finish(StopProfile& out) {
  SCurveState s{0.0, out.v0, out.a0, 0.0};
  out.total = 0.0;
  out.peak_deceleration = std::abs(out.a0);
  out.peak_jerk = 0.0;
  for (int k = 0; k < 3; ++k) {
    s = propagate(s, out.jerk[k], out.duration[k]);
    out.total += out.duration[k];
    out.peak_deceleration = std::max(out.peak_deceleration, std::abs(s.a));
    if (out.duration[k] > 0.0) out.peak_jerk = std::max(out.peak_jerk, std::abs(out.jerk[k]));
  }
  out.distance = s.p;
}

}  // namespace

SCurveState StopProfile::sample(double t) const {
  if (t >= total) {
    return {distance, 0.0, 0.0, 0.0};
  }
  SCurveState s{0.0, v0, a0, 0.0};
  double remaining = std::max(t, 0.0);
  for (int k = 0; k < 3; ++k) {
    if (remaining <= duration[k]) {
      return propagate(s, jerk[k], remaining);
    }
    s = propagate(s, jerk[k], duration[k]);
    remaining -= duration[k];
  }
  return s;
}

StopStatus fixed_window_stop(double v0, double a0, double window, StopProfile& out, double j_max,
                             double a_max) {
  out = StopProfile{};
  if (!std::isfinite(v0) || !std::isfinite(a0) || !(window > 0.0) || !std::isfinite(window)) {
    return StopStatus::kInvalidInput;
  }
  out.v0 = v0;
  out.a0 = a0;
  const double half = 0.5 * window;
  const double a_mid = -2.0 * v0 / window - 0.5 * a0;
  out.duration = {half, half, 0.0};
  out.jerk = {(a_mid - a0) / half, -a_mid / half, 0.0};
  finish(out);
  const bool over = (j_max > 0.0 && out.peak_jerk > j_max * (1.0 + 1e-9)) ||
                    (a_max > 0.0 && out.peak_deceleration > a_max * (1.0 + 1e-9));
  return over ? StopStatus::kLimitsExceeded : StopStatus::kOk;
}

StopStatus time_optimal_stop(double v0, double a0, double j_max, double a_max, StopProfile& out) {
  out = StopProfile{};
  if (!std::isfinite(v0) || !std::isfinite(a0) || !(j_max > 0.0) || !(a_max > 0.0) ||
      !std::isfinite(j_max) || !std::isfinite(a_max)) {
    return StopStatus::kInvalidInput;
  }
  out.v0 = v0;
  out.a0 = std::clamp(a0, -a_max, a_max);
  const VelocityChange c = velocity_change(v0, out.a0, 0.0, a_max, j_max);
  out.duration = c.duration;
  out.jerk = c.jerk;
  finish(out);
  return StopStatus::kOk;
}

StopStatus CartesianStop::plan(const TrajectorySample& state, const StopSettings& settings,
                               const MotionLimits& limits) {
  start_ = state;
  const Vec3 v = state.twist.head<3>();
  const Vec3 w = state.twist.tail<3>();
  const double speed = v.norm();
  double scalar_v = 0.0;
  double scalar_a = 0.0;
  double ratio = 1.0;  // scalar limits scaling (angular stops)
  direction_.setZero();
  linear_rate_.setZero();
  angular_rate_.setZero();
  tool_rate_ = 0.0;
  if (speed > 1e-9) {
    direction_ = v / speed;
    scalar_v = speed;
    scalar_a = direction_.dot(state.acceleration.head<3>());
    linear_rate_ = direction_;
    angular_rate_ = w / speed;
    tool_rate_ = state.tool_axis_speed / speed;
  } else if (w.norm() > 1e-9) {
    scalar_v = w.norm();
    angular_rate_ = w / scalar_v;
    scalar_a = angular_rate_.dot(state.acceleration.tail<3>());
    tool_rate_ = state.tool_axis_speed / scalar_v;
    if (limits.linear_acceleration > 0.0 && limits.angular_acceleration > 0.0) {
      ratio = limits.angular_acceleration / limits.linear_acceleration;
    }
  } else if (std::abs(state.tool_axis_speed) > 1e-12) {
    scalar_v = std::abs(state.tool_axis_speed);
    tool_rate_ = state.tool_axis_speed > 0.0 ? 1.0 : -1.0;
  }
  if (settings.profile == StopProfileKind::kFixedWindow) {
    return fixed_window_stop(scalar_v, scalar_a, settings.window, profile_,
                             settings.jerk_limit * ratio, settings.deceleration_limit * ratio);
  }
  return time_optimal_stop(scalar_v, scalar_a, settings.jerk_limit * ratio,
                           settings.deceleration_limit * ratio, profile_);
}

void CartesianStop::sample(double t, TrajectorySample& out) const {
  const SCurveState s = profile_.sample(t);
  out = start_;
  out.pose.position = start_.pose.position + linear_rate_ * s.p;
  out.pose.rotation = rotation_exp(angular_rate_ * s.p) * start_.pose.rotation;
  out.twist.head<3>() = linear_rate_ * s.v;
  out.twist.tail<3>() = angular_rate_ * s.v;
  out.acceleration.head<3>() = linear_rate_ * s.a;
  out.acceleration.tail<3>() = angular_rate_ * s.a;
  out.jerk = linear_rate_ * s.j;
  out.tool_axis = start_.tool_axis + tool_rate_ * s.p;
  out.tool_axis_speed = tool_rate_ * s.v;
  out.path_speed = s.v;
}

}  // namespace cdpr
