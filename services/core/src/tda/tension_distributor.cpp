#include "cdpr/tda/tension_distributor.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <bit>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool valid_bounds(const CableVector& t_min, const CableVector& t_max) {
  return t_min.allFinite() && t_max.allFinite() && (t_min.array() <= t_max.array()).all();
}

double bound_tolerance(const TdaInput& in) {
  return 1e-9 * std::max(1.0, in.t_max.cwiseAbs().maxCoeff());  // [N]
}

bool inside(const CableVector& t, const CableVector& lo, const CableVector& hi, double tol) {
  return ((t.array() >= lo.array() - tol) && (t.array() <= hi.array() + tol)).all();
}

std::uint32_t at_bounds(const CableVector& t, const CableVector& lo, const CableVector& hi,
                        double tol) {
  std::uint32_t mask = 0;
  for (int i = 0; i < kCableCount; ++i) {
    if (std::abs(t(i) - lo(i)) <= tol || std::abs(t(i) - hi(i)) <= tol) mask |= (1u << i);
  }
  return mask;
}

// Minimum-norm solution of W_active t = r over the columns set in `mask` (others zero), by the
// normal equations of the active columns. Returns false when W_active W_active^T is singular.
bool masked_pinv_solve(const WrenchMatrix& W, std::uint32_t mask, const Wrench& r,
                       CableVector& t) {
  WrenchMatrix Wm = W;
  for (int i = 0; i < kCableCount; ++i) {
    if ((mask & (1u << i)) == 0) Wm.col(i).setZero();
  }
  const Mat6 A = Wm * Wm.transpose();
  const Eigen::LLT<Mat6> llt(A);
  if (llt.info() != Eigen::Success) return false;
  // Rank check: sqrt of the condition of W_active W_active^T from the Cholesky diagonal.
  const auto L = llt.matrixLLT().diagonal().cwiseAbs();
  if (!(L.minCoeff() > NullSpaceTracker::kRankThreshold * L.maxCoeff())) return false;
  Vec6 y = llt.solve(r);
  // One step of iterative refinement keeps |W t - w| at round-off level despite cond(W)^2.
  y += llt.solve(r - A * y);
  t.noalias() = Wm.transpose() * y;
  return t.allFinite();
}

bool direct_displacement(const CellModel& cell, const CableGeometry& geometry,
                         const CableVector& t, const Wrench& dw, CartesianStiffness& stiffness,
                         Vec6& dX) {
  compute_cartesian_stiffness(cell, geometry, t, stiffness);
  const Eigen::PartialPivLU<Mat6> lu(stiffness.K);
  const auto& LU = lu.matrixLU();
  const double d_max = LU.diagonal().cwiseAbs().maxCoeff();
  const double d_min = LU.diagonal().cwiseAbs().minCoeff();
  if (!(d_min > 1e-13 * d_max)) return false;
  dX = lu.solve(dw);
  return dX.allFinite();
}

}  // namespace

bool closed_form_distribution(const WrenchMatrix& W, const Wrench& w, const CableVector& t_min,
                              const CableVector& t_max, bool improved, CableVector& t,
                              std::uint32_t& saturated, double tolerance) {
  saturated = 0;
  const CableVector t_m = 0.5 * (t_min + t_max);
  std::uint32_t free_mask = (1u << kCableCount) - 1u;
  CableVector fixed = CableVector::Zero();  // tensions of the saturated cables
  for (int iteration = 0; iteration <= kCableCount - kDof; ++iteration) {
    // t = t_m + W_f+ (w - W_fixed t_fixed - W_f t_m,f) over the free cables.
    CableVector t_m_free = CableVector::Zero();
    for (int i = 0; i < kCableCount; ++i) {
      if ((free_mask & (1u << i)) != 0) t_m_free(i) = t_m(i);
    }
    const Wrench r = w - W * (fixed + t_m_free);
    CableVector dt;
    if (!masked_pinv_solve(W, free_mask, r, dt)) {
      t = fixed + t_m_free;
      return false;
    }
    t = fixed + t_m_free + dt;
    if (inside(t, t_min, t_max, tolerance)) return true;
    if (!improved || std::popcount(free_mask) <= kDof) return false;
    // Fix the worst violating free cable at its violated bound.
    int worst = -1;
    double worst_violation = 0.0;
    for (int i = 0; i < kCableCount; ++i) {
      if ((free_mask & (1u << i)) == 0) continue;
      const double half = std::max(0.5 * (t_max(i) - t_min(i)), 1e-12);
      const double v = std::max(t_min(i) - t(i), t(i) - t_max(i)) / half;
      if (v > worst_violation) {
        worst_violation = v;
        worst = i;
      }
    }
    if (worst < 0) return false;
    fixed(worst) = t(worst) < t_min(worst) ? t_min(worst) : t_max(worst);
    free_mask &= ~(1u << worst);
    saturated |= (1u << worst);
  }
  return false;
}

