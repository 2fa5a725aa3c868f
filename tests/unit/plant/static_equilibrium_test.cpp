// Static equilibrium of the simulated cell and the winch reference (static_equilibrium.hpp).
#include "cdpr/plant/static_equilibrium.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/pose.hpp"
#include "cdpr/plant/plant.hpp"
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

// The minimum-norm tensions around the calibration tensions that hold the empty platform at
// `pose`; false when one of them would be negative (or the IGM fails).
bool platform_tensions(const CellModel& cell, const Pose& pose, CableVector& tensions) {
  CableGeometry g;
  g.reset(cell);
  if (compute_cable_geometry(cell, cell.kinematic_model, pose, g) != GeometryStatus::kOk) return false;
  return minimum_norm_tensions(g, pose, cell.platform, cell.calibration_tensions, tensions) == EquilibriumStatus::kOk;
}

class StaticEquilibrium : public ::testing::TestWithParam<const char*> {};

TEST_P(StaticEquilibrium, MinimumNormTensionsBalanceGravityAndReproduceThemElastically) {
  const CellModel& cell = plant_cell(GetParam());
  std::mt19937 rng(7);
  int balanced = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Pose pose = random_inner_pose(cell, rng);
    CableVector t;
    if (!platform_tensions(cell, pose, t)) continue;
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

TEST_P(StaticEquilibrium, RigidMotorAnglesAtHomeAreTheHomeMotorAngles) {
  const CellModel& cell = plant_cell(GetParam());
  EXPECT_LT((rigid_motor_angles(cell, cell.kinematic_model, cell.home) - cell.home_motor_angles).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST_P(StaticEquilibrium, EquilibriumAtMotorAnglesFindsThePoseOfAKnownEquilibrium) {
  // Round trip: the motor angles of an equilibrium at a pose (equilibrium()) give that pose and
  // those tensions back, from a guess 5 mm and 0.01 rad away.
  const CellModel& cell = plant_cell(GetParam());
  std::mt19937 rng(11);
  int solved = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Pose pose = random_inner_pose(cell, rng);
    CableVector t;
    if (!platform_tensions(cell, pose, t)) continue;
    EquilibriumState eq;
    ASSERT_EQ(equilibrium(cell, cell.kinematic_model, pose, cell.platform, t, eq), EquilibriumStatus::kOk);
    Vec6 offset;
    offset << 0.005, -0.004, 0.003, 0.01, -0.01, 0.005;
    EquilibriumState found;
    ASSERT_EQ(equilibrium_at_motor_angles(cell, cell.kinematic_model, eq.motor_angles, cell.platform,
                                          apply_increment(pose, offset), found),
              EquilibriumStatus::kOk)
        << "residual " << found.residual.transpose();
    ++solved;
    EXPECT_LT((found.pose.position - pose.position).norm(), 1e-7) << "[m]";
    EXPECT_LT(rotation_log(found.pose.rotation * pose.rotation.transpose()).norm(), 1e-7) << "[rad]";
    EXPECT_LT((found.tension - t).cwiseAbs().maxCoeff(), 1e-3) << "[N]";
    EXPECT_EQ(found.motor_angles, eq.motor_angles);
  }
  EXPECT_GE(solved, 7);
}

TEST(StaticEquilibriumRomp, RigidCableMotorAnglesLeaveTheLoadedPlatformSaggedAndAtRest) {
  // ROMP with 249 kg under the platform (MP+M2) at the test trajectory's start A: a controller
  // without elastic compensation holds the rigid-cable motor angles; the elastic cables stretch
  // under the load and the platform rests below A. Checked against the plant's dynamics: braked at
  // that state, the platform stays where it is.
  const CellModel& cell = plant_cell("romp");
  MassProperties plate;
  plate.mass = 249.0;
  plate.center_of_mass = Vec3(0.09, 0.01, -0.3);
  plate.inertia_at_com = box_inertia(plate.mass, Vec3(1.0, 1.0, 0.04));
  const MassProperties body = combine(cell.platform, plate);
  const Pose a = pose_from_xyz_rpy((Vec6() << -0.3, -1.4, 1.0, 0.0, 0.0, 0.0).finished());
  const CableVector q = rigid_motor_angles(cell, cell.kinematic_model, a);
  EquilibriumState sag;
  ASSERT_EQ(equilibrium_at_motor_angles(cell, cell.kinematic_model, q, body, a, sag), EquilibriumStatus::kOk)
      << sag.residual.transpose();
  const Vec3 d = sag.pose.position - a.position;
  std::printf("sag at A for %.0f kg: (%.2f, %.2f, %.2f) mm, tensions %.0f .. %.0f N\n", body.mass, 1e3 * d.x(),
              1e3 * d.y(), 1e3 * d.z(), sag.tension.minCoeff(), sag.tension.maxCoeff());
  EXPECT_LT(d.z(), -0.005) << "[m] the loaded platform sinks on its elastic cables";
  EXPECT_GT(d.z(), -0.10) << "[m]";
  EXPECT_GT(sag.tension.minCoeff(), 0.0);
  // Vertical balance, independently of W: the cables' vertical components carry the weight.
  double lift = 0.0;
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, sag.pose, g), GeometryStatus::kOk);
  for (int i = 0; i < kCableCount; ++i) lift += sag.tension(i) * g.W(2, i);
  EXPECT_NEAR(lift, body.mass * 9.81, 1e-3 * body.mass * 9.81) << "[N]";
  // The plant, braked at that state, stays at rest.
  Plant plant(cell);
  plant.reset(initial_state(sag, plate, true));
  PlantInput braked;
  PlantOutput out;
  for (int k = 0; k < 200; ++k) ASSERT_EQ(plant.step(braked, out), StepResult::kOk);
  EXPECT_LT((plant.pose().position - sag.pose.position).norm(), 1e-5) << "[m] drifted in 0.4 s";
  EXPECT_LT(plant.twist().norm(), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Cells, StaticEquilibrium, ::testing::Values("romp", "rowc"));

}  // namespace
}  // namespace cdpr
