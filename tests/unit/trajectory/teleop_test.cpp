#include "cdpr/trajectory/teleop.hpp"

#include <gtest/gtest.h>

#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

TEST(Teleop, TracksTheCommandWithJerkLimitedVelocity) {
  const CellModel& cell = test::cell("romp");
  const TeleopOptions options = TeleopOptions::from_cell(cell, 0.25);
  const BoxWorkspaceChecker checker(cell);
  TeleopGenerator gen(options, &checker);
  gen.reset(cell.home);
  TeleopInput in;
  in.command(0) = 1.0;
  in.dead_man = true;
  TeleopOutput out;
  const double dt = 0.002;
  double prev_v = 0.0;
  double prev_a = 0.0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(gen.update(in, dt, out), TeleopStatus::kTracking);
    ASSERT_LE(std::abs(out.acceleration(0)), options.max_acceleration(0) * (1 + 1e-9));
    ASSERT_LE(std::abs(out.twist(0) - prev_v), options.max_acceleration(0) * dt * (1 + 1e-9));
    ASSERT_LE(std::abs(out.acceleration(0) - prev_a), options.max_jerk(0) * dt * (1 + 1e-9));
    prev_v = out.twist(0);
    prev_a = out.acceleration(0);
  }
  EXPECT_NEAR(out.twist(0), 0.25, 1e-12);  // 0.25 of 1 m/s
  EXPECT_NEAR(out.twist.tail<5>().norm(), 0.0, 1e-15);
  // Dead-man released: decelerates to rest.
  in.dead_man = false;
  TeleopStatus st = TeleopStatus::kTracking;
  for (int k = 0; k < 1000; ++k) st = gen.update(in, dt, out);
  EXPECT_EQ(st, TeleopStatus::kDeadManReleased);
  EXPECT_TRUE(gen.at_rest());
}

TEST(Teleop, StaleCommandDeceleratesAndWorkspaceClips) {
  const CellModel& cell = test::cell("romp");
  const BoxWorkspaceChecker checker(cell);
  TeleopGenerator gen(TeleopOptions::from_cell(cell, 0.5), &checker);
  gen.reset(cell.home);
  TeleopInput in;
  in.command(0) = 1.0;
  in.dead_man = true;
  TeleopOutput out;
  bool clipped = false;
  for (int k = 0; k < 5000; ++k) {  // 10 s towards +x at 0.5 m/s: the box ends at x = 1
    clipped = gen.update(in, 0.002, out) == TeleopStatus::kClipped || clipped;
    ASSERT_LE(out.pose.position.x(), cell.workspace.max.x() + 1e-9);
  }
  EXPECT_TRUE(clipped);
  EXPECT_GT(out.pose.position.x(), 0.9);
  EXPECT_TRUE(gen.at_rest());
  // Moving back away from the boundary is allowed.
  in.command(0) = -1.0;
  EXPECT_EQ(gen.update(in, 0.002, out), TeleopStatus::kTracking);
  in.command_age = 0.5;  // stale
  EXPECT_EQ(gen.update(in, 0.002, out), TeleopStatus::kStale);
  in.command(1) = std::nan("");
  EXPECT_EQ(gen.update(in, 0.002, out), TeleopStatus::kInvalidCommand);
}

}  // namespace
}  // namespace cdpr

// Per-cycle calls with Eigen's allocation guard (the libraries are compiled with
// EIGEN_RUNTIME_NO_MALLOC): teleop update with the box checker, trajectory sampling with the
// cursor, Cartesian stop sampling. They also use no growing std containers.
#include "cdpr/trajectory/program_loader.hpp"
#include "cdpr/trajectory/stop_profile.hpp"

namespace cdpr {
namespace {

TEST(PerCycle, NoAllocationInTheHotPath) {
  const CellModel& cell = test::cell("romp");
  const BoxWorkspaceChecker checker(cell);
  TeleopGenerator gen(TeleopOptions::from_cell(cell), &checker);
  gen.reset(cell.home);
  TeleopInput in;
  in.command << 0.5, -0.2, 0.1, 0.0, 0.0, 0.3;
  in.dead_man = true;
  TeleopOutput out;
  const LoadedProgram p = load_gcode_program("G1 X100 F6000\nG2 X200 Y-20 R100\n", "p", cell);
  ASSERT_TRUE(p.ok());
  TrajectoryCursor cursor(*p.trajectory);
  TrajectorySample s;
  CartesianStop stop;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 1000; ++k) {
    (void)gen.update(in, 0.002, out);
    (void)cursor.advance(0.002 * k, s);
  }
  const StopStatus st = stop.plan(s, cell.stop, cell.motion);
  TrajectorySample stopped;
  stop.sample(0.1, stopped);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(st, StopStatus::kOk);
  EXPECT_GT(out.twist.head<3>().norm(), 0.0);
}

}  // namespace
}  // namespace cdpr