TdaInput make_tda_input(const CellModel& cell, const CableGeometry& geometry, const Wrench& wrench) {
  TdaInput in;
  in.W = geometry.W;
  in.wrench = wrench;
  in.t_min.setConstant(cell.tension.distribution_min());
  in.t_max.setConstant(cell.tension.distribution_max());
  in.settings = cell.control.tda;
  in.cell = &cell;
  in.geometry = &geometry;
  return in;
}

TdaStatus TensionDistributor::solve(const TdaInput& in, TdaResult& out) {
  out = TdaResult{};
  out.method = in.settings.method;
  const TdaSettings& s = in.settings;
  const bool needs_stiffness = s.method == TdaMethod::kStiffnessOriented;
  if (!valid_bounds(in.t_min, in.t_max) || !in.W.allFinite() || !in.wrench.allFinite() ||
      !(s.nu >= 0.0 && s.nu <= 1.0) ||
      (needs_stiffness && (in.cell == nullptr || in.geometry == nullptr ||
                           !(s.disturbance_direction.norm() > 0.0) ||
                           !s.disturbance_direction.allFinite() || !s.probe_wrench.allFinite() ||
                           (s.selection == SotdaSelection::kGrid && s.grid_resolution < 2)))) {
    out.status = TdaStatus::kInvalidInput;
    return out.status;
  }
  const bool direct = s.method == TdaMethod::kPseudoInverse || s.method == TdaMethod::kClosedForm ||
                      s.method == TdaMethod::kClosedFormImproved;
  if (direct) {
    // Fast path: no null-space decomposition unless the method fails (then it classifies).
    out.status = solve_direct(in, out);
  } else {
    const DecompositionStatus ds = tracker_.decompose(in.W, in.wrench, decomposition_);
    out.particular = decomposition_.particular;
    out.null_space = decomposition_.N;
    out.status = ds != DecompositionStatus::kOk ? TdaStatus::kSingularPose : solve_polygon(in, out);
  }
  if (out.status == TdaStatus::kOk) return finish(in, out);
  out.feasible = false;
  out.tensions.setConstant(kNaN);
  return out.status;
}

TdaStatus TensionDistributor::solve_direct(const TdaInput& in, TdaResult& out) {
  const double tol = bound_tolerance(in);
  CableVector t;
  bool ok = false;
  std::uint32_t fixed = 0;
  if (in.settings.method == TdaMethod::kPseudoInverse) {
    ok = masked_pinv_solve(in.W, (1u << kCableCount) - 1u, in.wrench, t) &&
         inside(t, in.t_min, in.t_max, tol);
  } else {
    ok = closed_form_distribution(in.W, in.wrench, in.t_min, in.t_max,
                                  in.settings.method == TdaMethod::kClosedFormImproved, t, fixed,
                                  tol);
  }
  if (ok) {
    out.tensions = t;
    return TdaStatus::kOk;
  }
  // Failure: decompose to tell a singular pose, an infeasible wrench and a method limitation.
  const DecompositionStatus ds = tracker_.decompose(in.W, in.wrench, decomposition_);
  out.particular = decomposition_.particular;
  out.null_space = decomposition_.N;
  if (ds != DecompositionStatus::kOk) return TdaStatus::kSingularPose;
  classify_failure(in, out);
  return out.polygon.empty() ? TdaStatus::kInfeasible : TdaStatus::kOutOfBounds;
}

void TensionDistributor::classify_failure(const TdaInput& in, TdaResult& out) {
  compute_feasible_polygon(decomposition_.particular, decomposition_.N, in.t_min, in.t_max,
                           out.polygon, true);
  out.polygon_valid = true;
  if (out.polygon.empty()) {
    out.blocking_cables = blocking_cables(decomposition_.particular, decomposition_.N, in.t_min,
                                          in.t_max);
  }
}

