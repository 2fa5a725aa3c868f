#pragma once
// Levenberg-Marquardt self-calibration solver (docs/design/calibration.md "Self-calibration").
//
// Normal equations with the block structure of the Jacobian: for unknowns x = [g; X_1 .. X_n]
// (g = exit coordinates, initial lengths, mass properties), J^T J = [U W; W^T V] with V
// block-diagonal (one 6x6 block per pose). Each iteration eliminates the pose blocks with the Schur
// complement S = U - sum_j W_j V_j^-1 W_j^T (|g| <= 36), solves S dg = ..., then every pose
// dX_j = V_j^-1 (b_j - W_j^T dg): O(n |g|^2) instead of O((|g| + 6n)^3). Damping: Marquardt's
// lambda diag(J^T J) (scale invariant), Nielsen's update of lambda from the gain ratio.
// Offline code: dynamic sizes, allocations allowed.

#include <string>

#include "cdpr/calibration/calibration_problem.hpp"

namespace cdpr::calibration {

enum class JacobianMethod {
  kAnalytic,          // the analytic blocks of CalibrationProblem::evaluate
  kFiniteDifference,  // forward differences on every parameter (lsqnonlin-like; benchmark)
};

enum class LinearSolver {
  kSchurComplement,  // eliminate the pose blocks (default)
  kDense,            // the full damped normal equations with LDLT (reference)
};

struct SelfCalibrationOptions {
  CalibrationModel model = CalibrationModel::kM2;
  std::vector<ExitCoordinate> fixed = default_fixed_coordinates();
  bool use_tensions = false;           // static-equilibrium rows at poses with tensions
  bool estimate_mass = false;          // mass and first moment unknown (initial from `platform`)
  std::optional<MassProperties> platform;  // known platform; default: the cell's platform
  double length_sigma = 1e-4;          // [m] encoder noise (weight of the length rows)
  double force_sigma = 10.0;           // [N] weight of the equilibrium force rows
  double moment_sigma = 10.0;          // [N·m] weight of the equilibrium moment rows
  int max_iterations = 200;
  double initial_damping = 1e-4;       // lambda relative to diag(J^T J)
  double step_tolerance = 1e-10;       // stop when |dx| <= tol (|x| + tol), scaled by the columns
  double gradient_tolerance = 1e-10;   // stop when max |J^T r| <= tol (weighted units)
  double cost_tolerance = 1e-15;       // stop when the cost (1/2 |r|^2) <= tol
  JacobianMethod jacobian = JacobianMethod::kAnalytic;
  double finite_difference_step = 1e-7;  // [m, rad, kg]
  LinearSolver linear_solver = LinearSolver::kSchurComplement;
  int pose_refinement_iterations = 0;   // forward kinematics of every pose with the initial
                                        // geometry before the joint solve (0 = off; with the
                                        // seed's L_0 = 4 m guess it sends the poses far away)
};

// The residual options a solver configuration implies for `cell`.
[[nodiscard]] ResidualOptions residual_options(const CellModel& cell,
                                               const SelfCalibrationOptions& options);

enum class Termination {
  kStepTolerance,
  kGradientTolerance,
  kCostTolerance,
  kMaxIterations,
  kGeometryFailure,  // the initial guess has a degenerate cable (no step possible)
  kNoProgress,       // damping grew without a decrease of the cost
};
[[nodiscard]] const char* to_string(Termination termination);

struct SelfCalibrationResult {
  CalibrationState estimate;
  int iterations = 0;
  Termination termination = Termination::kMaxIterations;
  double initial_cost = 0.0;        // 1/2 |r_w|^2 at the start (weighted, dimensionless)
  double cost = 0.0;                // 1/2 |r_w|^2 at the solution
  double residual_norm = 0.0;       // [m] |f| of the length residuals (unweighted)
  double rms_length_residual = 0.0; // [m]
  Eigen::VectorXd residuals;        // weighted residuals at the solution
};

// Forward kinematics of every pose with the geometry (exit points, lengths, mass) of `state`
// frozen: per pose Levenberg-Marquardt on its 6 unknowns, `iterations` steps at most. Gives
// orientations estimated from the data (the identifiability analysis before solving uses it).
[[nodiscard]] CalibrationState refine_poses(CalibrationProblem& problem, const CalibrationState& state,
                                            int iterations);

// Solves `problem` from `start` (after refine_poses when pose_refinement_iterations > 0).
[[nodiscard]] SelfCalibrationResult solve_self_calibration(CalibrationProblem& problem,
                                                           const CalibrationState& start,
                                                           const SelfCalibrationOptions& options);

}  // namespace cdpr::calibration
