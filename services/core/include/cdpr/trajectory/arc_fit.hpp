#pragma once
// Arc fitting of chord polylines. CAM systems write curves as long runs of short G1 lines; blended
// corner by corner (G64 P) such a run concentrates its curvature in the blends (the curvature
// rises and falls within every chord), so the normal jerk v^3 dkappa/ds caps the speed far below
// the feed (a 200 mm radius circle of 2 mm chords: about 0.02 m/s at 1 m/s^3). A run of lines that
// lies within its blend tolerance of one circular arc is replaced by that arc, whose curvature is
// constant: the run is then limited by v^2 kappa only and reaches the feed.
//
// A run is fitted when its consecutive line steps (no dwell or event between them) carry the same
// limits and blend tolerance P > 0 and no prescribed duration, change neither orientation nor tool
// axis, and every vertex lies within P of the circle through the run's first, middle and last
// vertices, with the chords' sagitta included, turning monotonically by at most max_sweep. The arc
// runs from the first vertex to the last (both exactly on it) and carries the first step's line.

#include <span>
#include <vector>

#include "cdpr/trajectory/motion_planner.hpp"

namespace cdpr {

struct ArcFitOptions {
  int min_segments = 4;        // shorter runs stay lines (a single rounded corner stays a blend)
  int max_segments = 512;      // longest run fitted by one arc (bounds the O(n^2) search)
  double max_sweep = 4.71238898038469;  // [rad] 3/2 pi: a full circle becomes two arcs or more
  double min_sweep = 1e-3;     // [rad] flatter runs stay lines (they blend at the feed already)
  double tolerance_share = 1.0;  // share of the blend tolerance P the arc may deviate by
};

// Writes `steps` to `merged` with the fitted runs replaced by one arc step each; origin[k] is the
// index in `steps` of merged step k (its first step for a fitted run). Configuration code.
void fit_arcs(std::span<const PlanStep> steps, std::vector<PlanStep>& merged, std::vector<int>& origin,
              const ArcFitOptions& options = {});

}  // namespace cdpr
