// Tests of wrench_feasible_workspace.hpp on ROMP (seed: 2667 N workspace, cable failure).

#include "cdpr/tda/wrench_feasible_workspace.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tda_fixture.hpp"

namespace cdpr {
namespace {

// Points of the ROMP test trajectory A -> B -> C -> D -> E (docs/design/cells.md "Test trajectories"), arc B-C-D sampled.
std::vector<Vec3> romp_trajectory() {
  const Vec3 A(-0.3, -1.4, 1.0), B = A + Vec3(0, 0, 0.2), C = B + Vec3(0.3, 1.4, 0.3);
  const Vec3 D = C + Vec3(0.3, 1.4, -0.3), E = D - Vec3(0, 0, 0.2);
  std::vector<Vec3> points;
  for (int k = 0; k <= 10; ++k) points.push_back(A + (B - A) * k / 10.0);
  // Circle through B, C, D in their vertical plane.
  const Vec3 u = (D - B).normalized(), v = Vec3::UnitZ();
  const Vec3 m = 0.5 * (B + D);
  const double half = 0.5 * (D - B).norm(), h = (C - m).dot(v);
  const double radius = (half * half + h * h) / (2 * h);
  const Vec3 center = C - radius * v;
  const double a0 = std::atan2((B - center).dot(v), (B - center).dot(u));
  const double a1 = std::atan2((D - center).dot(v), (D - center).dot(u));
  for (int k = 0; k <= 40; ++k) {
    const double a = a0 + (a1 - a0) * k / 40.0;
    points.push_back(center + radius * (std::cos(a) * u + std::sin(a) * v));
  }
  for (int k = 0; k <= 10; ++k) points.push_back(D + (E - D) * k / 10.0);
  return points;
}

TEST(WrenchFeasibleWorkspace, RompTrajectoryIsFeasibleAt2667NForEveryLoad) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  StaticCheckOptions check = StaticCheckOptions::from_cell(cell);
  check.t_max = 2667.0;
  for (double mass : {266.0, 366.0, 488.0, 615.0}) {
    check.body.mass = mass;
    for (const Vec3& p : romp_trajectory()) {
      Pose pose;
      pose.position = p;
      FeasibilityResult r;
      EXPECT_EQ(check_pose_feasibility(cell, pose, check, g, r), FeasibilityStatus::kFeasible)
          << mass << " kg at " << p.transpose();
    }
  }
}

TEST(WrenchFeasibleWorkspace, RompWorkspaceIsNonEmptyAroundTheTrajectoryAndShrinksWithoutCable1) {
  const CellModel& cell = test::cell("romp");
  WorkspaceOptions options;
  options.t_max = 2667.0;
  options.step = 0.25;
  const WorkspaceMap full = compute_wrench_feasible_workspace(cell, options);
  options.removed_cable = 1;
  const WorkspaceMap broken = compute_wrench_feasible_workspace(cell, options);
  ASSERT_EQ(full.total(), broken.total());
  EXPECT_GT(full.feasible_count, 0);
  EXPECT_LT(broken.feasible_count, full.feasible_count);
  std::printf("ROMP 2667 N, step 0.25 m: %d of %d points feasible, %d without cable 1\n",
              full.feasible_count, full.total(), broken.feasible_count);
  // Without cable 1 the workspace is a subset of the intact one.
  for (std::size_t k = 0; k < full.cells.size(); ++k) {
    if (broken.cells[k] == WorkspaceCell::kFeasible) {
      EXPECT_EQ(full.cells[k], WorkspaceCell::kFeasible) << k;
    }
  }
  // Every grid point within one step of the trajectory (and inside the box) is feasible.
  int near = 0;
  for (const Vec3& p : romp_trajectory()) {
    const Vec3 rel = (p - full.origin) / full.step;
    const int ix = static_cast<int>(std::lround(rel.x()));
    const int iy = static_cast<int>(std::lround(rel.y()));
    const int iz = static_cast<int>(std::lround(rel.z()));
    if (ix < 0 || iy < 0 || iz < 0 || ix >= full.size[0] || iy >= full.size[1] || iz >= full.size[2]) continue;
    ++near;
    EXPECT_EQ(full.at(ix, iy, iz), WorkspaceCell::kFeasible) << p.transpose();
  }
  EXPECT_GT(near, 10);
}

TEST(WrenchFeasibleWorkspace, HeavierPayloadAndLowerTmaxShrinkIt) {
  const CellModel& cell = test::cell("romp");
  WorkspaceOptions options;
  options.step = 0.3;
  options.t_max = 2667.0;
  const int base = compute_wrench_feasible_workspace(cell, options).feasible_count;
  options.mass = 800.0;
  const int heavy = compute_wrench_feasible_workspace(cell, options).feasible_count;
  options.mass.reset();
  options.t_max = 1000.0;
  const int weak = compute_wrench_feasible_workspace(cell, options).feasible_count;
  EXPECT_LT(heavy, base);
  EXPECT_LT(weak, base);
}

TEST(WrenchFeasibleWorkspace, RejectsBadOptionsWithAMessage) {
  const CellModel& cell = test::cell("rowc");
  WorkspaceOptions options;
  options.step = 0.0;
  try {
    (void)compute_wrench_feasible_workspace(cell, options);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step = 0"), std::string::npos) << e.what();
  }
  options.step = 0.1;
  options.removed_cable = 9;
  EXPECT_THROW((void)compute_wrench_feasible_workspace(cell, options), std::invalid_argument);
}

TEST(StaticCableWrench, BalancesGravityAndTheExternalWrench) {
  MassProperties body;
  body.mass = 10.0;
  body.center_of_mass = Vec3(0.1, 0.0, 0.0);
  Pose pose;
  Wrench w_e = Wrench::Zero();
  w_e(1) = 5.0;
  const Wrench w = static_cable_wrench(body, pose, w_e);
  // Cables lift the weight (+z), cancel the moment of the offset weight and push back -y.
  EXPECT_NEAR(w(2), 98.1, 1e-9);
  EXPECT_NEAR(w(1), -5.0, 1e-12);
  // Gravity on the offset centre of mass has the moment (0.1, 0, 0) x (0, 0, -98.1) = +9.81 N·m
  // about y; the cables supply the opposite.
  EXPECT_NEAR(w(4), -9.81, 1e-9);
  EXPECT_NEAR(w(3), 0.0, 1e-12);
}

}  // namespace
}  // namespace cdpr
