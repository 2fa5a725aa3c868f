// Tests of simplex_lp.hpp on small problems with known optima, including a cycling-prone one.

#include "cdpr/tda/simplex_lp.hpp"

#include <gtest/gtest.h>

namespace cdpr {
namespace {

TEST(SimplexLp, SolvesASmallProblem) {
  // min -x1 - 2 x2  s.t.  x1 + x2 + s1 = 4,  x1 + 3 x2 + s2 = 6  ->  x = (3, 1), objective -5.
  StandardFormLp lp;
  lp.rows = 2;
  lp.columns = 4;
  lp.A[0] = {1, 1, 1, 0};
  lp.A[1] = {1, 3, 0, 1};
  lp.b = {4, 6};
  lp.c = {-1, -2, 0, 0};
  LpSolution s;
  ASSERT_EQ(solve_standard_lp(lp, s), LpStatus::kOptimal);
  EXPECT_NEAR(s.x[0], 3.0, 1e-12);
  EXPECT_NEAR(s.x[1], 1.0, 1e-12);
  EXPECT_NEAR(s.objective, -5.0, 1e-12);
}

TEST(SimplexLp, DetectsInfeasibleAndUnbounded) {
  StandardFormLp lp;  // x1 + x2 = -1 with x >= 0
  lp.rows = 1;
  lp.columns = 2;
  lp.A[0] = {1, 1};
  lp.b = {-1};
  LpSolution s;
  EXPECT_EQ(solve_standard_lp(lp, s), LpStatus::kInfeasible);
  lp.A[0] = {1, -1};  // x1 - x2 = -1, min -x1: unbounded
  lp.c = {-1, 0};
  EXPECT_EQ(solve_standard_lp(lp, s), LpStatus::kUnbounded);
}

TEST(SimplexLp, TerminatesOnBealesCyclingExample) {
  // Beale (1955): cycles with the textbook largest-coefficient rule; Bland's rule terminates.
  // min -3/4 x4 + 20 x5 - 1/2 x6 + 6 x7, with slacks x1..x3; optimum -1/20 - ... = -0.05.
  StandardFormLp lp;
  lp.rows = 3;
  lp.columns = 7;
  lp.A[0] = {1, 0, 0, 0.25, -8, -1, 9};
  lp.A[1] = {0, 1, 0, 0.5, -12, -0.5, 3};
  lp.A[2] = {0, 0, 1, 0, 0, 1, 0};
  lp.b = {0, 0, 1};
  lp.c = {0, 0, 0, -0.75, 20, -0.5, 6};
  LpSolution s;
  ASSERT_EQ(solve_standard_lp(lp, s), LpStatus::kOptimal);
  EXPECT_NEAR(s.objective, -1.25, 1e-12);
}

TEST(SimplexLp, RejectsOversizedProblems) {
  StandardFormLp lp;
  lp.rows = kLpMaxRows + 1;
  LpSolution s;
  EXPECT_EQ(solve_standard_lp(lp, s), LpStatus::kTooLarge);
}

}  // namespace
}  // namespace cdpr
