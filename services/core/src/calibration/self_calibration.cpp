#include "cdpr/calibration/self_calibration.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace cdpr::calibration {

ResidualOptions residual_options(const CellModel& cell, const SelfCalibrationOptions& options) {
  ResidualOptions r;
  r.model = options.model;
  r.use_tensions = options.use_tensions;
  r.estimate_mass = options.estimate_mass;
  r.platform = options.platform ? *options.platform : cell.platform;
  r.length_sigma = options.length_sigma;
  r.force_sigma = options.force_sigma;
  r.moment_sigma = options.moment_sigma;
  return r;
}

const char* to_string(Termination termination) {
  switch (termination) {
    case Termination::kStepTolerance: return "step tolerance";
    case Termination::kGradientTolerance: return "gradient tolerance";
    case Termination::kCostTolerance: return "cost tolerance";
    case Termination::kMaxIterations: return "maximum iterations";
    case Termination::kGeometryFailure: return "degenerate cable geometry";
    case Termination::kNoProgress: return "no progress";
  }
  return "?";
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Normal equations in block form: U, W_j, V_j and right-hand sides b = -J^T r.
struct NormalEquations {
  MatrixXd U;
  VectorXd b_global;
  std::vector<MatrixXd> W;   // global x 6
  std::vector<Mat6> V;
  std::vector<Vec6> b_pose;
  double max_gradient = 0.0;

  void resize(int global, int poses) {
    U.setZero(global, global);
    b_global.setZero(global);
    W.assign(static_cast<std::size_t>(poses), MatrixXd::Zero(global, 6));
    V.assign(static_cast<std::size_t>(poses), Mat6::Zero());
    b_pose.assign(static_cast<std::size_t>(poses), Vec6::Zero());
  }
};

// Fills the blocks (residuals and Jacobians) of every pose; returns the cost.
bool evaluate_blocks(CalibrationProblem& problem, const CalibrationState& state,
                     const SelfCalibrationOptions& options, std::vector<PoseResidualBlock>& blocks,
                     double& cost) {
  const int n = problem.pose_count();
  const auto& layout = problem.layout();
  cost = 0.0;
  if (options.jacobian == JacobianMethod::kAnalytic) {
    for (int j = 0; j < n; ++j) {
      auto& blk = blocks[static_cast<std::size_t>(j)];
      if (problem.evaluate(state, j, blk, true) != ResidualStatus::kOk) return false;
      cost += 0.5 * blk.residual.head(blk.rows).squaredNorm();
    }
    return true;
  }
  MatrixXd J;
  VectorXd r;
  if (problem.finite_difference_jacobian(state, J, options.finite_difference_step) !=
          ResidualStatus::kOk ||
      problem.residuals(state, r) != ResidualStatus::kOk) {
    return false;
  }
  int row = 0;
  for (int j = 0; j < n; ++j) {
    auto& blk = blocks[static_cast<std::size_t>(j)];
    blk.rows = problem.rows_of_pose(j);
    blk.global_jacobian.setZero(kMaxRowsPerPose, layout.global_count);
    blk.global_jacobian.topRows(blk.rows) = J.block(row, 0, blk.rows, layout.global_count);
    blk.pose_jacobian.topRows(blk.rows) = J.block(row, layout.pose_column(j), blk.rows, 6);
    blk.residual.head(blk.rows) = r.segment(row, blk.rows);
    cost += 0.5 * blk.residual.head(blk.rows).squaredNorm();
    row += blk.rows;
  }
  return true;
}

void assemble(const std::vector<PoseResidualBlock>& blocks, NormalEquations& ne) {
  ne.U.setZero();
  ne.b_global.setZero();
  for (std::size_t j = 0; j < blocks.size(); ++j) {
    const auto& blk = blocks[j];
    const auto Jg = blk.global_jacobian.topRows(blk.rows);
    const auto Jp = blk.pose_jacobian.topRows(blk.rows);
    const auto r = blk.residual.head(blk.rows);
    ne.U.noalias() += Jg.transpose() * Jg;
    ne.b_global.noalias() -= Jg.transpose() * r;
    ne.W[j].noalias() = Jg.transpose() * Jp;
    ne.V[j].noalias() = Jp.transpose() * Jp;
    ne.b_pose[j].noalias() = -Jp.transpose() * r;
  }
  double g = ne.b_global.cwiseAbs().maxCoeff();
  for (const auto& b : ne.b_pose) g = std::max(g, b.cwiseAbs().maxCoeff());
  ne.max_gradient = g;
}

// Damped step: (J^T J + lambda D) dx = b, D = diag(J^T J) with a floor.
VectorXd solve_step(const NormalEquations& ne, double lambda, int global, int poses,
                    LinearSolver solver, double& predicted) {
  double max_diag = ne.U.diagonal().maxCoeff();
  for (const auto& V : ne.V) max_diag = std::max(max_diag, V.diagonal().maxCoeff());
  const double floor = 1e-12 * std::max(max_diag, 1e-300);
  const auto damp = [&](double d) { return lambda * std::max(d, floor); };

  VectorXd dx(global + 6 * poses);
  const auto finish = [&] {
    predicted = 0.0;
    for (int k = 0; k < global; ++k) {
      predicted += dx(k) * (damp(ne.U(k, k)) * dx(k) + ne.b_global(k));
    }
    for (int j = 0; j < poses; ++j) {
      const auto sj = static_cast<std::size_t>(j);
      for (int k = 0; k < 6; ++k) {
        const double d = dx(global + 6 * j + k);
        predicted += d * (damp(ne.V[sj](k, k)) * d + ne.b_pose[sj](k));
      }
    }
    predicted *= 0.5;
    return dx;
  };
  if (solver == LinearSolver::kDense) {
    const int p = global + 6 * poses;
    MatrixXd A = MatrixXd::Zero(p, p);
    VectorXd b(p);
    A.topLeftCorner(global, global) = ne.U;
    b.head(global) = ne.b_global;
    for (int j = 0; j < poses; ++j) {
      const auto sj = static_cast<std::size_t>(j);
      A.block(0, global + 6 * j, global, 6) = ne.W[sj];
      A.block(global + 6 * j, 0, 6, global) = ne.W[sj].transpose();
      A.block<6, 6>(global + 6 * j, global + 6 * j) = ne.V[sj];
      b.segment<6>(global + 6 * j) = ne.b_pose[sj];
    }
    for (int k = 0; k < p; ++k) A(k, k) += damp(A(k, k));
    dx = A.ldlt().solve(b);
    return finish();
  }

  MatrixXd S = ne.U;
  for (int k = 0; k < global; ++k) S(k, k) += damp(S(k, k));
  VectorXd rhs = ne.b_global;
  std::vector<Mat6> V_inv(static_cast<std::size_t>(poses));
  for (int j = 0; j < poses; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    Mat6 V = ne.V[sj];
    for (int k = 0; k < 6; ++k) V(k, k) += damp(V(k, k));
    V_inv[sj] = V.ldlt().solve(Mat6::Identity());
    const MatrixXd WVi = ne.W[sj] * V_inv[sj];
    S.noalias() -= WVi * ne.W[sj].transpose();
    rhs.noalias() -= WVi * ne.b_pose[sj];
  }
  dx.head(global) = S.ldlt().solve(rhs);
  for (int j = 0; j < poses; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    dx.segment<6>(global + 6 * j) =
        V_inv[sj] * (ne.b_pose[sj] - ne.W[sj].transpose() * dx.head(global));
  }
  return finish();
}

}  // namespace

