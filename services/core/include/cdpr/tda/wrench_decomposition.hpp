#pragma once
// Decomposition of W t = w (6 x 8) into the minimum-norm particular solution t_p = W+ w and an
// orthonormal basis N of null(W), so that every solution is t = t_p + N lambda (docs/design/control.md "Tension distribution").
//
// Continuity: null(W) is a 2-D subspace and any rotation or reflection of a basis is another
// basis. NullSpaceTracker keeps the basis of its previous call and returns the basis of the new
// null space closest to it (orthogonal Procrustes: N = N_raw O, O in O(2) maximising
// tr(O^T N_raw^T N_prev), closed form for 2 x 2), so N varies continuously along a path and never
// flips sign or rotates between consecutive calls. Note that t_p and the barycenter tensions
// t_p + N lambda_BM do not depend on the basis at all (N orthonormal); the tracking keeps lambda,
// the polygon and the SOTDA corner indices continuous.
// Allocation-free (fixed-size Eigen QR).

#include <cstdint>

#include "cdpr/model/types.hpp"

namespace cdpr {

enum class [[nodiscard]] DecompositionStatus {
  kOk,
  kRankDeficient,  // rank(W) < 6: the pose is singular; t_p is a least-squares solution
};

struct WrenchDecomposition {
  CableVector particular = CableVector::Zero();  // [N] t_p = W+ w
  NullSpaceBasis N = NullSpaceBasis::Zero();     // orthonormal basis of null(W)
  Mat6 R = Mat6::Zero();                         // W^T P = Q R (column-pivoted), diagnostics
  double rank_ratio = 0.0;  // min |R_ii| / max |R_ii| (0: singular, 1: perfectly conditioned)
  double residual = 0.0;    // [N, N·m] |W t_p - w|
};

class NullSpaceTracker {
 public:
  // Relative threshold on min |R_ii| / max |R_ii| below which W counts as rank deficient.
  static constexpr double kRankThreshold = 1e-9;

  // Fills `out` for (W, w). The basis is aligned with the previous call's basis unless reset()
  // was called (or this is the first call): then the raw Householder basis is used.
  DecompositionStatus decompose(const WrenchMatrix& W, const Wrench& w, WrenchDecomposition& out);

  // t_p only for a new wrench with the W of the last decompose() call (no refactorisation).
  [[nodiscard]] CableVector particular(const Wrench& w) const;

  // Forget the previous basis (start of a new, unrelated path).
  void reset() { has_previous_ = false; }
  [[nodiscard]] bool has_previous() const { return has_previous_; }
  [[nodiscard]] const NullSpaceBasis& previous() const { return previous_; }

 private:
  NullSpaceBasis previous_ = NullSpaceBasis::Zero();
  bool has_previous_ = false;
  // Q1 R^-T P^T for the particular solution: cached from the last decompose().
  Eigen::Matrix<double, kCableCount, kDof> range_ = Eigen::Matrix<double, kCableCount, kDof>::Zero();
  Mat6 r_inv_t_ = Mat6::Zero();
};

// The orthogonal 2 x 2 matrix O (rotation or reflection) maximising tr(O^T M).
[[nodiscard]] Mat2 nearest_orthogonal(const Mat2& M);

}  // namespace cdpr
