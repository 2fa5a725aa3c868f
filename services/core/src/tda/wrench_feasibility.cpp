#include "cdpr/tda/wrench_feasibility.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "cdpr/tda/feasible_polygon.hpp"
#include "cdpr/tda/simplex_lp.hpp"

namespace cdpr {

namespace {

using ActiveW = Eigen::Matrix<double, kDof, Eigen::Dynamic, 0, kDof, kCableCount>;
using ActiveWt = Eigen::Matrix<double, Eigen::Dynamic, kDof, 0, kCableCount, kDof>;
using ActiveVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kCableCount, 1>;

bool valid_input(const WrenchMatrix& W, const Wrench& w, const CableVector& t_min,
                 const CableVector& t_max, std::uint32_t mask) {
  if ((mask & kAllCables) == 0) return false;
  if (!W.allFinite() || !w.allFinite()) return false;
  for (int i = 0; i < kCableCount; ++i) {
    if ((mask & (1u << i)) == 0) continue;
    if (!std::isfinite(t_min(i)) || !std::isfinite(t_max(i)) || t_min(i) > t_max(i)) return false;
  }
  return true;
}

}  // namespace

FeasibilityStatus check_wrench_feasibility(const WrenchMatrix& W, const Wrench& w,
                                           const CableVector& t_min, const CableVector& t_max,
                                           FeasibilityResult& result,
                                           std::uint32_t active_cables) {
  result = FeasibilityResult{};
  const std::uint32_t mask = active_cables & kAllCables;
  if (!valid_input(W, w, t_min, t_max, mask)) return FeasibilityStatus::kInvalidInput;
  const int m = std::popcount(mask);
  result.active_cables = m;
  std::array<int, kCableCount> index{};  // active column -> cable
  ActiveW Wa(kDof, m);
  ActiveVec lo(m), hi(m);
  double scale = 1.0;
  for (int i = 0, k = 0; i < kCableCount; ++i) {
    if ((mask & (1u << i)) == 0) continue;
    index[static_cast<std::size_t>(k)] = i;
    Wa.col(k) = W.col(i);
    lo(k) = t_min(i);
    hi(k) = t_max(i);
    scale = std::max({scale, std::abs(t_min(i)), std::abs(t_max(i))});
    ++k;
  }
  const ActiveWt Wt = Wa.transpose();
  const Eigen::ColPivHouseholderQR<ActiveWt> qr(Wt);
  const int cols = std::min(m, kDof);
  const double r_max = cols > 0 ? std::abs(qr.matrixQR()(0, 0)) : 0.0;
  int rank = 0;
  for (int k = 0; k < cols; ++k) {
    if (std::abs(qr.matrixQR()(k, k)) > 1e-9 * r_max && r_max > 0.0) rank = k + 1;
  }
  result.rank = rank;
  // Min-norm particular solution t = Q1 z, R^T z = P^T w (first `rank` rows).
  const Wrench pw = qr.colsPermutation().transpose() * w;
  Vec6 z = Vec6::Zero();
  for (int k = 0; k < rank; ++k) {
    double s = pw(k);
    for (int j = 0; j < k; ++j) s -= qr.matrixQR()(j, k) * z(j);
    z(k) = s / qr.matrixQR()(k, k);
  }
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kCableCount, kCableCount> Q =
      qr.householderQ();
  const ActiveVec tp = Q.leftCols(rank) * z.head(rank);
  const double residual = (Wa * tp - w).norm();
  const double tol = 1e-9 * scale;
  if (residual > 1e-9 * (1.0 + w.norm()) + 1e-12 * scale * m) {
    // w is outside the range of W_active (only possible when rank < 6).
    result.method = FeasibilityMethod::kDirect;
    result.blocking_cables = mask;
    return FeasibilityStatus::kInfeasible;
  }
  const int r = m - rank;
  if (r == 0) {
    result.method = FeasibilityMethod::kDirect;
    for (int k = 0; k < m; ++k) {
      if (tp(k) < lo(k) - tol || tp(k) > hi(k) + tol) {
        result.blocking_cables |= (1u << index[static_cast<std::size_t>(k)]);
      }
    }
    return result.blocking_cables == 0 ? FeasibilityStatus::kFeasible
                                       : FeasibilityStatus::kInfeasible;
  }
  if (r == 1) {
    result.method = FeasibilityMethod::kInterval;
    const ActiveVec n = Q.col(rank);
    double s_lo = -std::numeric_limits<double>::infinity();
    double s_hi = std::numeric_limits<double>::infinity();
    int k_lo = -1;
    int k_hi = -1;
    for (int k = 0; k < m; ++k) {
      const double nk = n(k);
      if (std::abs(nk) < 1e-12) {
        if (tp(k) < lo(k) - tol || tp(k) > hi(k) + tol) {
          result.blocking_cables |= (1u << index[static_cast<std::size_t>(k)]);
        }
        continue;
      }
      double a = (lo(k) - tp(k)) / nk;
      double b = (hi(k) - tp(k)) / nk;
      if (a > b) std::swap(a, b);
      if (a > s_lo) {
        s_lo = a;
        k_lo = k;
      }
      if (b < s_hi) {
        s_hi = b;
        k_hi = k;
      }
    }
    result.margin = s_hi - s_lo;
    if (result.blocking_cables != 0) return FeasibilityStatus::kInfeasible;
    if (s_lo > s_hi + tol) {
      if (k_lo >= 0) result.blocking_cables |= (1u << index[static_cast<std::size_t>(k_lo)]);
      if (k_hi >= 0) result.blocking_cables |= (1u << index[static_cast<std::size_t>(k_hi)]);
      return FeasibilityStatus::kInfeasible;
    }
    return FeasibilityStatus::kFeasible;
  }
  if (r == 2) {
    result.method = FeasibilityMethod::kPolygon;
    // Embed into 8-vectors; inactive cables get zero rows and harmless bounds.
    CableVector tp8 = CableVector::Zero();
    CableVector lo8 = CableVector::Constant(-1.0);
    CableVector hi8 = CableVector::Constant(1.0);
    NullSpaceBasis N8 = NullSpaceBasis::Zero();
    for (int k = 0; k < m; ++k) {
      const int i = index[static_cast<std::size_t>(k)];
      tp8(i) = tp(k);
      lo8(i) = lo(k);
      hi8(i) = hi(k);
      N8(i, 0) = Q(k, rank);
      N8(i, 1) = Q(k, rank + 1);
    }
    FeasiblePolygon polygon;
    compute_feasible_polygon(tp8, N8, lo8, hi8, polygon, true);
    if (polygon.empty()) {
      result.blocking_cables = blocking_cables(tp8, N8, lo8, hi8) & mask;
      return FeasibilityStatus::kInfeasible;
    }
    result.margin = std::sqrt(polygon.area);
    return FeasibilityStatus::kFeasible;
  }
  result.method = FeasibilityMethod::kSimplex;
  const FeasibilityStatus s = check_wrench_feasibility_lp(W, w, t_min, t_max, mask);
  if (s == FeasibilityStatus::kInfeasible) result.blocking_cables = mask;
  return s;
}

FeasibilityStatus check_wrench_feasibility_lp(const WrenchMatrix& W, const Wrench& w,
                                              const CableVector& t_min, const CableVector& t_max,
                                              std::uint32_t active_cables) {
  const std::uint32_t mask = active_cables & kAllCables;
  if (!valid_input(W, w, t_min, t_max, mask)) return FeasibilityStatus::kInvalidInput;
  // y = (t - t_min) / s in [0, (t_max - t_min) / s]:
  //   W_a y = (w - W_a t_min) / s   (6 rows),   y_k + z_k = (t_max - t_min)_k / s   (m rows).
  double s = 1.0;
  for (int i = 0; i < kCableCount; ++i) {
    if ((mask & (1u << i)) != 0) s = std::max(s, std::abs(t_max(i)));
  }
  StandardFormLp lp;
  const int m = std::popcount(mask);
  lp.rows = kDof + m;
  lp.columns = 2 * m;
  Wrench rhs = w;
  int k = 0;
  for (int i = 0; i < kCableCount; ++i) {
    if ((mask & (1u << i)) == 0) continue;
    rhs -= W.col(i) * t_min(i);
    for (int r = 0; r < kDof; ++r) lp.A[static_cast<std::size_t>(r)][static_cast<std::size_t>(k)] = W(r, i);
    const auto row = static_cast<std::size_t>(kDof + k);
    lp.A[row][static_cast<std::size_t>(k)] = 1.0;
    lp.A[row][static_cast<std::size_t>(m + k)] = 1.0;
    lp.b[row] = (t_max(i) - t_min(i)) / s;
    ++k;
  }
  for (int r = 0; r < kDof; ++r) lp.b[static_cast<std::size_t>(r)] = rhs(r) / s;
  LpSolution solution;
  const LpStatus status = solve_standard_lp(lp, solution, 1e-11);
  if (status == LpStatus::kOptimal) return FeasibilityStatus::kFeasible;
  return FeasibilityStatus::kInfeasible;
}

}  // namespace cdpr
