#pragma once
// Look-ahead over a block of path pieces (between exact stops): the velocity at every junction
// so that the feed is reached on long runs of short pieces without violating v, a, j.
//
// A piece is a stretch of path with constant limits (cap, a, j); consecutive pieces meet with zero
// path acceleration, so each piece is one s-curve (s_curve.hpp) from v_in to v_out. The junction
// velocities are the largest ones such that every piece can change from v_in to v_out within its
// length (the jerk-limited distance velocity_change_distance): a forward pass
// v_out <= reachable_velocity(v_in, L), then a backward pass v_in <= reachable_velocity(v_out, L),
// with v = 0 at both ends of the block and v <= min(cap_k, cap_k+1) at the junctions.
// The passes are O(n); the s-curve of each piece then has a cruise velocity in
// [max(v_in, v_out), cap].

#include <span>
#include <vector>

namespace cdpr {

struct LookAheadPiece {
  double length = 0.0;  // [m] path-parameter length, > 0
  double v_cap = 0.0;   // [m/s] speed limit along the piece
  double a_max = 0.0;   // [m/s^2] path acceleration limit
  double j_max = 0.0;   // [m/s^3] path jerk limit
};

// Fills `junction` (size pieces.size() + 1) with the junction velocities [m/s]; junction[0] = start
// velocity (`v_start`, 0 for a block from rest), junction[n] = `v_end`.
void plan_junction_velocities(std::span<const LookAheadPiece> pieces, std::vector<double>& junction,
                              double v_start = 0.0, double v_end = 0.0);

}  // namespace cdpr
