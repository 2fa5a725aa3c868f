#pragma once
// The data of one self-calibration problem (docs/design/calibration.md "Self-calibration"): measured cable-length changes (and
// optionally tensions) at n static poses, the initial guess, the fixed exit coordinates and, for
// simulated data, the truth. Plain structs: the cdpr tool reads and writes them as JSON.

#include <optional>
#include <string>
#include <vector>

#include "cdpr/calibration/calibration_parameters.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr::calibration {

// Exit points, initial lengths and poses: the geometry the calibration estimates.
struct CalibrationGeometry {
  CablePoints exit_points = CablePoints::Zero();      // [m] A_i, F_b
  CableVector initial_lengths = CableVector::Zero();  // [m] L_i,0 at the first pose (M2/M3: with arc)
  std::vector<Pose> poses;                            // X_j
};

// Everything the solver estimates: the geometry and, when estimated, the platform's mass
// properties (used by the static-equilibrium residuals).
struct CalibrationState {
  CalibrationGeometry geometry;
  double mass = 0.0;                        // [kg] platform mass
  Vec3 first_moment_platform = Vec3::Zero();  // [kg·m] m s_p in F_p
};

struct PoseMeasurement {
  CableVector delta_lengths = CableVector::Zero();  // [m] dl_ij = (r_w/N) dq_ij, relative to pose 1
  std::optional<CableVector> tensions;              // [N] measured t_ij
};

struct SelfCalibrationData {
  CalibrationModel model = CalibrationModel::kM2;   // model that generated the data (informational)
  std::vector<PoseMeasurement> poses;
  CalibrationGeometry initial;                      // initial guess; fixed coordinates keep its values
  std::vector<ExitCoordinate> fixed = default_fixed_coordinates();
  std::optional<CalibrationGeometry> truth;         // simulated data only
};

// Residual count condition (docs/design/calibration.md "Self-calibration"): rows >= unknowns, rows = 8 n (+ 6 per pose with
// tensions when the equilibrium is used), unknowns = (24 - fixed) + 8 + 6 n (+ 4 mass properties).
// With 6 fixed coordinates and lengths only: 8 n >= 26 + 6 n, n >= 13.
[[nodiscard]] int minimum_pose_count(int fixed_count, bool equilibrium, bool estimate_mass);

// Checks sizes, finiteness and the count condition; throws std::invalid_argument whose message
// names the field ("poses[4].delta_lengths[2] = nan", "initial.poses: 12 entries, expected 30").
// `use_tensions` / `model == kM3` require tensions at every pose.
void validate(const SelfCalibrationData& data, CalibrationModel model, bool use_tensions,
              bool estimate_mass);

// Seed protocol (docs/design/calibration.md "The seed's protocol"): the initial guess A_0 of the exit points of ROMP [m] ...
[[nodiscard]] CablePoints seed_initial_exit_points();
// ... and the 30 level poses (platform centre [m], zero orientation).
[[nodiscard]] std::vector<Vec3> seed_pose_positions();
inline constexpr double kSeedInitialLength = 4.0;     // [m] L_0 of the seed's initial guess
inline constexpr double kSeedPoseGuessError = 0.200;  // [m] largest position error of the guess

// Errors of an estimate against the truth (simulated data).
struct GeometryErrors {
  CableVector exit_point_error = CableVector::Zero();  // [m] |A_i - A_i,true|
  double max_exit_point_error = 0.0;                   // [m]
  CableVector initial_length_error = CableVector::Zero();  // [m] L_i,0 - L_i,0,true
  double max_initial_length_error = 0.0;               // [m] max |.|
  double max_pose_position_error = 0.0;                // [m]
  double max_pose_orientation_error = 0.0;             // [rad] angle of R R_true^T
};
[[nodiscard]] GeometryErrors geometry_errors(const CalibrationGeometry& estimate,
                                             const CalibrationGeometry& truth);

}  // namespace cdpr::calibration
