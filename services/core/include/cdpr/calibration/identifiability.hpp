#pragma once
// Identifiability analysis of a self-calibration problem at a given state (before solving: at the
// initial guess; after: at the solution), and the uncertainty of the estimates.
//
// Scaling: the weighted Jacobian J (rows divided by their sigma) has its columns scaled to unit
// Euclidean norm, J_s = J S with S = diag(1 / |J_k|). This makes the singular values independent of
// the units of the parameters (m, rad, kg) and of their magnitude; a parameter with no effect
// (|J_k| = 0) is reported as not identifiable by name. The right singular vectors are expressed in
// these scaled coordinates (unit-free, unit norm), so "0.71·A1z + 0.71·L1" means: moving A1z and L1
// together by 0.71 and 0.71 column-norm units leaves the residuals unchanged to first order.
//
// Numerical rank: the number of singular values sigma_k > rank_tolerance * sigma_1 (default 1e-8;
// the scaled J has sigma_1 >= 1; an exact symmetry of the model gives sigma_k ~ 1e-15 sigma_1, so
// 1e-8 separates structural deficiencies from rounding with a wide margin). Directions with
// sigma_k / sigma_1 <= weak_tolerance are reported as poorly identifiable.
//
// Uncertainty: cov = s^2 (J^T J)^-1 with s^2 = |r_w|^2 / (rows - p) (a posteriori; the weights
// cancel for a homogeneous data set) and the a priori prediction cov_0 = (J^T J)^-1 from the
// declared sigmas. The problem is declared identifiable when it has full numerical rank, the fixed
// coordinates remove all six rigid-body freedoms and the predicted standard deviation of every
// exit coordinate and initial length is at most max_noise_amplification times the declared
// encoder noise (default 200: 20 mm at 0.1 mm; a direction that is an exact symmetry of noise-free
// data is only broken by the noise itself and gives amplifications of 1e3 - 1e5).
//
// Level poses: when every pose has the same orientation Q (all R_j = I in particular), "rotate
// every pose by Q' and move every A_i by (Q' - I) Q b_i" leaves every cable vector A_i - B_ij, hence
// every length (M1 and M2: the pulley depends on B_i - A_i only), exactly unchanged: 3 exact null
// directions (pose orientations against exit points) on top of the rigid-body freedoms. With the
// 6 fixed coordinates, M1 keeps 3 of them (6 gauge + 3 - 6), M2/M3 keep 1 (their gauge is only the
// 3 translations and the yaw: 4 + 3 - 6). Data with level poses only are therefore not
// identifiable, and an initial guess with R_j = I always shows these directions: the analysis
// before solving describes the guess; the verdict that counts is the one at the solution.

#include <string>
#include <utility>
#include <vector>

#include "cdpr/calibration/calibration_problem.hpp"

namespace cdpr::calibration {

struct IdentifiabilityOptions {
  double rank_tolerance = 1e-8;     // sigma_k / sigma_1 at or below: numerically zero
  double weak_tolerance = 1e-4;     // sigma_k / sigma_1 at or below: poorly identifiable
  double max_noise_amplification = 200.0;  // a priori std of A_i, L_i,0 / length_sigma above:
                                           // not identifiable
  double component_threshold = 0.1; // smallest |component| listed in a direction
  int max_components = 6;           // components listed per direction
  int max_directions = 6;           // directions listed (null space first, then the weakest)
};


// A parameter combination along a right singular vector.
struct ParameterCombination {
  double singular_value = 0.0;      // sigma_k of the scaled Jacobian
  double relative = 0.0;            // sigma_k / sigma_1
  bool null_space = false;          // relative <= rank_tolerance
  std::vector<std::pair<std::string, double>> components;  // largest components, names "A3y" ...
  std::string text;                 // "0.71·A1z + 0.71·L1"
};

struct ParameterUncertainty {
  double variance_factor = 0.0;     // s^2 = |r_w|^2 / dof (1 when the sigmas are right)
  int degrees_of_freedom = 0;       // rows - parameters
  Eigen::VectorXd std;              // a posteriori std of every free parameter [m, rad, kg, kg·m]
  Eigen::VectorXd predicted_std;    // a priori std (declared sigmas)
  CablePoints exit_point_std = CablePoints::Zero();     // [m] 0 for fixed coordinates
  CableVector initial_length_std = CableVector::Zero(); // [m]
  std::vector<Vec6> pose_std;       // [m, rad] x, y, z, roll, pitch, yaw (small rotations)
};

struct IdentifiabilityReport {
  int parameter_count = 0;
  int residual_count = 0;
  int rank = 0;
  Eigen::VectorXd singular_values;  // of the scaled Jacobian, descending
  double condition_number = 0.0;    // sigma_1 / sigma_min (inf when sigma_min = 0)
  int rigid_body_freedoms_removed = 0;  // by the fixed coordinates, of 6
  std::vector<ParameterCombination> directions;  // null space and weakest directions
  std::vector<std::string> unused_parameters;    // columns of zero norm
  double max_predicted_exit_std = 0.0;    // [m]
  double max_predicted_length_std = 0.0;  // [m]
  bool identifiable = false;
  std::vector<std::string> warnings;
  std::vector<std::string> recommendations;
  ParameterUncertainty uncertainty;
};

// Analysis of `problem` at `state` (the Jacobian is the analytic one).
[[nodiscard]] IdentifiabilityReport analyse_identifiability(
    CalibrationProblem& problem, const CalibrationState& state,
    const IdentifiabilityOptions& options = {});

}  // namespace cdpr::calibration
