#include "cdpr/calibration/calibration_simulation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "calibration_test_cell.hpp"
#include "cdpr/model/platform_dynamics.hpp"

namespace cdpr::calibration {
namespace {

TEST(CalibrationSimulation, SeedProtocolHasTheSeedsGuessAndTrueFixedCoordinates) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions so;
  const SelfCalibrationData data = simulate_self_calibration(cell, so);
  ASSERT_EQ(data.poses.size(), 30u);
  const CablePoints a0 = seed_initial_exit_points();
  for (int i = 0; i < kCableCount; ++i) {
    for (int k = 0; k < 3; ++k) {
      const bool fixed = std::find(so.fixed.begin(), so.fixed.end(), ExitCoordinate{i, k}) != so.fixed.end();
      EXPECT_DOUBLE_EQ(data.initial.exit_points(k, i), fixed ? cell.exit_points(k, i) : a0(k, i));
    }
  }
  EXPECT_DOUBLE_EQ(data.initial.initial_lengths(0), 4.0);
  EXPECT_TRUE(data.poses[0].delta_lengths.isZero());
  for (std::size_t j = 0; j < 30; ++j) {
    const double offset = (data.initial.poses[j].position - data.truth->poses[j].position).norm();
    EXPECT_LE(offset, 0.2 + 1e-12);
    EXPECT_TRUE(data.truth->poses[j].rotation.isIdentity(0.0));
  }
}

TEST(CalibrationSimulation, TensionsBalanceGravity) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions so;
  so.orientation_amplitude = 0.2;
  const SelfCalibrationData data = simulate_self_calibration(cell, so);
  CableGeometry g;
  g.reset(cell);
  for (std::size_t j = 0; j < data.poses.size(); ++j) {
    ASSERT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, data.truth->poses[j], g),
              GeometryStatus::kOk);
    PlatformDynamics dyn;
    compute_platform_dynamics(cell.platform, data.truth->poses[j], Twist::Zero(), dyn);
    const Wrench residual = g.W * *data.poses[j].tensions + dyn.gravity;
    EXPECT_LT(residual.norm(), 1e-6);
    EXPECT_GT(data.poses[j].tensions->minCoeff(), 0.0);
  }
}

TEST(CalibrationSimulation, EncoderNoiseHasTheRequestedSigma) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions clean, noisy;
  noisy.encoder_noise = 1e-4;
  noisy.pose_set = clean.pose_set = PoseSet::kRandom;
  noisy.random_pose_count = clean.random_pose_count = 200;
  const auto a = simulate_self_calibration(cell, clean);
  const auto b = simulate_self_calibration(cell, noisy);
  double sum2 = 0.0;
  for (std::size_t j = 0; j < a.poses.size(); ++j) {
    sum2 += (b.poses[j].delta_lengths - a.poses[j].delta_lengths).squaredNorm();
  }
  const double sigma = std::sqrt(sum2 / (8.0 * a.poses.size()));
  EXPECT_NEAR(sigma, 1e-4, 1e-5);
  // Random poses stay inside the workspace box minus the margin.
  for (const auto& pose : a.truth->poses) {
    EXPECT_TRUE((pose.position.array() >= cell.workspace.min.array() + 0.3 - 1e-12).all());
    EXPECT_TRUE((pose.position.array() <= cell.workspace.max.array() - 0.3 + 1e-12).all());
  }
}

}  // namespace
}  // namespace cdpr::calibration
