#include "cdpr/calibration/friction_identification.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "calibration_test_cell.hpp"

namespace cdpr::calibration {
namespace {

TEST(FrictionIdentification, RecoversTheCellValuesWithoutNoise) {
  const CellModel cell = test::romp_cell();
  const auto sweeps = simulate_friction_sweep(cell);
  for (int i = 0; i < kCableCount; ++i) {
    const FrictionFit fit = fit_friction(sweeps[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(fit.coulomb, cell.drives[static_cast<std::size_t>(i)].coulomb_friction, 1e-12);
    EXPECT_NEAR(fit.viscous, cell.drives[static_cast<std::size_t>(i)].viscous_friction, 1e-14);
    EXPECT_NEAR(fit.r_squared, 1.0, 1e-12);
    EXPECT_LT(fit.residual_rms, 1e-12);
  }
}

TEST(FrictionIdentification, NoisySweepWithinItsStatistics) {
  const CellModel cell = test::romp_cell();
  FrictionSweepOptions so;
  so.torque_noise = 0.01;  // [N·m]
  so.samples_per_speed = 20;
  so.load_torque = 0.05;
  const auto sweeps = simulate_friction_sweep(cell, so);
  FrictionFitOptions fo;
  fo.fit_offset = true;
  for (int i = 0; i < kCableCount; ++i) {
    const FrictionFit fit = fit_friction(sweeps[static_cast<std::size_t>(i)], fo);
    // 400 samples, sigma 0.01: std(F_c) ~ 0.01 / sqrt(400) * ~1.5, std(F_v) ~ 1e-5.
    EXPECT_NEAR(fit.coulomb, cell.drives[static_cast<std::size_t>(i)].coulomb_friction, 0.005);
    EXPECT_NEAR(fit.viscous, cell.drives[static_cast<std::size_t>(i)].viscous_friction, 5e-5);
    EXPECT_NEAR(fit.offset, 0.05, 0.005);
    EXPECT_NEAR(fit.residual_rms, 0.01, 0.002);
    EXPECT_GT(fit.r_squared, 0.9);
  }
}

TEST(FrictionIdentification, NeedsBothDirections) {
  std::vector<FrictionSample> one_way = {{1.0, 0.3}, {2.0, 0.31}, {3.0, 0.32}};
  EXPECT_THROW((void)fit_friction(one_way, {}, "motor 3"), std::invalid_argument);
  try {
    (void)fit_friction(one_way, {}, "motor 3");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("motor 3"), std::string::npos);
  }
}

}  // namespace
}  // namespace cdpr::calibration
