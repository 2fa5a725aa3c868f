#include "cdpr/tda/wrench_decomposition.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace cdpr {

Mat2 nearest_orthogonal(const Mat2& M) {
  // Rotation [c -s; s c] maximises c (a + d) + s (c - b); reflection [c s; s -c] maximises
  // c (a - d) + s (b + c). Keep the one with the larger trace.
  const double a = M(0, 0), b = M(0, 1), c = M(1, 0), d = M(1, 1);
  const double rot_x = a + d, rot_y = c - b;
  const double ref_x = a - d, ref_y = b + c;
  const double rot = std::hypot(rot_x, rot_y);
  const double ref = std::hypot(ref_x, ref_y);
  Mat2 O;
  if (rot >= ref) {
    const double th = std::atan2(rot_y, rot_x);
    O << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
  } else {
    const double th = std::atan2(ref_y, ref_x);
    O << std::cos(th), std::sin(th), std::sin(th), -std::cos(th);
  }
  return O;
}

DecompositionStatus NullSpaceTracker::decompose(const WrenchMatrix& W, const Wrench& w,
                                                WrenchDecomposition& out) {
  using Wt = Eigen::Matrix<double, kCableCount, kDof>;
  const Eigen::ColPivHouseholderQR<Wt> qr(W.transpose());
  const Eigen::Matrix<double, kCableCount, kCableCount> Q = qr.householderQ();
  out.R = qr.matrixQR().topRows<kDof>().triangularView<Eigen::Upper>();
  const double r_max = std::abs(out.R(0, 0));
  int rank = 0;
  double r_min = r_max;
  for (int k = 0; k < kDof; ++k) {
    const double r = std::abs(out.R(k, k));
    r_min = std::min(r_min, r);
    if (r > kRankThreshold * r_max && r_max > 0.0) rank = k + 1;
  }
  out.rank_ratio = r_max > 0.0 ? r_min / r_max : 0.0;
  // range_ = Q1 R^-T P^T (rank-truncated), so that t_p = range_ w.
  Mat6 r_inv_t = Mat6::Zero();  // R^-T restricted to the first `rank` rows/cols
  for (int col = 0; col < rank; ++col) {
    // Solve R^T z = e_col by forward substitution (R^T lower triangular).
    for (int k = 0; k < rank; ++k) {
      double s = (k == col) ? 1.0 : 0.0;
      for (int j = 0; j < k; ++j) s -= out.R(j, k) * r_inv_t(j, col);
      r_inv_t(k, col) = s / out.R(k, k);
    }
  }
  r_inv_t_ = r_inv_t;
  range_.noalias() = Q.leftCols<kDof>() * r_inv_t * qr.colsPermutation().transpose();
  out.particular.noalias() = range_ * w;
  out.residual = (W * out.particular - w).norm();

  const NullSpaceBasis raw = Q.rightCols<2>();
  if (has_previous_) {
    const Mat2 M = raw.transpose() * previous_;
    out.N.noalias() = raw * nearest_orthogonal(M);
  } else {
    out.N = raw;
  }
  previous_ = out.N;
  has_previous_ = true;
  return rank == kDof ? DecompositionStatus::kOk : DecompositionStatus::kRankDeficient;
}

CableVector NullSpaceTracker::particular(const Wrench& w) const { return range_ * w; }

}  // namespace cdpr
