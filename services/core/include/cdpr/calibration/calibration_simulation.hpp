#pragma once
// Simulated self-calibration data for studies and tests (issue 8 "Data simulation"): the seed's
// protocol (30 level poses, its initial guess) and variants (random orientations, random poses,
// encoder and tension noise) generated from a cell and a model.
//
// Truth: the cell's exit points and anchors. Static tensions at each pose: the solution of
// W t = -w_g closest to reference_tension (t = t_ref 1 + W^+ (-w_g - W t_ref 1)), W of the data's
// model. L_i,0 = l_i at the first pose; dl_ij = l_ij - l_i1 (M1, M2), and for M3
// dl_ij = l_ij - r_ij - l_i1 with the elongation r_ij = (l_ij + L_WA)(t_ij - t_i1)/(E S).
// Noise: N(0, encoder_noise) on every dl_ij (the first pose included: the reading noise of the
// reference pose is equivalent to an offset of L_i,0), N(0, tension_noise) on every tension.
// Initial guess: the seed's A_0 (ROMP) unless given, every fixed coordinate at its true value (the
// fixed coordinates define the frame: they are measured, not guessed), L_i,0 = 4 m, poses at the
// true position plus a random offset of length uniform in [0, pose_guess_error] and R = I.

#include <optional>

#include "cdpr/calibration/calibration_data.hpp"
#include "cdpr/model/cable_geometry.hpp"

namespace cdpr::calibration {

enum class PoseSet {
  kSeed,    // the seed's 30 positions (docs/design/calibration.md "The seed's protocol")
  kRandom,  // random_pose_count positions uniform in the workspace box minus random_margin
};

struct CalibrationSimulationOptions {
  CalibrationModel model = CalibrationModel::kM2;
  PoseSet pose_set = PoseSet::kSeed;
  int random_pose_count = 30;
  double random_margin = 0.3;           // [m] from the faces of the cell's workspace box
  double orientation_amplitude = 0.0;   // [rad] roll, pitch, yaw uniform in [-a, a] (0: level)
  double encoder_noise = 0.0;           // [m] sigma on dl
  double tension_noise = 0.0;           // [N] sigma on t
  unsigned seed = 1;
  std::vector<ExitCoordinate> fixed = default_fixed_coordinates();
  std::optional<CablePoints> initial_exit_points;  // default: seed_initial_exit_points()
  double initial_length = kSeedInitialLength;      // [m]
  double pose_guess_error = kSeedPoseGuessError;   // [m]
  double reference_tension = 0.0;       // [N] 0: the middle of the cell's planning tensions
  bool include_tensions = true;         // write the (noisy) tensions into the data
  std::optional<MassProperties> platform;  // default: the cell's platform
};

// Throws std::invalid_argument when a pose puts an anchor inside a sheave or a cable at zero length.
[[nodiscard]] SelfCalibrationData simulate_self_calibration(const CellModel& cell,
                                                            const CalibrationSimulationOptions& options);

// Static tensions for the geometry `geometry` (W filled) under the gravity wrench `gravity_wrench`:
// the solution of W t = -w_g closest to reference [N] in the least-squares sense.
[[nodiscard]] CableVector static_tensions(const CableGeometry& geometry,
                                          const Wrench& gravity_wrench, double reference);

}  // namespace cdpr::calibration
