#include "cdpr/trajectory/look_ahead.hpp"

#include <algorithm>

#include "cdpr/trajectory/s_curve.hpp"

namespace cdpr {

void plan_junction_velocities(std::span<const LookAheadPiece> pieces, std::vector<double>& junction,
                              double v_start, double v_end) {
  const std::size_t n = pieces.size();
  junction.assign(n + 1, 0.0);
  if (n == 0) {
    return;
  }
  junction[0] = std::min(v_start, pieces[0].v_cap);
  for (std::size_t k = 1; k < n; ++k) {
    junction[k] = std::min(pieces[k - 1].v_cap, pieces[k].v_cap);
  }
  junction[n] = std::min(v_end, pieces[n - 1].v_cap);
  // Forward: what each piece can reach from its entry velocity.
  for (std::size_t k = 0; k < n; ++k) {
    const LookAheadPiece& p = pieces[k];
    junction[k + 1] =
        std::min(junction[k + 1], reachable_velocity(junction[k], p.length, p.v_cap, p.a_max,
                                                     p.j_max));
  }
  // Backward: what each piece can brake from, down to its exit velocity.
  for (std::size_t k = n; k-- > 0;) {
    const LookAheadPiece& p = pieces[k];
    junction[k] = std::min(junction[k], reachable_velocity(junction[k + 1], p.length, p.v_cap,
                                                           p.a_max, p.j_max));
  }
}

}  // namespace cdpr
