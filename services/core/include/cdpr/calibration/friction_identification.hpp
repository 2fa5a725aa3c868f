#pragma once
// Friction identification, model A of the seed (appendix B): from (speed, torque) samples of a
// constant-velocity sweep of one motor in both directions without the platform, least squares on
//   tau = F_c sign(qdot) + F_v qdot (+ tau_0 when fit_offset: a constant load torque),
// with the fit quality (R^2, residual RMS).

#include <array>
#include <vector>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::calibration {

struct FrictionSample {
  double speed = 0.0;   // [rad/s] motor speed, constant during the sample
  double torque = 0.0;  // [N·m] motor torque that holds that speed
};

struct FrictionFitOptions {
  double min_speed = 1e-3;  // [rad/s] samples slower than this are ignored (sign undefined)
  bool fit_offset = false;  // also fit a constant torque tau_0 (a load on the winch)
};

struct FrictionFit {
  double coulomb = 0.0;        // [N·m] F_c
  double viscous = 0.0;        // [N·m·s/rad] F_v
  double offset = 0.0;         // [N·m] tau_0 (0 unless fit_offset)
  double r_squared = 0.0;      // 1 - SS_res / SS_tot of the torques
  double residual_rms = 0.0;   // [N·m]
  int sample_count = 0;        // samples used
};

// Throws std::invalid_argument naming `field` when fewer than 2 samples per direction remain or
// a sample is not finite.
[[nodiscard]] FrictionFit fit_friction(const std::vector<FrictionSample>& samples,
                                       const FrictionFitOptions& options = {},
                                       const std::string& field = "samples");

struct FrictionSweepOptions {
  std::vector<double> speeds = {2, 5, 10, 20, 40, 60, 80, 100, 150, 200};  // [rad/s], both signs
  int samples_per_speed = 5;
  double torque_noise = 0.0;   // [N·m] sigma
  double load_torque = 0.0;    // [N·m] constant torque (e.g. a cable pre-tension), 0 by default
  unsigned seed = 1;
};

// Simulated sweep of every motor from the cell's F_c, F_v (tests, studies).
[[nodiscard]] std::array<std::vector<FrictionSample>, kCableCount> simulate_friction_sweep(
    const CellModel& cell, const FrictionSweepOptions& options = {});

}  // namespace cdpr::calibration
