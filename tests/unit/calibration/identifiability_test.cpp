#include "cdpr/calibration/identifiability.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "calibration_test_cell.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"

namespace cdpr::calibration {
namespace {

IdentifiabilityReport analyse_at_truth(CalibrationModel model, double orientation,
                                       const std::vector<ExitCoordinate>& fixed,
                                       bool use_tensions = false, bool estimate_mass = false) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions so;
  so.model = model;
  so.orientation_amplitude = orientation;
  so.fixed = fixed;
  const SelfCalibrationData data = simulate_self_calibration(cell, so);
  ResidualOptions ro;
  ro.model = model;
  ro.use_tensions = use_tensions;
  ro.estimate_mass = estimate_mass;
  ro.platform = cell.platform;
  CalibrationProblem problem(cell, data, fixed, ro);
  CalibrationState truth = problem.initial_state();
  truth.geometry = *data.truth;
  return analyse_identifiability(problem, truth);
}

// Level poses with M1: the common orientation of all poses trades against the exit points
// (A_i + (Q - I) b_i): at least 3 null directions even with the 6 rigid-body freedoms fixed
// (at ROMP's true geometry the analysis finds 4: the symmetric anchors add one more).
TEST(Identifiability, LevelPosesM1HaveNullDirectionsMixingExitsAndOrientations) {
  const auto report = analyse_at_truth(CalibrationModel::kM1, 0.0, default_fixed_coordinates());
  EXPECT_GE(report.parameter_count - report.rank, 3);
  EXPECT_FALSE(report.identifiable);
  int null = 0;
  for (const auto& d : report.directions) {
    if (!d.null_space) continue;
    ++null;
    EXPECT_LT(d.relative, 1e-10);
    EXPECT_FALSE(d.text.empty());
    EXPECT_EQ(d.components.front().first[0], 'A');  // led by exit coordinates
  }
  EXPECT_EQ(null, report.parameter_count - report.rank);
  EXPECT_TRUE(std::any_of(report.recommendations.begin(), report.recommendations.end(),
                          [](const std::string& r) { return r.find("orientations") != std::string::npos; }));
}

TEST(Identifiability, TiltedPosesAreFullRankAndWellConditioned) {
  const auto report = analyse_at_truth(CalibrationModel::kM2, 0.17, default_fixed_coordinates());
  EXPECT_EQ(report.rank, report.parameter_count);
  EXPECT_LT(report.condition_number, 1e4);
  EXPECT_TRUE(report.identifiable);
  EXPECT_EQ(report.rigid_body_freedoms_removed, 6);
  EXPECT_GT(report.max_predicted_exit_std, 0.0);
  EXPECT_LT(report.max_predicted_exit_std, 0.02);
}

// The seed's fixed set leaves the yaw about A2 free to first order.
TEST(Identifiability, SeedFixedSetIsFlagged) {
  const auto report = analyse_at_truth(CalibrationModel::kM2, 0.17, seed_fixed_coordinates());
  EXPECT_EQ(report.rigid_body_freedoms_removed, 5);
  EXPECT_EQ(report.parameter_count - report.rank, 1);
  EXPECT_FALSE(report.identifiable);
  EXPECT_FALSE(report.warnings.empty());
}

// Estimated mass properties with level poses: MSz has no effect on the moments.
TEST(Identifiability, CentreOfMassHeightNeedsTiltedPoses) {
  const auto level = analyse_at_truth(CalibrationModel::kM2, 0.0, default_fixed_coordinates(), true, true);
  ASSERT_EQ(level.unused_parameters.size(), 1u);
  EXPECT_EQ(level.unused_parameters.front(), "MSz");
  EXPECT_FALSE(level.identifiable);
  const auto tilted = analyse_at_truth(CalibrationModel::kM2, 0.17, default_fixed_coordinates(), true, true);
  EXPECT_TRUE(tilted.unused_parameters.empty());
  EXPECT_EQ(tilted.rank, tilted.parameter_count);
}

}  // namespace
}  // namespace cdpr::calibration
