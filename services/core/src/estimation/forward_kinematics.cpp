#include "cdpr/estimation/forward_kinematics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <bit>
#include <cmath>

namespace cdpr {

ForwardKinematicsOptions ForwardKinematicsOptions::from_cell(const CellModel& cell) {
  ForwardKinematicsOptions o;
  o.model = cell.kinematic_model;
  o.slack_tension = cell.tension.slack_alarm;
  return o;
}

ForwardKinematics::ForwardKinematics(const CellModel& cell, const ForwardKinematicsOptions& options)
    : cell_(&cell), options_(options) {
  geometry_[0].reset(cell);
  geometry_[1].reset(cell);
}

void ForwardKinematics::reset() {
  has_warm_start_ = false;
  geometry_[0].reset(*cell_);
  geometry_[1].reset(*cell_);
}

void ForwardKinematics::set_warm_start(const Pose& pose) {
  warm_start_ = pose;
  has_warm_start_ = true;
}

namespace {
bool geometry_ok(GeometryStatus s) {
  return s == GeometryStatus::kOk || s == GeometryStatus::kSwivelSingular;
}
}  // namespace

double ForwardKinematics::evaluate(const CableGeometry& geometry, CableVector& r) const {
  r = weight_.cwiseProduct(scale_.cwiseProduct(geometry.length) - target_);
  return 0.5 * r.squaredNorm();
}

ForwardKinematicsStatus ForwardKinematics::solve(const ForwardKinematicsInput& input,
                                                 ForwardKinematicsOutput& out) {
  // Weights, elastic correction and exclusions.
  std::uint32_t excluded = input.excluded_cables & ((1u << kCableCount) - 1u);
  scale_.setOnes();
  target_ = input.lengths;
  if (input.tensions) {
    const CableVector& t = *input.tensions;
    for (int i = 0; i < kCableCount; ++i) {
      if (t(i) < options_.slack_tension) excluded |= (1u << i);
      if (options_.elastic_correction) {
        const CableParameters& c = cell_->cables[static_cast<std::size_t>(i)];
        const double strain = (t(i) - cell_->calibration_tensions(i)) / c.axial_stiffness();
        scale_(i) = 1.0 - strain;
        target_(i) += c.dead_length * strain;
      }
    }
  }
  for (int i = 0; i < kCableCount; ++i) weight_(i) = (excluded & (1u << i)) ? 0.0 : 1.0;
  out.excluded_cables = excluded;
  out.iterations = 0;
  const int used = kCableCount - std::popcount(excluded);
  const Pose start = input.guess ? *input.guess : (has_warm_start_ ? warm_start_ : cell_->home);
  out.pose = start;

  auto finish = [&](ForwardKinematicsStatus s, const CableVector& r) {
    out.status = s;
    out.residuals = r;
    out.geometric_lengths = geometry_[current_].length;
    out.residual = used > 0 ? std::sqrt(r.squaredNorm() / used) : 0.0;
    if (out.converged()) set_warm_start(out.pose);
    return s;
  };

  CableVector r = CableVector::Zero();
  if (used < kDof) {
    return finish(ForwardKinematicsStatus::kTooFewCables, r);
  }
  if (!geometry_ok(compute_cable_geometry(*cell_, options_.model, start, geometry_[current_]))) {
    return finish(ForwardKinematicsStatus::kGeometryFailure, r);
  }

  Pose x = start;
  double cost = evaluate(geometry_[current_], r);
  Eigen::Matrix<double, kCableCount, kDof> J;
  auto jacobian = [&](const CableGeometry& g) {
    // dr/dX = -diag(w c) W^T
    const CableVector row_scale = -weight_.cwiseProduct(scale_);
    J.noalias() = row_scale.asDiagonal() * g.W.transpose();
  };
  jacobian(geometry_[current_]);
  Mat6 A = J.transpose() * J;
  Vec6 grad = J.transpose() * r;
  double mu = options_.initial_damping * A.diagonal().maxCoeff();
  double nu = 2.0;
  const double residual_limit2 = options_.residual_tolerance * options_.residual_tolerance * used;
  CableVector r_trial;
  ForwardKinematicsStatus status = ForwardKinematicsStatus::kNoConvergence;

  for (int it = 0; it < options_.max_iterations; ++it) {
    if (2.0 * cost <= residual_limit2) {
      status = ForwardKinematicsStatus::kConverged;
      break;
    }
    out.iterations = it + 1;
    Mat6 damped = A;
    damped.diagonal().array() += mu;
    const Vec6 step = damped.llt().solve(-grad);
    if (!step.allFinite()) {
      status = ForwardKinematicsStatus::kSingular;
      break;
    }
    const Pose x_trial = apply_increment(x, step);
    bool accepted = false;
    double cost_trial = cost;
    CableGeometry& trial = geometry_[1 - current_];
    trial.sheave_axis = geometry_[current_].sheave_axis;  // same swivel memory as the iterate
    if (geometry_ok(compute_cable_geometry(*cell_, options_.model, x_trial, trial))) {
      cost_trial = evaluate(trial, r_trial);
      const double predicted = 0.5 * step.dot(mu * step - grad);
      const double rho = predicted > 0.0 ? (cost - cost_trial) / predicted : -1.0;
      if (cost_trial < cost || (cost_trial == cost && step.norm() <= options_.step_tolerance)) {
        accepted = true;
        const double f = 2.0 * rho - 1.0;
        mu *= std::max(1.0 / 3.0, 1.0 - f * f * f);
        nu = 2.0;
      }
    }
    if (accepted) {
      x = x_trial;
      current_ = 1 - current_;
      r = r_trial;
      cost = cost_trial;
      jacobian(geometry_[current_]);
      A.noalias() = J.transpose() * J;
      grad.noalias() = J.transpose() * r;
      if (step.norm() <= options_.step_tolerance) {
        status = ForwardKinematicsStatus::kConverged;
        break;
      }
    } else {
      if (step.norm() <= options_.step_tolerance) {
        // No decrease possible at machine precision: the iterate is the minimum.
        status = ForwardKinematicsStatus::kConverged;
        break;
      }
      mu *= nu;
      nu *= 2.0;
    }
  }
  out.pose = x;
  if (status == ForwardKinematicsStatus::kConverged) {
    // Cholesky pivots of J^T J: a (near) zero pivot means a direction of X the lengths do not
    // determine. min/max of the squared pivots approximates the reciprocal condition number.
    const Eigen::LLT<Mat6> llt(A);
    const Vec6 pivots = llt.matrixLLT().diagonal().cwiseAbs2();
    if (llt.info() != Eigen::Success ||
        !(pivots.minCoeff() > options_.singular_rcond * pivots.maxCoeff())) {
      status = ForwardKinematicsStatus::kSingular;
    } else if (excluded != 0) {
      status = ForwardKinematicsStatus::kConvergedSlackExcluded;
    }
  }
  return finish(status, r);
}

const char* to_string(ForwardKinematicsStatus s) {
  switch (s) {
    case ForwardKinematicsStatus::kConverged: return "converged";
    case ForwardKinematicsStatus::kConvergedSlackExcluded: return "converged without slack or excluded cables";
    case ForwardKinematicsStatus::kNoConvergence: return "no convergence within the iteration limit";
    case ForwardKinematicsStatus::kSingular: return "singular: the pose is not determined by the lengths";
    case ForwardKinematicsStatus::kTooFewCables: return "fewer than six usable cables";
    case ForwardKinematicsStatus::kGeometryFailure: return "inverse geometric model failed at the start pose";
  }
  return "unknown";
}

}  // namespace cdpr
