#pragma once
// Tension distribution W t = w, t_min <= t <= t_max for 8 cables and 6 DoF (docs/design/control.md "Tension distribution";
// pseudo-inverse, closed form (Pott) and its improved variant, barycenter of the
// feasible polygon (BM), and stiffness-oriented (SOTDA) with the intermediate solution
//   lambda = lambda_BM + nu (lambda_SO - lambda_BM).
//
// Wrench convention: w = W t is the wrench the cables apply on the platform at P, in F_b
// [N, N·m]. To hold the platform under gravity w_g and an external wrench w_e (statics),
//   W t = -(w_g + w_e)          (required_cable_wrench(dynamics, 0, w_e) in platform_dynamics.hpp);
// in motion (TC2) w = I_p vdot + C v - w_g - w_e + w_c.
//
// Real-time use (TC2 controller, 500 Hz):
//   TensionDistributor tda;                          // once; holds the work data
//   TdaInput in = make_tda_input(cell, geometry, w); // per cycle (bounds and settings from cell)
//   TdaResult out;                                   // reused
//   if (tda.solve(in, out) != TdaStatus::kOk) { /* safety event: out.blocking_cables */ }
// solve() never throws and never allocates (fixed-size Eigen and std::array only). It remembers
// the null-space basis of its previous call so lambda and the polygon vary continuously along a
// path; call reset() at the start of an unrelated path. One TensionDistributor per thread.
//
// Path / workspace checks that only need "is there a feasible distribution?" should call
// check_wrench_feasibility() in wrench_feasibility.hpp (cheaper, handles broken cables).

#include <cstdint>
#include <limits>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/tda/feasible_polygon.hpp"
#include "cdpr/tda/stiffness_oriented.hpp"
#include "cdpr/tda/wrench_decomposition.hpp"

namespace cdpr {

enum class [[nodiscard]] TdaStatus {
  kOk,                 // tensions satisfy W t = w and the bounds
  kInfeasible,         // no distribution within the bounds exists (empty polygon);
                       // blocking_cables says which cables' bounds conflict
  kOutOfBounds,        // pseudo-inverse / closed form: the method's tensions leave the bounds
                       // although a feasible distribution exists (use barycenter or SOTDA)
  kSingularPose,       // rank(W) < 6
  kSingularStiffness,  // SOTDA: K(t) singular at every candidate
  kInvalidInput,       // t_min > t_max, non-finite data, nu outside [0, 1], grid R < 2,
                       // zero direction, or SOTDA without cell/geometry
};

struct TdaInput {
  WrenchMatrix W = WrenchMatrix::Zero();      // wrench matrix at the pose (CableGeometry::W)
  Wrench wrench = Wrench::Zero();             // [N, N·m] w the cables must apply: W t = w
  CableVector t_min = CableVector::Zero();    // [N] per-cable lower bounds
  CableVector t_max = CableVector::Zero();    // [N] per-cable upper bounds
  // method, selection (corners | grid), grid R, nu in [0, 1] (1 = pure SO; < 1 recommended in
  // control for a margin from the polygon edge), disturbance direction d (F_b), probe wrench dw
  // [N, N·m] (zero = 1 N along d).
  TdaSettings settings;
  // Required for SOTDA; when both are set, every method also reports the displacement screw
  // K(t)^-1 dw at its tensions. `geometry` must be the geometry W was taken from.
  const CellModel* cell = nullptr;
  const CableGeometry* geometry = nullptr;
};

// Input at a pose: W from `geometry`, bounds from cell.tension (min, max) and settings from
// cell.control.tda. Sets cell and geometry (pointers: both must outlive the solve() call).
[[nodiscard]] TdaInput make_tda_input(const CellModel& cell, const CableGeometry& geometry,
                                      const Wrench& wrench);

struct TdaResult {
  TdaStatus status = TdaStatus::kInvalidInput;
  bool feasible = false;                     // status == kOk
  TdaMethod method = TdaMethod::kBarycenter;
  // [N] the distribution; NaN when not feasible (never a solution in that case).
  CableVector tensions = CableVector::Constant(std::numeric_limits<double>::quiet_NaN());
  // Null-space coordinates, t_p and N: filled by barycenter and SOTDA (and by the direct methods
  // only when they fail; their fast path skips the decomposition, lambda stays 0).
  Vec2 lambda = Vec2::Zero();                // [N] t = t_p + N lambda
  CableVector particular = CableVector::Zero();  // [N] t_p = W+ w
  NullSpaceBasis null_space = NullSpaceBasis::Zero();  // N (orthonormal, continuous)
  // Feasible polygon (vertices counter-clockwise, area, centroid); computed for barycenter and
  // SOTDA, and for pseudo-inverse / closed form only when their tensions leave the bounds.
  FeasiblePolygon polygon;
  bool polygon_valid = false;
  Vec2 lambda_barycenter = Vec2::Zero();     // [N] BM point (barycenter, SOTDA)
  Vec2 lambda_stiffness = Vec2::Zero();      // [N] SO point (SOTDA)
  int chosen_vertex = -1;                    // SOTDA corners: polygon vertex of lambda_SO
  int candidates = 0;                        // SOTDA: candidates evaluated
  std::uint32_t blocking_cables = 0;         // bit i-1 = cable i (when infeasible)
  std::uint32_t saturated_cables = 0;        // bit i-1: cable i at a bound (within 1e-9 N)
  Wrench probe = Wrench::Zero();             // [N, N·m] dw used for the displacement
  bool has_displacement = false;             // cell and geometry were given and K is regular
  Vec6 displacement = Vec6::Zero();          // [m, rad] dX = K(t)^-1 dw at `tensions`
  double criterion = 0.0;                    // [m] |d^T dp| at `tensions`
  double criterion_barycenter = 0.0;         // [m] |d^T dp| at the BM point (SOTDA)
  double residual = 0.0;                     // [N, N·m] |W t - w|
};

[[nodiscard]] const char* to_string(TdaStatus status);
[[nodiscard]] const char* to_string(TdaMethod method);

class TensionDistributor {
 public:
  // Solves `input` into `result` (every field rewritten). Allocation-free, never throws.
  [[nodiscard]] TdaStatus solve(const TdaInput& input, TdaResult& result);

  // Forget the previous null-space basis (next call starts a new path).
  void reset() { tracker_.reset(); }

 private:
  TdaStatus solve_direct(const TdaInput& input, TdaResult& result);
  TdaStatus solve_polygon(const TdaInput& input, TdaResult& result);
  TdaStatus finish(const TdaInput& input, TdaResult& result);
  void classify_failure(const TdaInput& input, TdaResult& result);

  NullSpaceTracker tracker_;
  WrenchDecomposition decomposition_;
  SotdaWork sotda_;
  CartesianStiffness stiffness_;
};

// Closed form (Pott): t = t_m + W+ (w - W t_m), t_m = (t_min + t_max) / 2. With `improved`, while
// a cable leaves its bounds and more than 6 cables remain, the worst one (largest violation
// relative to its half range) is fixed at the violated bound and the rest is re-solved.
// Returns the tensions in `t` and the fixed cables in `saturated` (bit i-1). Returns true when
// the tensions are inside the bounds (within `tolerance` [N]).
[[nodiscard]] bool closed_form_distribution(const WrenchMatrix& W, const Wrench& w,
                                            const CableVector& t_min, const CableVector& t_max,
                                            bool improved, CableVector& t,
                                            std::uint32_t& saturated, double tolerance = 1e-9);

}  // namespace cdpr