CalibrationState refine_poses(CalibrationProblem& problem, const CalibrationState& state,
                              int iterations) {
  CalibrationState s = state;
  PoseResidualBlock block;
  PoseResidualBlock trial_block;
  for (int j = 0; j < problem.pose_count(); ++j) {
    const auto sj = static_cast<std::size_t>(j);
    double lambda = 1e-3;
    if (problem.evaluate(s, j, block, true) != ResidualStatus::kOk) continue;
    double cost = block.residual.head(block.rows).squaredNorm();
    for (int it = 0; it < iterations && lambda < 1e12; ++it) {
      const auto Jp = block.pose_jacobian.topRows(block.rows);
      Mat6 V = Jp.transpose() * Jp;
      const Vec6 b = -Jp.transpose() * block.residual.head(block.rows);
      for (int k = 0; k < 6; ++k) V(k, k) *= 1.0 + lambda;
      const Vec6 dx = V.ldlt().solve(b);
      CalibrationState trial = s;
      trial.geometry.poses[sj] = apply_increment(s.geometry.poses[sj], dx);
      if (problem.evaluate(trial, j, trial_block, true) == ResidualStatus::kOk &&
          trial_block.residual.head(trial_block.rows).squaredNorm() < cost) {
        s = std::move(trial);
        std::swap(block, trial_block);
        cost = block.residual.head(block.rows).squaredNorm();
        lambda *= 0.3;
        if (dx.norm() < 1e-12) break;
      } else {
        lambda *= 10.0;
      }
    }
  }
  return s;
}

