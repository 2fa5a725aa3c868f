#include "cdpr/trajectory/teleop.hpp"

#include <algorithm>
#include <cmath>

#include "cdpr/trajectory/s_curve.hpp"

namespace cdpr {

const char* to_string(TeleopStatus status) {
  switch (status) {
    case TeleopStatus::kTracking: return "tracking";
    case TeleopStatus::kAtRest: return "at rest";
    case TeleopStatus::kDeadManReleased: return "dead-man released";
    case TeleopStatus::kStale: return "stale command";
    case TeleopStatus::kInvalidCommand: return "invalid command";
    case TeleopStatus::kClipped: return "clipped at the workspace boundary";
  }
  return "unknown";
}

TeleopOptions TeleopOptions::from_cell(const CellModel& cell, double speed_fraction) {
  TeleopOptions o;
  const MotionLimits& m = cell.motion;
  for (int k = 0; k < 3; ++k) {
    o.max_speed(k) = speed_fraction * m.linear_speed;
    o.max_acceleration(k) = m.linear_acceleration;
    o.max_jerk(k) = m.linear_jerk;
    o.max_speed(3 + k) = speed_fraction * m.angular_speed;
    o.max_acceleration(3 + k) = m.angular_acceleration > 0.0 ? m.angular_acceleration : 1.0;
    o.max_jerk(3 + k) = m.angular_jerk > 0.0 ? m.angular_jerk : 1.0;
  }
  return o;
}

void TeleopGenerator::reset(const Pose& pose) {
  pose_ = pose;
  for (Axis& a : axes_) a = Axis{};
}

bool TeleopGenerator::at_rest() const {
  for (const Axis& a : axes_) {
    if (a.v != 0.0 || a.a != 0.0) return false;
  }
  return true;
}

Vec6 TeleopGenerator::step(const Vec6& target, double dt, Axis (&axes)[6], Vec6& acc) const {
  Vec6 displacement = Vec6::Zero();
  for (int k = 0; k < 6; ++k) {
    Axis& ax = axes[k];
    const double am = options_.max_acceleration(k);
    const double jm = options_.max_jerk(k);
    const VelocityChange c = velocity_change(ax.v, std::clamp(ax.a, -am, am), target(k), am, jm);
    SCurveState s{0.0, ax.v, ax.a, 0.0};
    double remaining = dt;
    for (int p = 0; p < 3 && remaining > 0.0; ++p) {
      const double h = std::min(remaining, c.duration[p]);
      s = propagate(s, c.jerk[p], h);
      remaining -= h;
    }
    if (remaining > 0.0) {
      // Target reached within the cycle: hold the target velocity exactly.
      s.p += target(k) * remaining;
      s.v = target(k);
      s.a = 0.0;
    }
    if (std::abs(s.v - target(k)) <= 1e-12 && std::abs(s.a) <= 1e-9) {
      s.v = target(k);
      s.a = 0.0;
    }
    ax.v = s.v;
    ax.a = s.a;
    displacement(k) = s.p;
    acc(k) = s.a;
  }
  return displacement;
}

bool TeleopGenerator::feasible(const Pose& pose, const Axis (&axes)[6]) const {
  if (checker_ == nullptr) return true;
  WorkspaceQuery q;
  q.pose = pose;
  if (!checker_->check(q).feasible()) return false;
  // Where the state would come to rest if braked now.
  Vec6 stop = Vec6::Zero();
  for (int k = 0; k < 6; ++k) {
    const double am = options_.max_acceleration(k);
    const VelocityChange c =
        velocity_change(axes[k].v, std::clamp(axes[k].a, -am, am), 0.0, am, options_.max_jerk(k));
    stop(k) = integrate_velocity_change(c, 0.0, axes[k].v, std::clamp(axes[k].a, -am, am)).p;
  }
  q.pose = apply_increment(pose, stop);
  return checker_->check(q).feasible();
}

TeleopStatus TeleopGenerator::update(const TeleopInput& input, double dt, TeleopOutput& out) {
  TeleopStatus status = TeleopStatus::kTracking;
  Vec6 target = Vec6::Zero();
  if (!input.command.allFinite() || !std::isfinite(input.command_age)) {
    status = TeleopStatus::kInvalidCommand;
  } else if (!input.dead_man) {
    status = TeleopStatus::kDeadManReleased;
  } else if (input.command_age > options_.stale_timeout) {
    status = TeleopStatus::kStale;
  } else {
    for (int k = 0; k < 6; ++k) {
      target(k) = std::clamp(input.command(k), -1.0, 1.0) * options_.max_speed(k);
    }
  }
  Axis next[6];
  std::copy(std::begin(axes_), std::end(axes_), std::begin(next));
  Vec6 acc = Vec6::Zero();
  Vec6 d = step(target, dt > 0.0 ? dt : 0.0, next, acc);
  Pose candidate = apply_increment(pose_, d);
  if (!feasible(candidate, next)) {
    status = TeleopStatus::kClipped;
    std::copy(std::begin(axes_), std::end(axes_), std::begin(next));
    d = step(Vec6::Zero(), dt > 0.0 ? dt : 0.0, next, acc);
    candidate = apply_increment(pose_, d);
  }
  pose_ = candidate;
  std::copy(std::begin(next), std::end(next), std::begin(axes_));
  out.pose = pose_;
  for (int k = 0; k < 6; ++k) out.twist(k) = axes_[k].v;
  out.acceleration = acc;
  if (status == TeleopStatus::kTracking && target.isZero() && at_rest()) status = TeleopStatus::kAtRest;
  return status;
}

}  // namespace cdpr
