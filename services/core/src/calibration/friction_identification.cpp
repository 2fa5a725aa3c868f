#include "cdpr/calibration/friction_identification.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <stdexcept>

namespace cdpr::calibration {

FrictionFit fit_friction(const std::vector<FrictionSample>& samples,
                         const FrictionFitOptions& options, const std::string& field) {
  int positive = 0;
  int negative = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!std::isfinite(samples[k].speed) || !std::isfinite(samples[k].torque)) {
      throw std::invalid_argument(field + "[" + std::to_string(k) + "]: speed and torque must be finite");
    }
    if (samples[k].speed >= options.min_speed) ++positive;
    if (samples[k].speed <= -options.min_speed) ++negative;
  }
  if (positive < 2 || negative < 2) {
    throw std::invalid_argument(field + ": " + std::to_string(positive) + " samples with positive and " +
                                std::to_string(negative) + " with negative speed above " +
                                std::to_string(options.min_speed) +
                                " rad/s, expected at least 2 in each direction");
  }
  const int n = positive + negative;
  const int cols = options.fit_offset ? 3 : 2;
  Eigen::MatrixXd A(n, cols);
  Eigen::VectorXd b(n);
  int row = 0;
  for (const auto& s : samples) {
    if (std::abs(s.speed) < options.min_speed) continue;
    A(row, 0) = s.speed > 0 ? 1.0 : -1.0;
    A(row, 1) = s.speed;
    if (options.fit_offset) A(row, 2) = 1.0;
    b(row) = s.torque;
    ++row;
  }
  // Column-scaled QR: speeds are O(100) rad/s, signs O(1).
  const Eigen::VectorXd scale = A.colwise().norm().cwiseInverse().transpose();
  const Eigen::VectorXd xs = (A * scale.asDiagonal()).colPivHouseholderQr().solve(b);
  const Eigen::VectorXd x = scale.cwiseProduct(xs);
  FrictionFit fit;
  fit.coulomb = x(0);
  fit.viscous = x(1);
  fit.offset = options.fit_offset ? x(2) : 0.0;
  const Eigen::VectorXd residual = A * x - b;
  const double ss_res = residual.squaredNorm();
  const double ss_tot = (b.array() - b.mean()).square().sum();
  fit.r_squared = ss_tot > 0.0 ? 1.0 - ss_res / ss_tot : 1.0;
  fit.residual_rms = std::sqrt(ss_res / n);
  fit.sample_count = n;
  return fit;
}

std::array<std::vector<FrictionSample>, kCableCount> simulate_friction_sweep(
    const CellModel& cell, const FrictionSweepOptions& options) {
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::array<std::vector<FrictionSample>, kCableCount> out;
  for (int i = 0; i < kCableCount; ++i) {
    const auto& drive = cell.drives[static_cast<std::size_t>(i)];
    for (const double sign : {1.0, -1.0}) {
      for (const double v : options.speeds) {
        for (int k = 0; k < options.samples_per_speed; ++k) {
          const double speed = sign * v;
          const double torque = drive.coulomb_friction * sign + drive.viscous_friction * speed +
                                options.load_torque + options.torque_noise * noise(rng);
          out[static_cast<std::size_t>(i)].push_back({speed, torque});
        }
      }
    }
  }
  return out;
}

}  // namespace cdpr::calibration