SelfCalibrationResult solve_self_calibration(CalibrationProblem& problem,
                                             const CalibrationState& start,
                                             const SelfCalibrationOptions& options) {
  SelfCalibrationResult result;
  result.estimate = options.pose_refinement_iterations > 0
                        ? refine_poses(problem, start, options.pose_refinement_iterations)
                        : start;
  const int n = problem.pose_count();
  const int global = problem.layout().global_count;
  std::vector<PoseResidualBlock> blocks(static_cast<std::size_t>(n));
  for (auto& b : blocks) b.global_jacobian.setZero(kMaxRowsPerPose, global);
  NormalEquations ne;
  ne.resize(global, n);

  double cost = 0.0;
  if (!evaluate_blocks(problem, result.estimate, options, blocks, cost)) {
    result.termination = Termination::kGeometryFailure;
    return result;
  }
  result.initial_cost = cost;
  double lambda = options.initial_damping;
  double nu = 2.0;
  VectorXd trial_residuals;
  result.termination = Termination::kMaxIterations;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    if (cost <= options.cost_tolerance) {
      result.termination = Termination::kCostTolerance;
      result.iterations = iteration;
      break;
    }
    assemble(blocks, ne);
    if (ne.max_gradient <= options.gradient_tolerance) {
      result.termination = Termination::kGradientTolerance;
      result.iterations = iteration;
      break;
    }
    bool accepted = false;
    bool small_step = false;
    while (!accepted) {
      double predicted = 0.0;  // decrease of the damped linear model, 1/2 dx^T (lambda D dx + b)
      const VectorXd dx = solve_step(ne, lambda, global, n, options.linear_solver, predicted);
      const double x_norm = std::sqrt(result.estimate.geometry.exit_points.squaredNorm() +
                                      result.estimate.geometry.initial_lengths.squaredNorm());
      if (!dx.allFinite()) {
        lambda *= nu;
        nu *= 2.0;
      } else {
        if (dx.norm() <= options.step_tolerance * (x_norm + options.step_tolerance)) {
          small_step = true;
        }
        const CalibrationState trial = problem.apply_step(result.estimate, dx);
        double trial_cost = 0.0;
        const bool ok = problem.residuals(trial, trial_residuals) == ResidualStatus::kOk;
        if (ok) trial_cost = 0.5 * trial_residuals.squaredNorm();
        const double rho = (ok && predicted > 0.0) ? (cost - trial_cost) / predicted : -1.0;
        if (ok && trial_cost < cost && rho > 0.0) {
          result.estimate = trial;
          cost = trial_cost;
          lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
          nu = 2.0;
          accepted = true;
        } else {
          lambda *= nu;
          nu *= 2.0;
        }
      }
      if (!accepted && (small_step || lambda > 1e20)) break;
    }
    if (!accepted) {
      result.termination = small_step ? Termination::kStepTolerance : Termination::kNoProgress;
      break;
    }
    if (!evaluate_blocks(problem, result.estimate, options, blocks, cost)) {
      result.termination = Termination::kGeometryFailure;
      break;
    }
    if (small_step) {
      result.termination = Termination::kStepTolerance;
      break;
    }
  }
  result.cost = cost;
  VectorXd lengths;
  if (problem.residuals(result.estimate, result.residuals, &lengths) == ResidualStatus::kOk) {
    result.residual_norm = lengths.norm();
    result.rms_length_residual = lengths.size() > 0 ? lengths.norm() / std::sqrt(double(lengths.size())) : 0.0;
  }
  return result;
}

}  // namespace cdpr::calibration
