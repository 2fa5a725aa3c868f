#include "cdpr/model/winch_kinematics.hpp"

#include <gtest/gtest.h>

#include "cdpr/model/friction_model.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

TEST(WinchKinematics, RompOneNewtonMetreHoldsSixHundredSixtySevenNewtons) {
  const CellModel& cell = test::cell("romp");
  const CableVector t = tensions_from_torques(cell, CableVector::Ones());
  EXPECT_NEAR(t(0), 666.67, 0.01);
  EXPECT_TRUE(torques_from_tensions(cell, t).isApprox(CableVector::Ones(), 1e-14));
}

TEST(WinchKinematics, MotorAngleIncreasesWhenCableIsWoundIn) {
  const CellModel& cell = test::cell("romp");
  const CableVector home = CableVector::Constant(4.0);
  const CableVector shorter = home.array() - 0.0015;  // 1.5 mm wound in
  const CableVector q = motor_angles_from_lengths(cell, shorter, home);
  EXPECT_NEAR(q(0) - cell.home_motor_angles(0), 0.0015 * 40.0 / 0.06, 1e-12);  // N / r_w
  EXPECT_TRUE(lengths_from_motor_angles(cell, q, home).isApprox(shorter, 1e-14));
}

TEST(WinchKinematics, MotorSpeedsFollowTheCableSpeeds) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, cell.home, g), GeometryStatus::kOk);
  const Twist v = (Twist() << 0.0, 0.4, 0.0, 0.0, 0.0, 0.0).finished();
  const CableVector qdot = motor_speeds_from_twist(cell, g, v);
  // Winding in (qdot > 0) shortens the cable (ldot < 0).
  EXPECT_TRUE(qdot.isApprox(-cable_speeds(g, v).cwiseQuotient(length_per_radian(cell)), 1e-12));
}

TEST(FrictionModel, CoulombPlusViscousWithOptionalSmoothing) {
  const CellModel& cell = test::cell("romp");
  CableVector qdot = CableVector::Zero();
  qdot(0) = 10.0;
  qdot(1) = -10.0;
  const CableVector f = friction_torque(cell, qdot);
  EXPECT_NEAR(f(0), cell.drives[0].coulomb_friction + 10.0 * cell.drives[0].viscous_friction, 1e-15);
  EXPECT_NEAR(f(1), -cell.drives[1].coulomb_friction - 10.0 * cell.drives[1].viscous_friction, 1e-15);
  EXPECT_EQ(f(2), 0.0);
  const CableVector smooth = smoothed_friction_torque(cell, qdot, 0.01);
  EXPECT_NEAR(smooth(0), f(0), 1e-12);
  EXPECT_EQ(smoothed_friction_torque(cell, CableVector::Zero(), 0.5)(0), 0.0);
  CableVector slow = CableVector::Zero();
  slow(0) = 0.05;
  EXPECT_LT(smoothed_friction_torque(cell, slow, 0.5)(0), friction_torque(cell, slow)(0));
}

}  // namespace
}  // namespace cdpr
