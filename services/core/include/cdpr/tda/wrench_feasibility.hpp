#pragma once
// Exact feasibility of W t = w, t_min <= t <= t_max for any subset of the cables (the others are
// slack or broken: zero tension). For path and workspace checks; allocation-free.
//
// With m active cables and rank(W_active) = 6 the solutions form t_p + N lambda with
// r = m - 6 free parameters; the decision is exact in every case:
//   r = 0 (6 cables):  the unique solution is inside the bounds or not;
//   r = 1 (7 cables, e.g. one broken): an intersection of m intervals on the line t_p + n s;
//   r = 2 (8 cables):  the feasible polygon is non-empty (feasible_polygon.hpp, no centroid);
//   otherwise (rank-deficient W): a phase-1 simplex on the tensions (simplex_lp.hpp).
// If rank(W_active) < 6 and w is not in the range of W_active, the wrench is infeasible.

#include <cstdint>

#include "cdpr/model/types.hpp"

namespace cdpr {

inline constexpr std::uint32_t kAllCables = (1u << kCableCount) - 1u;

enum class [[nodiscard]] FeasibilityStatus {
  kFeasible,
  kInfeasible,
  kInvalidInput,  // t_min > t_max for an active cable, non-finite input, or no active cable
};

enum class FeasibilityMethod { kDirect, kInterval, kPolygon, kSimplex };

struct FeasibilityResult {
  std::uint32_t blocking_cables = 0;  // bit i-1: cable i takes part in the infeasibility
  int active_cables = 0;              // m
  int rank = 0;                       // rank of W_active
  FeasibilityMethod method = FeasibilityMethod::kDirect;
  // [N] size of the feasible set along the free directions: r = 1 the interval length (negative:
  // minus the gap between the intervals when infeasible); r = 2 sqrt(polygon area); otherwise 0.
  double margin = 0.0;
};

// Decides feasibility for the cables set in `active_cables` (bit i-1 = cable i; default all).
[[nodiscard]] FeasibilityStatus check_wrench_feasibility(
    const WrenchMatrix& W, const Wrench& w, const CableVector& t_min, const CableVector& t_max,
    FeasibilityResult& result, std::uint32_t active_cables = kAllCables);

// The same decision by the phase-1 simplex on the tensions only (no null space): an independent
// exact method, used to cross-check the others and for any redundancy.
[[nodiscard]] FeasibilityStatus check_wrench_feasibility_lp(
    const WrenchMatrix& W, const Wrench& w, const CableVector& t_min, const CableVector& t_max,
    std::uint32_t active_cables = kAllCables);

// A mask with cable `cable` (1-based) removed from `mask`.
[[nodiscard]] constexpr std::uint32_t without_cable(int cable, std::uint32_t mask = kAllCables) {
  return (cable >= 1 && cable <= kCableCount) ? (mask & ~(1u << (cable - 1))) : mask;
}

}  // namespace cdpr
