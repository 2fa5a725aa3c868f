#include "cdpr/tda/simplex_lp.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

namespace {

constexpr int kMaxTableauColumns = kLpMaxColumns + kLpMaxRows + 1;  // variables, artificials, rhs

struct Tableau {
  // rows 0..m-1: constraints; row m: reduced costs (rhs entry = -objective).
  std::array<std::array<double, kMaxTableauColumns>, kLpMaxRows + 1> T{};
  std::array<int, kLpMaxRows> basis{};
  int m = 0;
  int n = 0;        // original variables
  int rhs = 0;      // rhs column index = n + m

  void pivot(int row, int col) {
    const double p = T[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)];
    auto& pr = T[static_cast<std::size_t>(row)];
    for (int j = 0; j <= rhs; ++j) pr[static_cast<std::size_t>(j)] /= p;
    for (int r = 0; r <= m; ++r) {
      if (r == row) continue;
      auto& tr = T[static_cast<std::size_t>(r)];
      const double f = tr[static_cast<std::size_t>(col)];
      if (f == 0.0) continue;
      for (int j = 0; j <= rhs; ++j) tr[static_cast<std::size_t>(j)] -= f * pr[static_cast<std::size_t>(j)];
      tr[static_cast<std::size_t>(col)] = 0.0;
    }
    basis[static_cast<std::size_t>(row)] = col;
  }

  // Bland's rule iterations over the columns [0, last_column). Returns kOptimal or kUnbounded.
  LpStatus iterate(int last_column, double tol, int& pivots, int max_pivots) {
    while (pivots < max_pivots) {
      int enter = -1;
      const auto& cost = T[static_cast<std::size_t>(m)];
      for (int j = 0; j < last_column; ++j) {
        if (cost[static_cast<std::size_t>(j)] < -tol) {
          enter = j;
          break;
        }
      }
      if (enter < 0) return LpStatus::kOptimal;
      int leave = -1;
      double best = 0.0;
      for (int r = 0; r < m; ++r) {
        const double a = T[static_cast<std::size_t>(r)][static_cast<std::size_t>(enter)];
        if (a > tol) {
          const double ratio = T[static_cast<std::size_t>(r)][static_cast<std::size_t>(rhs)] / a;
          if (leave < 0 || ratio < best - tol) {
            leave = r;
            best = ratio;
          } else if (ratio <= best + tol &&
                     basis[static_cast<std::size_t>(r)] < basis[static_cast<std::size_t>(leave)]) {
            leave = r;  // Bland: among (near-)ties the smallest basic index leaves
            best = std::min(best, ratio);
          }
        }
      }
      if (leave < 0) return LpStatus::kUnbounded;
      pivot(leave, enter);
      ++pivots;
    }
    return LpStatus::kIterationLimit;
  }
};

}  // namespace

LpStatus solve_standard_lp(const StandardFormLp& lp, LpSolution& solution, double tolerance) {
  solution = LpSolution{};
  if (lp.rows > kLpMaxRows || lp.columns > kLpMaxColumns || lp.rows < 0 || lp.columns < 0) {
    return LpStatus::kTooLarge;
  }
  Tableau tab;
  tab.m = lp.rows;
  tab.n = lp.columns;
  tab.rhs = tab.n + tab.m;
  const auto u = [](int i) { return static_cast<std::size_t>(i); };
  double b_scale = 0.0;
  for (int r = 0; r < tab.m; ++r) {
    const double sign = lp.b[u(r)] < 0.0 ? -1.0 : 1.0;
    auto& row = tab.T[u(r)];
    for (int j = 0; j < tab.n; ++j) row[u(j)] = sign * lp.A[u(r)][u(j)];
    row[u(tab.n + r)] = 1.0;
    row[u(tab.rhs)] = sign * lp.b[u(r)];
    b_scale = std::max(b_scale, std::abs(lp.b[u(r)]));
    tab.basis[u(r)] = tab.n + r;
  }
  // Phase 1: minimise the sum of the artificials.
  auto& cost = tab.T[u(tab.m)];
  for (int j = 0; j <= tab.rhs; ++j) {
    double s = 0.0;
    if (j < tab.n || j == tab.rhs) {
      for (int r = 0; r < tab.m; ++r) s -= tab.T[u(r)][u(j)];
    }
    cost[u(j)] = s;
  }
  const int max_pivots = 50 * (tab.m + tab.n + 1);
  LpStatus status = tab.iterate(tab.n + tab.m, tolerance, solution.pivots, max_pivots);
  if (status == LpStatus::kIterationLimit) return status;
  solution.infeasibility = -cost[u(tab.rhs)];
  if (solution.infeasibility > tolerance * (1.0 + b_scale) * 10.0) {
    for (int r = 0; r < tab.m; ++r) {
      const int k = tab.basis[u(r)];
      if (k < tab.n) solution.x[u(k)] = tab.T[u(r)][u(tab.rhs)];
    }
    return LpStatus::kInfeasible;
  }
  // Drive the artificials out of the basis where possible (others mark redundant rows).
  for (int r = 0; r < tab.m; ++r) {
    if (tab.basis[u(r)] < tab.n) continue;
    int col = -1;
    double best = tolerance;
    for (int j = 0; j < tab.n; ++j) {
      const double a = std::abs(tab.T[u(r)][u(j)]);
      if (a > best) {
        best = a;
        col = j;
      }
    }
    if (col >= 0) tab.pivot(r, col);
  }
  // Phase 2: reduced costs of the real objective; artificial columns never enter again.
  for (int j = 0; j <= tab.rhs; ++j) {
    double s = (j < tab.n) ? lp.c[u(j)] : 0.0;
    for (int r = 0; r < tab.m; ++r) {
      const int k = tab.basis[u(r)];
      if (k < tab.n) s -= lp.c[u(k)] * tab.T[u(r)][u(j)];
    }
    cost[u(j)] = s;
  }
  status = tab.iterate(tab.n, tolerance, solution.pivots, max_pivots);
  for (int r = 0; r < tab.m; ++r) {
    const int k = tab.basis[u(r)];
    if (k < tab.n) solution.x[u(k)] = std::max(0.0, tab.T[u(r)][u(tab.rhs)]);
  }
  double objective = 0.0;
  for (int j = 0; j < tab.n; ++j) objective += lp.c[u(j)] * solution.x[u(j)];
  solution.objective = objective;
  return status;
}

const char* to_string(LpStatus status) {
  switch (status) {
    case LpStatus::kOptimal: return "optimal";
    case LpStatus::kInfeasible: return "infeasible";
    case LpStatus::kUnbounded: return "unbounded";
    case LpStatus::kIterationLimit: return "iteration limit";
    case LpStatus::kTooLarge: return "too large";
  }
  return "unknown";
}

}  // namespace cdpr
