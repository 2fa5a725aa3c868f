#pragma once
// From a list of canonical steps (motions along path segments, dwells, I/O events) to a
// Trajectory: corner blending (corner_blend.hpp), per-element limits, look-ahead
// (look_ahead.hpp) and one s-curve per piece (s_curve.hpp).
//
// Corners: a corner is an exact stop when the first segment's blend tolerance is <= 0 (G61), when
// a dwell, an immediate output (M64/M65, M7/M8/M9), a pause or a prescribed-duration segment
// meets it; otherwise it is blended within the tolerance (G64 P).
// Limits per element: lines keep the step's (feed, a, j). Curved elements (arcs, blends) with
// |d2p/ds2| = kappa, |d3p/ds3| = kappa' are capped so that the Cartesian acceleration and jerk
// stay within the limits: kappa v^2 <= a/2, kappa' v^3 <= j/4, path acceleration <= a/2 and
// <= j/(12 kappa v), path jerk <= j/2 (triangle inequality on a = p'' v^2 + p' s'' and
// j = p''' v^3 + 3 p'' v s'' + p' s'''); elements whose curvature terms stay below 1e-3 of the
// limits at the cap are treated as straight (the bound is then exceeded by at most 0.1 %).
// Pieces: consecutive elements with the same speed cap are one piece (one s-curve) with the
// smallest acceleration and jerk of its elements; pieces meet with zero path acceleration.
// Consequence of the jerk bound: on polylines approximating curves with short chords, or at
// sharp corners with a small tolerance, the blends' curvature rate kappa' caps the speed (with
// ROMP's 1 m/s^3 a 90 deg corner within 1 mm is passed at ~1 cm/s); collinear and nearly
// collinear runs of short segments are one piece and reach the feed.
// Events: synchronized outputs (M62/M63) fire when the path reaches the start of the next motion
// (inside a blend: its midpoint); immediate ones at the exact stop where they are written.

#include <optional>
#include <span>
#include <vector>

#include "cdpr/trajectory/trajectory.hpp"

namespace cdpr {

struct PathLimits {
  double speed = 0.0;         // [m/s] path-parameter speed (the feed, <= the machine limit)
  double acceleration = 0.0;  // [m/s^2]
  double jerk = 0.0;          // [m/s^3]
};

enum class StepKind : std::uint8_t { kMotion, kDwell, kEvent };

struct PlanStep {
  StepKind kind = StepKind::kMotion;
  int line = 0;                      // program line
  // kMotion
  PathSegment segment;
  PathLimits limits;
  double blend_tolerance = 0.0;      // [m] corner towards the next motion; <= 0: exact stop
  std::optional<double> duration;    // [s] prescribed duration (exact stop at both ends)
  std::vector<LineMark> line_marks;  // arc fitted from chords: where each chord's line begins
  // kDwell
  double dwell = 0.0;                // [s]
  // kEvent
  EventKind event = EventKind::kProgramEnd;
  int index = -1;                    // magnet index or -1
  int output = -1;                   // digital output or -1
  bool synchronized = false;         // true: at the start of the next motion (M62/M63)
};

enum class [[nodiscard]] PlanStatus {
  kOk,
  kInvalidLimits,      // a motion step with limits <= 0 or non-finite
  kDurationTooShort,   // a prescribed duration below the minimum (failing_step says which)
  kProfileFailed,      // an s-curve could not be built (internal; should not happen)
};
[[nodiscard]] const char* to_string(PlanStatus status);

struct PlanReport {
  PlanStatus status = PlanStatus::kOk;
  int failing_step = -1;  // index into the steps
};

// Plans `steps` from the start pose/tool/io into `out` (cleared first).
[[nodiscard]] PlanReport plan_motion(std::span<const PlanStep> steps, const Pose& start_pose,
                                     double start_tool, const IoState& start_io, Trajectory& out);

}  // namespace cdpr
