// Tests of stiffness_oriented.hpp: the affine stiffness equals the model's K at every point of the
// polygon, and the selected corner is the best corner.

#include "cdpr/tda/stiffness_oriented.hpp"

#include <gtest/gtest.h>

#include "tda_fixture.hpp"

namespace cdpr {
namespace {

TEST(StiffnessOriented, AffineStiffnessEqualsTheModelInsideThePolygon) {
  for (const char* name : {"rowc", "romp"}) {
    const CellModel& cell = test::cell(name);
    CableGeometry g;
    TensionDistributor tda;
    TdaResult out;
    const Pose pose = std::string(name) == "rowc" ? tda_test::rowc_path_pose(1.1) : cell.home;
    TdaInput in = tda_test::rowc_input(cell, pose, g, Wrench::Zero(), TdaMethod::kBarycenter,
                                       cell.tension.max);
    ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
    SotdaWork work;
    work.prepare(cell, g, out.particular, out.null_space, out.lambda);
    ASSERT_TRUE(work.affine());
    CartesianStiffness K;
    for (int k = 0; k < out.polygon.count; ++k) {
      const Vec2 l = out.polygon.vertices[static_cast<std::size_t>(k)];
      compute_cartesian_stiffness(cell, g, out.particular + out.null_space * l, K);
      EXPECT_LT((work.stiffness(l) - K.K).norm(), 1e-9 * K.K.norm()) << name << " vertex " << k;
    }
  }
}

TEST(StiffnessOriented, CornerSelectionPicksTheSmallestCriterion) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry g;
  TensionDistributor tda;
  TdaResult out;
  TdaInput in = tda_test::rowc_input(cell, tda_test::rowc_path_pose(1.8), g,
                                     tda_test::jet_reaction(), TdaMethod::kBarycenter);
  ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
  SotdaWork work;
  work.prepare(cell, g, out.particular, out.null_space, out.lambda);
  SotdaOptions options;
  options.probe = tda_test::jet_reaction();
  SotdaChoice choice;
  ASSERT_EQ(select_stiffness_oriented(out.polygon, options, work, choice), SotdaStatus::kOk);
  EXPECT_EQ(choice.candidates, out.polygon.count);
  CartesianStiffness K;
  for (int k = 0; k < out.polygon.count; ++k) {
    const Vec2 l = out.polygon.vertices[static_cast<std::size_t>(k)];
    compute_cartesian_stiffness(cell, g, out.particular + out.null_space * l, K);
    const Vec6 dX = K.K.partialPivLu().solve(options.probe);
    EXPECT_GE(std::abs(dX(1)), choice.criterion - 1e-15);
  }
  options.direction = Vec3::Zero();
  EXPECT_EQ(select_stiffness_oriented(out.polygon, options, work, choice), SotdaStatus::kInvalidInput);
}

}  // namespace
}  // namespace cdpr
