#pragma once
// Joystick teleoperation (docs/design/control.md "Teleoperation"): a normalized twist in [-1, 1] per axis (F_b: vx vy vz wx wy
// wz) scaled to the configured speeds and tracked by an online jerk-limited velocity generator,
// one per axis: every cycle the time-optimal velocity change (v, a) -> (v*, 0) under (a_max,
// j_max) is recomputed (s_curve.hpp velocity_change) and followed for dt, so the tracking is
// chatter-free and exact. Dead-man released, a stale command (older than stale_timeout) or a
// non-finite command: v* = 0 (decelerate to rest).
// Workspace clipping: the new state is accepted only if it and the point where it would come to
// rest if braked at once (per-axis time-optimal stop) are feasible for the checker; otherwise
// every axis brakes from the previous state, whose stopping point was feasible (invariant), so
// the platform stops inside the workspace. Moving away from the boundary stays possible.
// update() is allocation-free (fixed-size state; the checker must be allocation-free too).

#include "cdpr/model/cell_model.hpp"
#include "cdpr/trajectory/workspace_checker.hpp"

namespace cdpr {

struct TeleopOptions {
  Vec6 max_speed = Vec6::Zero();         // [m/s, rad/s] speed at a full deflection
  Vec6 max_acceleration = Vec6::Zero();  // [m/s^2, rad/s^2]
  Vec6 max_jerk = Vec6::Zero();          // [m/s^3, rad/s^3]
  double stale_timeout = 0.2;            // [s] commands older than this are ignored
  // From the cell's motion limits: speed = speed_fraction * limit, acceleration and jerk = limits.
  [[nodiscard]] static TeleopOptions from_cell(const CellModel& cell, double speed_fraction = 0.25);
};

struct TeleopInput {
  Vec6 command = Vec6::Zero();  // [-] normalized twist, each axis in [-1, 1] (clamped)
  bool dead_man = false;        // must be held for any motion
  double command_age = 0.0;     // [s] time since the command was received
};

enum class [[nodiscard]] TeleopStatus {
  kTracking,         // following the command
  kAtRest,           // commanded zero and at rest
  kDeadManReleased,  // decelerating (or at rest) because the dead-man is released
  kStale,            // decelerating: the command is older than stale_timeout
  kInvalidCommand,   // decelerating: non-finite command
  kClipped,          // braking at the feasible-workspace boundary
};
[[nodiscard]] const char* to_string(TeleopStatus status);

struct TeleopOutput {
  Pose pose;
  Twist twist = Twist::Zero();         // [m/s, rad/s] F_b
  Twist acceleration = Twist::Zero();  // [m/s^2, rad/s^2]
};

class TeleopGenerator {
 public:
  TeleopGenerator(const TeleopOptions& options, const WorkspaceChecker* checker)
      : options_(options), checker_(checker) {}
  // Starts at rest at `pose`.
  void reset(const Pose& pose);
  // Advances one cycle of dt [s].
  TeleopStatus update(const TeleopInput& input, double dt, TeleopOutput& out);
  [[nodiscard]] bool at_rest() const;
  [[nodiscard]] const Pose& pose() const { return pose_; }

 private:
  struct Axis {
    double v = 0.0;
    double a = 0.0;
  };
  // Advances the 6 axes towards `target` for dt; returns the displacement [m, rad].
  Vec6 step(const Vec6& target, double dt, Axis (&axes)[6], Vec6& acc) const;
  [[nodiscard]] bool feasible(const Pose& pose, const Axis (&axes)[6]) const;

  TeleopOptions options_;
  const WorkspaceChecker* checker_;
  Pose pose_;
  Axis axes_[6];
};

}  // namespace cdpr
