#pragma once
// Corner blending within a tolerance (G64 P) with continuous velocity, acceleration and jerk.
//
// Method ("overlap in the path parameter", no clothoid, no extra curve type): around the corner C
// between segment 1 (length L1, ending at C) and segment 2 (starting at C), over sigma in [-d, d]
// (sigma = path parameter relative to the corner), the blended path is
//     p(sigma) = p1(L1 + sigma - rho(sigma)) + p2(rho(sigma)) - C,
// where rho is a smooth ramp: rho = 0 for sigma <= -d, rho = sigma for sigma >= d, with
//     rho'' = 15/(16 d) (1 - (sigma/d)^2)^2   (a biweight bump of unit integral).
// Segment 1 is thus traversed until its end while segment 2 is progressively started: p is C^3 in
// sigma, so position, velocity, acceleration and jerk stay continuous at any s(t) that is C^2.
// For two lines p' = (1 - rho') u1 + rho' u2 is a convex combination of the unit directions, so
// the Cartesian speed never exceeds ds/dt, and the deviation from the programmed corner is largest
// at sigma = 0: |u2 - u1| rho(0) = |u2 - u1| 5 d / 32. The half-length d is chosen as
//     d = min(L1 / 2, L2 / 2, 32 tol / (5 |p2'(0) - p1'(L1)|)),
// then halved until the sampled deviation from the unblended path is within tol (arcs).
// Orientation: R = exp([omega2 rho]x) R1(L1 + sigma - rho) (the same overlap on the geodesics);
// tool axis: w = w1(L1 + sigma - rho) + w2(rho) - w_C.
// A reversal (u2 = -u1) is handled without special case: the speed along the blend goes through
// zero at sigma = 0 and the curvature-based speed cap of the look-ahead makes it a smooth stop.

#include "cdpr/trajectory/path_segment.hpp"

namespace cdpr {

// The ramp rho(sigma) and its derivatives for half-length d.
struct BlendRamp {
  double rho = 0.0;    // [m]
  double drho = 0.0;   // [-]
  double ddrho = 0.0;  // [1/m]
  double dddrho = 0.0; // [1/m^2]
};
[[nodiscard]] BlendRamp blend_ramp(double sigma, double half_length);

// Evaluates the blend of `first` (ending at the corner) and `second` at sigma in [-d, d].
void evaluate_blend(const PathSegment& first, const PathSegment& second, double half_length,
                    double sigma, PathPoint& out);

// The half-length d [m] of the blend within `tolerance` [m] (0 if the corner cannot be blended:
// tolerance <= 0 or a segment of zero length).
[[nodiscard]] double blend_half_length(const PathSegment& first, const PathSegment& second,
                                       double tolerance);

}  // namespace cdpr
