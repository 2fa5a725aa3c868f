// Static equilibrium of the simulated cell and the winch reference (static_equilibrium.hpp).
#include "cdpr/plant/static_equilibrium.hpp"

#include <gtest/gtest.h>

#include <random>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "plant_test_cells.hpp"

namespace cdpr {
namespace {

using plant_test::plant_cell;

Pose random_inner_pose(const CellModel& cell, std::mt19937& rng) {
  Vec6 xyz_rpy;
  for (int k = 0; k < 3; ++k) {
    const double lo = cell.workspace.min(k);
    const double hi = cell.workspace.max(k);
    const double margin = 0.25 * (hi - lo);
    xyz_rpy(k) = std::uniform_real_distribution<double>(lo + margin, hi - margin)(rng);
  }
  for (int k = 3; k < 6; ++k) {
    xyz_rpy(k) = std::uniform_real_distribution<double>(-0.03, 0.03)(rng);
  }
  return pose_from_xyz_rpy(xyz_rpy);
}

class StaticEquilibrium : public ::testing::TestWithParam<const char*> {};

TEST_P(StaticEquilibrium, MinimumNormTensionsBalanceGravityAndReproduceThemElastically) {
  const CellModel& cell = plant_cell(GetParam());
  std::mt19937 rng(7);
  int balanced = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Pose pose = random_inner_pose(cell, rng);
    CableGeometry g;
    g.reset(cell);
    ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, g), GeometryStatus::kOk);
    CableVector t;
    if (minimum_norm_tensions(g, pose, cell.platform, cell.calibration_tensions, t) !=
        EquilibriumStatus::kOk) {
      continue;
    }
    EquilibriumState eq;
    ASSERT_EQ(equilibrium(cell, cell.kinematic_model, pose, cell.platform, t, eq),
              EquilibriumStatus::kOk);
    ++balanced;
    // Independent check: the elastic model gives back the tensions at these unstrained lengths.
    const CableVector back = elastic_tensions(cell, eq.length, eq.unstrained_length);
    EXPECT_LT((back - t).cwiseAbs().maxCoeff(), 1e-6);
    // Winch reference: s = s_home - (r_w/N)(q - q_home).
    const CableVector s_home = home_unstrained_lengths(cell, cell.kinematic_model);
    for (int i = 0; i < kCableCount; ++i) {
      const double rho = cell.drives[static_cast<std::size_t>(i)].length_per_radian();
      EXPECT_NEAR(eq.unstrained_length(i),
                  s_home(i) - rho * (eq.motor_angles(i) - cell.home_motor_angles(i)), 1e-12);
      EXPECT_NEAR(eq.holding_torque(i), rho * t(i), 1e-12);
    }
    EXPECT_LT(eq.residual.norm(), 1e-6);
  }
  EXPECT_GE(balanced, 15);
}

TEST_P(StaticEquilibrium, CalibrationTensionsAtHomeGiveTheHomeMotorAngles) {
  const CellModel& cell = plant_cell(GetParam());
  EquilibriumState eq;
  EquilibriumOptions loose;
  loose.force_tolerance = 1e9;
  loose.moment_tolerance = 1e9;
  ASSERT_EQ(equilibrium(cell, cell.kinematic_model, cell.home, cell.platform,
                        cell.calibration_tensions, eq, loose),
            EquilibriumStatus::kOk);
  EXPECT_LT((eq.motor_angles - cell.home_motor_angles).cwiseAbs().maxCoeff(), 1e-9);
}

TEST_P(StaticEquilibrium, ReportsUnbalancedAndNegativeTensions) {
  const CellModel& cell = plant_cell(GetParam());
  EquilibriumState eq;
  EXPECT_EQ(equilibrium(cell, cell.kinematic_model, cell.home, cell.platform,
                        2.0 * cell.calibration_tensions, eq),
            EquilibriumStatus::kNotBalanced);
  EXPECT_GT(eq.residual.norm(), 1.0);
  CableVector t = cell.calibration_tensions;
  t(3) = -1.0;
  EXPECT_EQ(equilibrium(cell, cell.kinematic_model, cell.home, cell.platform, t, eq),
            EquilibriumStatus::kNegativeTension);
}

INSTANTIATE_TEST_SUITE_P(Cells, StaticEquilibrium, ::testing::Values("romp", "rowc"));

}  // namespace
}  // namespace cdpr
