// WaterJetRamp: the jet's reaction builds up and decays linearly within cell.water_jet.ramp.

#include <gtest/gtest.h>

#include "cdpr/model/water_jet_ramp.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

TEST(WaterJetRamp, BuildsUpAndDecaysLinearlyWithinTheRampTime) {
  const CellModel& cell = test::cell("rowc");
  ASSERT_TRUE(cell.water_jet.present);
  ASSERT_DOUBLE_EQ(cell.water_jet.ramp, 0.5);
  WaterJetRamp jet(cell.water_jet);
  const double dt = 1.0 / cell.control.rate;  // [s]
  EXPECT_TRUE(jet.update(false, dt).isZero());
  for (int k = 1; k <= 125; ++k) (void)jet.update(true, dt);  // 0.25 s
  EXPECT_NEAR(jet.fraction(), 0.5, 1e-12);
  EXPECT_NEAR(jet.reaction()(1), 0.5 * cell.water_jet.reaction(1), 1e-9);  // 15 N of the 30 N along y
  for (int k = 0; k < 500; ++k) (void)jet.update(true, dt);
  EXPECT_DOUBLE_EQ(jet.fraction(), 1.0);
  EXPECT_TRUE(jet.reaction().isApprox(cell.water_jet.reaction));
  // Off: back to zero within the ramp time, from wherever it was.
  for (int k = 1; k <= 50; ++k) (void)jet.update(false, dt);  // 0.1 s
  EXPECT_NEAR(jet.fraction(), 0.8, 1e-12);
  for (int k = 0; k < 250; ++k) (void)jet.update(false, dt);
  EXPECT_DOUBLE_EQ(jet.fraction(), 0.0);
  EXPECT_TRUE(jet.reaction().isZero());
}

TEST(WaterJetRamp, ZeroRampIsAStepAndNoJetIsZero) {
  CellModel cell = test::cell("rowc");
  cell.water_jet.ramp = 0.0;
  WaterJetRamp step(cell.water_jet);
  EXPECT_TRUE(step.update(true, 0.002).isApprox(cell.water_jet.reaction));
  EXPECT_TRUE(step.update(false, 0.002).isZero());
  WaterJetRamp none(test::cell("romp").water_jet);  // ROMP: no jet
  EXPECT_TRUE(none.update(true, 1.0).isZero());
}

}  // namespace
}  // namespace cdpr
