#pragma once
// Residuals and analytic Jacobian of the self-calibration (docs/design/calibration.md "Self-calibration").
//
// Length rows, one per cable and pose, weighted by 1 / length_sigma:
//   f_ij = l_model(A_i, X_j) - (L_i,0 + dl_ij)                         (M1: IGM I, M2: IGM II)
//   f_ij = l(1 - c_ij) - L_WA,i c_ij - (L_i,0 + dl_ij),  c_ij = (t_ij - t_1i)/(E S)   (M3)
// i.e. M3 subtracts the elastic elongation r_ij = (l + L_WA)(t_ij - t_1i)/(E S) relative to the
// first pose. Derivatives: dl/d(dp, dphi) = -w_i^T (docs/design/model.md "Wrench matrix and kinematics"), dl/dA_i = +e_i: the swivel frame of
// a pulley translates with A_i (fixed z_i, r_p), so l depends on B_i - A_i only and
// dl/dA_i = -dl/dB_i = e_i for both IGMs (checked by finite differences in the tests).
//
// Optional static-equilibrium rows, 6 per pose with measured tensions (seed's perspective):
//   [ sum t_i e_i + m g ] / force_sigma,   [ sum t_i b_i x e_i + (R MS_p) x g ] / moment_sigma,
// with de_i/dB_i = -G_i, de_i/dA_i = +G_i, G_i = (I - e e^T)/l (points) or
// f f^T / l_c + n n^T / rho (pulleys: n normal to the sheave plane, f = e x n, 1/rho the
// CableGeometry::inverse_swivel_lever). The mass m and first moment MS_p = m s_p (F_p) are known
// (options.platform) or unknowns.
//
// Block structure: the rows of pose j depend on the 6 unknowns of X_j and on the global unknowns
// (free exit coordinates, where row i of the length part touches only A_i, L_i,0, and the mass
// properties). evaluate() returns one pose's rows with its two Jacobian blocks.

#include <vector>

#include <Eigen/Core>

#include "cdpr/calibration/calibration_data.hpp"
#include "cdpr/model/cable_geometry.hpp"

namespace cdpr::calibration {

struct ResidualOptions {
  CalibrationModel model = CalibrationModel::kM2;
  bool use_tensions = false;     // add the static-equilibrium rows at poses with tensions
  bool estimate_mass = false;    // mass and first moment are unknowns (4 more parameters)
  MassProperties platform;       // known (or initial) mass [kg] and centre of mass [m, F_p]
  double length_sigma = 1e-4;    // [m] weight 1/sigma of the length rows (encoder noise)
  double force_sigma = 10.0;     // [N] weight of the force rows (~ sigma_t sqrt(8/3))
  double moment_sigma = 10.0;    // [N·m] weight of the moment rows (~ force_sigma |b|)
};

inline constexpr int kMaxRowsPerPose = kCableCount + 6;

// Rows of one pose: weighted residuals and the two Jacobian blocks (top `rows` rows are valid).
struct PoseResidualBlock {
  int rows = 0;
  Eigen::Matrix<double, kMaxRowsPerPose, 1> residual;            // weighted, dimensionless
  Eigen::MatrixXd global_jacobian;                               // kMaxRowsPerPose x global_count
  Eigen::Matrix<double, kMaxRowsPerPose, 6> pose_jacobian;       // d residual / d[dp; dphi]
};

enum class ResidualStatus { kOk, kGeometryFailure };

// One self-calibration problem: keeps references to `cell` (anchors, pulleys, cables) and `data`
// (measurements); both must outlive it. Not thread-safe (owns work buffers).
class CalibrationProblem {
 public:
  CalibrationProblem(const CellModel& cell, const SelfCalibrationData& data,
                     const std::vector<ExitCoordinate>& fixed, const ResidualOptions& options);

  [[nodiscard]] const ParameterLayout& layout() const { return layout_; }
  [[nodiscard]] const ResidualOptions& options() const { return options_; }
  [[nodiscard]] const SelfCalibrationData& data() const { return *data_; }
  [[nodiscard]] int pose_count() const { return static_cast<int>(data_->poses.size()); }
  [[nodiscard]] int rows_of_pose(int pose) const;
  [[nodiscard]] int residual_count() const { return residual_count_; }

  // The initial guess of the data with the mass properties of the options.
  [[nodiscard]] CalibrationState initial_state() const;

  // Residual rows of pose `pose` at `state`; Jacobian blocks when `with_jacobian`.
  [[nodiscard]] ResidualStatus evaluate(const CalibrationState& state, int pose,
                                        PoseResidualBlock& block, bool with_jacobian);

  // Stacked weighted residuals; unweighted length residuals [m] in `length_residuals` if given.
  [[nodiscard]] ResidualStatus residuals(const CalibrationState& state, Eigen::VectorXd& out,
                                         Eigen::VectorXd* length_residuals = nullptr);
  // Stacked analytic Jacobian (residual_count x total_count).
  [[nodiscard]] ResidualStatus jacobian(const CalibrationState& state, Eigen::MatrixXd& out);
  // Forward-difference Jacobian with step `step` on every parameter (all residuals re-evaluated).
  [[nodiscard]] ResidualStatus finite_difference_jacobian(const CalibrationState& state,
                                                          Eigen::MatrixXd& out, double step = 1e-7);

  // state (+) dx: exit coordinates, lengths and mass properties added, poses by apply_increment.
  [[nodiscard]] CalibrationState apply_step(const CalibrationState& state,
                                            const Eigen::VectorXd& dx) const;

 private:
  const SelfCalibrationData* data_;
  CellModel cell_;  // copy whose exit points follow the state
  ParameterLayout layout_;
  ResidualOptions options_;
  CableGeometry geometry_;
  int residual_count_ = 0;
  std::vector<int> row_offset_;
  PoseResidualBlock scratch_;
};

}  // namespace cdpr::calibration
