#pragma once
// Stiffness-oriented tension distribution (SOTDA, docs/design/control.md "Tension distribution", seed ROWC chapter): among
// candidate points lambda of the feasible polygon choose the one minimising the displacement of
// the platform along a disturbance direction d under a small probe wrench dw:
//   criterion(lambda) = | d^T dp(lambda) |,   dX = [dp; dphi] = K(t_p + N lambda)^-1 dw,
// with K = K_p + K_a the Cartesian stiffness of cartesian_stiffness.hpp (cable stiffnesses with
// the dead lengths). Candidates: the polygon corners (real time) or the points of an R x R grid
// over the polygon's bounding box that lie inside the polygon (analysis).
//
// For non-negative tensions K is affine in t (k_i = (E S + t_i) / (L_WA + l_i) and K_a linear in
// t), hence K(lambda) = K_0 + lambda_1 K_1 + lambda_2 K_2 exactly. SotdaWork builds this
// decomposition from three evaluations of compute_cartesian_stiffness around a feasible point and
// then costs one 6 x 6 LU per candidate. Allocation-free.

#include <cstdint>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cartesian_stiffness.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/tda/feasible_polygon.hpp"

namespace cdpr {

enum class [[nodiscard]] SotdaStatus {
  kOk,
  kEmptyPolygon,        // no candidate: the polygon is empty
  kSingularStiffness,   // K is singular at every candidate
  kInvalidInput,        // zero direction, grid resolution < 2
};

struct SotdaOptions {
  SotdaSelection selection = SotdaSelection::kCorners;
  int grid_resolution = 100;               // R (grid selection), >= 2
  Vec3 direction = Vec3::UnitY();          // d, F_b (normalised internally)
  Wrench probe = Wrench::Zero();           // [N, N·m] dw; zero = 1 N along d
};

struct SotdaChoice {
  Vec2 lambda = Vec2::Zero();              // [N] best candidate
  int vertex = -1;                         // corner index in the polygon (corners), -1 (grid)
  double criterion = 0.0;                  // [m] |d^T dp| at the best candidate
  Vec6 displacement = Vec6::Zero();        // [m, rad] dX at the best candidate
  int candidates = 0;                      // number of candidates evaluated
};

// Work data: the affine stiffness decomposition of the current pose.
class SotdaWork {
 public:
  // Builds K(lambda) for the geometry, t_p and N, around the feasible point `lambda_ref` (the
  // barycenter). Falls back to direct evaluation per candidate if the tensions around lambda_ref
  // are not all positive (then K is not affine).
  void prepare(const CellModel& cell, const CableGeometry& geometry, const CableVector& t_p,
               const NullSpaceBasis& N, const Vec2& lambda_ref);

  // K at lambda (affine form, or direct evaluation in the fallback).
  [[nodiscard]] Mat6 stiffness(const Vec2& lambda);

  // dX = K(lambda)^-1 dw. Returns false when K is numerically singular.
  [[nodiscard]] bool displacement(const Vec2& lambda, const Wrench& dw, Vec6& dX);

  [[nodiscard]] bool affine() const { return affine_; }

 private:
  const CellModel* cell_ = nullptr;
  const CableGeometry* geometry_ = nullptr;
  CableVector t_p_ = CableVector::Zero();
  NullSpaceBasis N_ = NullSpaceBasis::Zero();
  Mat6 K0_ = Mat6::Zero();
  Mat6 K1_ = Mat6::Zero();
  Mat6 K2_ = Mat6::Zero();
  bool affine_ = false;
  CartesianStiffness scratch_;
};

// The probe wrench actually used: `probe`, or 1 N along d when `probe` is zero.
[[nodiscard]] Wrench effective_probe(const Wrench& probe, const Vec3& direction);

// Chooses the SOTDA candidate. `work` must have been prepared for the same pose and polygon.
[[nodiscard]] SotdaStatus select_stiffness_oriented(const FeasiblePolygon& polygon,
                                                    const SotdaOptions& options, SotdaWork& work,
                                                    SotdaChoice& choice);

}  // namespace cdpr
