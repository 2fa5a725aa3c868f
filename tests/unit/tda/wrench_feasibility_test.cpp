// Tests of wrench_feasibility.hpp: the polygon, interval and direct decisions agree with the
// independent simplex on random poses and wrenches, with all cables and with one removed.

#include "cdpr/tda/wrench_feasibility.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tda_fixture.hpp"

namespace cdpr {
namespace {

TEST(WrenchFeasibility, AgreesWithTheSimplexForEightSevenAndSixCables) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  int counts[2] = {0, 0};
  int by_method[4] = {0, 0, 0, 0};
  for (const char* name : {"rowc", "romp"}) {
    const CellModel& cell = test::cell(name);
    CableGeometry g;
    g.reset(cell);
    const double scale = std::string(name) == "rowc" ? 15.0 : 200.0;
    for (int k = 0; k < 150; ++k) {
      const Pose pose = test::random_pose(cell, rng, 0.05, 0.1);
      ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, g), GeometryStatus::kOk);
      Wrench w_e;
      for (int j = 0; j < 6; ++j) w_e(j) = scale * n(rng) * (j < 3 ? 1.0 : 0.2);
      const Wrench w = tda_test::holding_wrench(cell, pose, w_e);
      const CableVector lo = CableVector::Constant(cell.tension.min);
      const CableVector hi = CableVector::Constant(cell.tension.max);
      std::uint32_t masks[4] = {kAllCables, without_cable(1 + k % 8),
                                without_cable(1 + (k + 3) % 8, without_cable(1 + k % 8)),
                                kAllCables};
      for (std::uint32_t mask : masks) {
        FeasibilityResult r;
        const FeasibilityStatus s = check_wrench_feasibility(g.W, w, lo, hi, r, mask);
        const FeasibilityStatus lp = check_wrench_feasibility_lp(g.W, w, lo, hi, mask);
        EXPECT_EQ(s, lp) << name << " pose " << k << " mask " << mask << " margin " << r.margin;
        ++counts[s == FeasibilityStatus::kFeasible ? 1 : 0];
        ++by_method[static_cast<int>(r.method)];
        if (s == FeasibilityStatus::kInfeasible) {
          EXPECT_NE(r.blocking_cables, 0u);
          EXPECT_EQ(r.blocking_cables & ~mask, 0u) << "a removed cable cannot block";
        }
      }
    }
  }
  EXPECT_GT(counts[0], 50);  // both outcomes are exercised
  EXPECT_GT(counts[1], 50);
  EXPECT_GT(by_method[static_cast<int>(FeasibilityMethod::kInterval)], 100);
  EXPECT_GT(by_method[static_cast<int>(FeasibilityMethod::kPolygon)], 100);
  EXPECT_GT(by_method[static_cast<int>(FeasibilityMethod::kDirect)], 100);
}

TEST(WrenchFeasibility, BrokenCableFeasibilityIsExactOnAKnownCase) {
  // ROWC at p0 holding its weight: feasible with 8 cables; with the tension limits of the cell
  // and one cable lost the interval of the remaining 7 decides, and it must agree with the LP.
  const CellModel& cell = test::cell("rowc");
  CableGeometry g;
  g.reset(cell);
  const Pose pose = tda_test::rowc_path_pose(1.5);
  ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, g), GeometryStatus::kOk);
  const Wrench w = tda_test::holding_wrench(cell, pose, Wrench::Zero());
  const CableVector lo = CableVector::Constant(10.0), hi = CableVector::Constant(150.0);
  FeasibilityResult r;
  EXPECT_EQ(check_wrench_feasibility(g.W, w, lo, hi, r), FeasibilityStatus::kFeasible);
  EXPECT_EQ(r.method, FeasibilityMethod::kPolygon);
  EXPECT_GT(r.margin, 0.0);
  for (int c = 1; c <= 8; ++c) {
    const FeasibilityStatus s = check_wrench_feasibility(g.W, w, lo, hi, r, without_cable(c));
    EXPECT_EQ(r.method, FeasibilityMethod::kInterval);
    EXPECT_EQ(r.active_cables, 7);
    EXPECT_EQ(s, check_wrench_feasibility_lp(g.W, w, lo, hi, without_cable(c))) << "cable " << c;
  }
}

TEST(WrenchFeasibility, RejectsInvalidBounds) {
  FeasibilityResult r;
  WrenchMatrix W = WrenchMatrix::Identity();
  EXPECT_EQ(check_wrench_feasibility(W, Wrench::Zero(), CableVector::Constant(2.0),
                                     CableVector::Constant(1.0), r),
            FeasibilityStatus::kInvalidInput);
  EXPECT_EQ(check_wrench_feasibility(W, Wrench::Zero(), CableVector::Zero(), CableVector::Ones(), r, 0u),
            FeasibilityStatus::kInvalidInput);
}

}  // namespace
}  // namespace cdpr
