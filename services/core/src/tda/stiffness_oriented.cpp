#include "cdpr/tda/stiffness_oriented.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr {

void SotdaWork::prepare(const CellModel& cell, const CableGeometry& geometry,
                        const CableVector& t_p, const NullSpaceBasis& N, const Vec2& lambda_ref) {
  cell_ = &cell;
  geometry_ = &geometry;
  t_p_ = t_p;
  N_ = N;
  const CableVector t_ref = t_p + N * lambda_ref;
  const double t_low = t_ref.minCoeff();
  // |N_ij| <= 1 (orthonormal columns): a step s keeps every tension >= t_low - s.
  const double s = 0.5 * t_low;
  affine_ = s > 1e-6;
  if (!affine_) return;
  compute_cartesian_stiffness(cell, geometry, t_ref, scratch_);
  const Mat6 K_ref = scratch_.K;
  compute_cartesian_stiffness(cell, geometry, t_ref + s * N.col(0), scratch_);
  K1_ = (scratch_.K - K_ref) / s;
  compute_cartesian_stiffness(cell, geometry, t_ref + s * N.col(1), scratch_);
  K2_ = (scratch_.K - K_ref) / s;
  K0_ = K_ref - lambda_ref.x() * K1_ - lambda_ref.y() * K2_;
}

Mat6 SotdaWork::stiffness(const Vec2& lambda) {
  if (affine_) return K0_ + lambda.x() * K1_ + lambda.y() * K2_;
  compute_cartesian_stiffness(*cell_, *geometry_, t_p_ + N_ * lambda, scratch_);
  return scratch_.K;
}

bool SotdaWork::displacement(const Vec2& lambda, const Wrench& dw, Vec6& dX) {
  const Mat6 K = stiffness(lambda);
  const Eigen::PartialPivLU<Mat6> lu(K);
  const auto& LU = lu.matrixLU();
  double d_max = 0.0;
  double d_min = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kDof; ++k) {
    d_max = std::max(d_max, std::abs(LU(k, k)));
    d_min = std::min(d_min, std::abs(LU(k, k)));
  }
  if (!(d_min > 1e-13 * d_max)) return false;
  dX = lu.solve(dw);
  return dX.allFinite();
}

Wrench effective_probe(const Wrench& probe, const Vec3& direction) {
  if (!probe.isZero(0.0)) return probe;
  Wrench dw = Wrench::Zero();
  const double n = direction.norm();
  if (n > 0.0) dw.head<3>() = direction / n;
  return dw;
}

SotdaStatus select_stiffness_oriented(const FeasiblePolygon& polygon, const SotdaOptions& options,
                                      SotdaWork& work, SotdaChoice& choice) {
  choice = SotdaChoice{};
  const double dn = options.direction.norm();
  if (!(dn > 0.0) || !options.direction.allFinite()) return SotdaStatus::kInvalidInput;
  if (options.selection == SotdaSelection::kGrid && options.grid_resolution < 2) {
    return SotdaStatus::kInvalidInput;
  }
  if (polygon.empty()) return SotdaStatus::kEmptyPolygon;
  const Vec3 d = options.direction / dn;
  const Wrench dw = effective_probe(options.probe, d);
  double best = std::numeric_limits<double>::infinity();
  Vec6 dX;
  const auto consider = [&](const Vec2& lambda, int vertex) {
    ++choice.candidates;
    if (!work.displacement(lambda, dw, dX)) return;
    const double c = std::abs(d.dot(dX.head<3>()));
    if (c < best) {
      best = c;
      choice.lambda = lambda;
      choice.vertex = vertex;
      choice.criterion = c;
      choice.displacement = dX;
    }
  };
  if (options.selection == SotdaSelection::kCorners || polygon.count < 3) {
    for (int k = 0; k < polygon.count; ++k) consider(polygon.vertices[static_cast<std::size_t>(k)], k);
  } else {
    Vec2 lo = polygon.vertices[0];
    Vec2 hi = polygon.vertices[0];
    for (int k = 1; k < polygon.count; ++k) {
      lo = lo.cwiseMin(polygon.vertices[static_cast<std::size_t>(k)]);
      hi = hi.cwiseMax(polygon.vertices[static_cast<std::size_t>(k)]);
    }
    const int R = options.grid_resolution;
    const Vec2 step = (hi - lo) / static_cast<double>(R - 1);
    const double tol = 1e-12 * (1.0 + (hi - lo).norm());  // [N] on-edge points count
    for (int a = 0; a < R; ++a) {
      for (int b = 0; b < R; ++b) {
        const Vec2 lambda(lo.x() + a * step.x(), lo.y() + b * step.y());
        if (polygon.contains(lambda, tol)) consider(lambda, -1);
      }
    }
    if (choice.candidates == 0) {
      for (int k = 0; k < polygon.count; ++k) consider(polygon.vertices[static_cast<std::size_t>(k)], k);
    }
  }
  if (!std::isfinite(best)) return SotdaStatus::kSingularStiffness;
  return SotdaStatus::kOk;
}

}  // namespace cdpr
