#pragma once
// A small dense two-phase simplex for linear programs in standard form
//   minimise c^T x  subject to  A x = b,  x >= 0,
// with Bland's rule (smallest-index entering and leaving variables), so it terminates in a finite
// number of pivots even on degenerate problems. Fixed capacity, allocation-free: used for exact
// feasibility decisions (broken-cable workspace, general m) and for infeasibility certificates.

#include <array>

namespace cdpr {

inline constexpr int kLpMaxRows = 16;
inline constexpr int kLpMaxColumns = 40;

enum class [[nodiscard]] LpStatus {
  kOptimal,
  kInfeasible,       // phase 1 ended with a positive sum of artificials
  kUnbounded,        // the objective decreases without bound
  kIterationLimit,   // safety net; not expected with Bland's rule
  kTooLarge,         // rows > kLpMaxRows or columns > kLpMaxColumns
};

struct StandardFormLp {
  int rows = 0;     // number of equality constraints
  int columns = 0;  // number of variables
  std::array<std::array<double, kLpMaxColumns>, kLpMaxRows> A{};  // A[r][j]
  std::array<double, kLpMaxRows> b{};
  std::array<double, kLpMaxColumns> c{};
};

struct LpSolution {
  std::array<double, kLpMaxColumns> x{};  // optimal (or phase-1 final) point
  double objective = 0.0;                 // c^T x at the optimum
  double infeasibility = 0.0;             // phase-1 optimum: sum of artificials (0 when feasible)
  int pivots = 0;
};

// Solves `lp`. `tolerance` is the pivot / reduced-cost tolerance and, times (1 + max |b|), the
// phase-1 feasibility tolerance; scale the problem so that its entries are of order one.
[[nodiscard]] LpStatus solve_standard_lp(const StandardFormLp& lp, LpSolution& solution,
                                         double tolerance = 1e-10);

[[nodiscard]] const char* to_string(LpStatus status);

}  // namespace cdpr
