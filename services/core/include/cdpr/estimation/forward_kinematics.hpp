#pragma once
// Forward kinematics (docs/design/model.md "Forward kinematics"): the platform pose from measured cable lengths,
//   min_X  sum_i w_i (l_i(X) - l_i,geom)^2
// by Levenberg–Marquardt with the analytic Jacobian dl/d(dp, dphi) = -W^T (increments
// X <- (p + dp, exp([dphi]x) R)), with IGM I or II. Warm start from the previous solution, cold
// start from a guess (the setpoint) or the home pose.
//
// Elastic correction (optional, from measured tensions): the encoder lengths l_enc (from the motor
// angles, calibrated at home under the calibration tensions t_cal) miss the elastic elongation
//   dl_E(l, t) = (l + L_WA)(t - t_cal) / (E S)          (cable_elasticity.hpp elastic_elongations)
// of the cables, so the geometric length is l = l_enc + dl_E(l, t). Because dl_E is linear in l the
// solver uses the exact residual c_i l_i(X) - d_i - l_enc,i with c_i = 1 - (t_i - t_cal,i)/(E S)_i
// and d_i = L_WA,i (t_i - t_cal,i)/(E S)_i (no approximation of l by l_enc).
// (The textbook form says "l_meas minus the elongation"; with the encoder convention above the geometric
// length is the encoder length PLUS the elongation: a cable pulled harder than at calibration is
// longer for the same motor angle. The test proves the sign on stretched-cable lengths.)
// Cables whose measured tension is below the slack threshold are excluded (a slack cable's length
// is not its geometric length); at least six cables must remain.
//
// Per-solve cost: one IGM and one 6x6 Cholesky per iteration; fixed-size, allocation-free.

#include <cstdint>
#include <optional>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

enum class ForwardKinematicsStatus {
  kConverged,
  kConvergedSlackExcluded,  // converged without the cables listed in excluded_cables
  kNoConvergence,           // iteration limit reached (pose = best iterate)
  kSingular,                // J^T J singular at the solution: the pose is not determined
  kTooFewCables,            // fewer than six cables left after exclusions
  kGeometryFailure,         // the IGM failed at the starting pose
};

struct ForwardKinematicsOptions {
  KinematicModel model = KinematicModel::kPulleys;
  int max_iterations = 100;
  double step_tolerance = 1e-12;       // [m, rad] converged when |dX| below this
  double residual_tolerance = 1e-12;   // [m] converged when the RMS residual is below this
  double initial_damping = 1e-6;       // LM damping mu relative to max diag(J^T J)
  double singular_rcond = 1e-10;       // min/max squared Cholesky pivot of J^T J below: singular
  bool elastic_correction = true;      // use tensions when the input has them
  double slack_tension = 0.0;          // [N] cables below are excluded (tensions given)

  // model = cell.kinematic_model, slack_tension = cell.tension.slack_alarm.
  [[nodiscard]] static ForwardKinematicsOptions from_cell(const CellModel& cell);
};

struct ForwardKinematicsInput {
  CableVector lengths = CableVector::Zero();  // [m] measured (encoder) lengths A_i -> B_i
  std::optional<CableVector> tensions;        // [N] measured tensions (elastic correction, slack)
  std::optional<Pose> guess;                  // starting pose; default: previous solution or home
  std::uint32_t excluded_cables = 0;          // bit i-1: ignore cable i (e.g. broken)
};

struct ForwardKinematicsOutput {
  Pose pose;                                  // solution (or best iterate)
  double residual = 0.0;                      // [m] RMS of the length residuals of the used cables
  CableVector residuals = CableVector::Zero();  // [m] l_i(X) - l_i,geom (0 for excluded cables)
  CableVector geometric_lengths = CableVector::Zero();  // [m] l_i(X) at the solution
  int iterations = 0;
  std::uint32_t excluded_cables = 0;          // bit i-1: cable i not used
  ForwardKinematicsStatus status = ForwardKinematicsStatus::kNoConvergence;
  [[nodiscard]] bool converged() const {
    return status == ForwardKinematicsStatus::kConverged ||
           status == ForwardKinematicsStatus::kConvergedSlackExcluded;
  }
};

class ForwardKinematics {
 public:
  ForwardKinematics(const CellModel& cell, const ForwardKinematicsOptions& options);
  explicit ForwardKinematics(const CellModel& cell)
      : ForwardKinematics(cell, ForwardKinematicsOptions::from_cell(cell)) {}

  // Solves for the pose; a converged solution becomes the next warm start. Never throws.
  [[nodiscard]] ForwardKinematicsStatus solve(const ForwardKinematicsInput& input,
                                              ForwardKinematicsOutput& output);
  // Forget the warm start (next solve starts from the guess or the home pose).
  void reset();
  // Sets the warm start explicitly.
  void set_warm_start(const Pose& pose);

  [[nodiscard]] const ForwardKinematicsOptions& options() const { return options_; }

 private:
  // Residual and Jacobian rows at `geometry`; returns 1/2 |r|^2.
  double evaluate(const CableGeometry& geometry, CableVector& r) const;

  const CellModel* cell_;  // not owned: must outlive the solver
  ForwardKinematicsOptions options_;
  CableGeometry geometry_[2];  // current iterate and trial step, swapped by index
  int current_ = 0;
  CableVector weight_ = CableVector::Ones();   // 1 used, 0 excluded
  CableVector scale_ = CableVector::Ones();    // c_i
  CableVector target_ = CableVector::Zero();   // l_enc,i + d_i
  Pose warm_start_;
  bool has_warm_start_ = false;
};

[[nodiscard]] const char* to_string(ForwardKinematicsStatus status);

}  // namespace cdpr