TdaStatus TensionDistributor::solve_polygon(const TdaInput& in, TdaResult& out) {
  compute_feasible_polygon(decomposition_.particular, decomposition_.N, in.t_min, in.t_max,
                           out.polygon, true);
  out.polygon_valid = true;
  if (out.polygon.empty()) {
    out.blocking_cables = blocking_cables(decomposition_.particular, decomposition_.N, in.t_min,
                                          in.t_max);
    return TdaStatus::kInfeasible;
  }
  out.lambda_barycenter = out.polygon.centroid;
  out.lambda = out.lambda_barycenter;
  if (in.settings.method == TdaMethod::kBarycenter) return TdaStatus::kOk;

  const TdaSettings& s = in.settings;
  sotda_.prepare(*in.cell, *in.geometry, decomposition_.particular, decomposition_.N,
                 out.lambda_barycenter);
  const SotdaOptions options{s.selection, s.grid_resolution, s.disturbance_direction,
                             s.probe_wrench};
  SotdaChoice choice;
  const SotdaStatus ss = select_stiffness_oriented(out.polygon, options, sotda_, choice);
  out.candidates = choice.candidates;
  if (ss == SotdaStatus::kSingularStiffness) return TdaStatus::kSingularStiffness;
  if (ss != SotdaStatus::kOk) return TdaStatus::kInvalidInput;
  out.lambda_stiffness = choice.lambda;
  out.chosen_vertex = choice.vertex;
  out.lambda = out.lambda_barycenter + s.nu * (choice.lambda - out.lambda_barycenter);
  return TdaStatus::kOk;
}

TdaStatus TensionDistributor::finish(const TdaInput& in, TdaResult& out) {
  const double tol = bound_tolerance(in);
  if (in.settings.method == TdaMethod::kBarycenter ||
      in.settings.method == TdaMethod::kStiffnessOriented) {
    out.tensions = decomposition_.particular + decomposition_.N * out.lambda;
  }
  out.residual = (in.W * out.tensions - in.wrench).norm();
  out.saturated_cables = at_bounds(out.tensions, in.t_min, in.t_max, tol);
  if (!inside(out.tensions, in.t_min, in.t_max, tol)) {
    // Cannot happen for points of the polygon beyond round-off; never return such a solution.
    classify_failure(in, out);
    out.status = out.polygon.empty() ? TdaStatus::kInfeasible : TdaStatus::kOutOfBounds;
    out.feasible = false;
    out.tensions.setConstant(kNaN);
    return out.status;
  }
  out.feasible = true;
  if (in.cell != nullptr && in.geometry != nullptr) {
    const Vec3 d = in.settings.disturbance_direction;
    out.probe = effective_probe(in.settings.probe_wrench, d);
    const double dn = d.norm();
    Vec6 dX;
    const bool regular =
        in.settings.method == TdaMethod::kStiffnessOriented
            ? sotda_.displacement(out.lambda, out.probe, dX)
            : direct_displacement(*in.cell, *in.geometry, out.tensions, out.probe, stiffness_, dX);
    if (dn > 0.0 && regular) {
      out.has_displacement = true;
      out.displacement = dX;
      out.criterion = std::abs(d.dot(dX.head<3>())) / dn;
      if (in.settings.method == TdaMethod::kStiffnessOriented &&
          sotda_.displacement(out.lambda_barycenter, out.probe, dX)) {
        out.criterion_barycenter = std::abs(d.dot(dX.head<3>())) / dn;
      }
    }
  }
  return out.status;
}

const char* to_string(TdaStatus status) {
  switch (status) {
    case TdaStatus::kOk: return "ok";
    case TdaStatus::kInfeasible: return "infeasible: no tension distribution within the bounds";
    case TdaStatus::kOutOfBounds: return "out of bounds: the method's tensions leave the bounds";
    case TdaStatus::kSingularPose: return "singular pose: rank(W) < 6";
    case TdaStatus::kSingularStiffness: return "singular stiffness";
    case TdaStatus::kInvalidInput: return "invalid input";
  }
  return "unknown";
}

const char* to_string(TdaMethod method) {
  switch (method) {
    case TdaMethod::kPseudoInverse: return "pinv";
    case TdaMethod::kClosedForm: return "closed-form";
    case TdaMethod::kClosedFormImproved: return "closed-form-improved";
    case TdaMethod::kBarycenter: return "barycenter";
    case TdaMethod::kStiffnessOriented: return "sotda";
  }
  return "unknown";
}

}  // namespace cdpr
