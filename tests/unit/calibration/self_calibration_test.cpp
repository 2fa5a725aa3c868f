#include "cdpr/calibration/self_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "calibration_test_cell.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"
#include "cdpr/calibration/identifiability.hpp"

namespace cdpr::calibration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Outcome {
  SelfCalibrationResult result;
  IdentifiabilityReport report;
  GeometryErrors errors;
};

Outcome run(CalibrationModel generated, CalibrationModel solved, double orientation_deg,
            bool use_tensions = false, double encoder_noise = 0.0, unsigned seed = 1,
            LinearSolver solver = LinearSolver::kSchurComplement,
            JacobianMethod jacobian = JacobianMethod::kAnalytic) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions so;
  so.model = generated;
  so.orientation_amplitude = orientation_deg * kDeg;
  so.encoder_noise = encoder_noise;
  so.seed = seed;
  const SelfCalibrationData data = simulate_self_calibration(cell, so);
  SelfCalibrationOptions options;
  options.model = solved;
  options.use_tensions = use_tensions;
  options.linear_solver = solver;
  options.jacobian = jacobian;
  CalibrationProblem problem(cell, data, options.fixed, residual_options(cell, options));
  Outcome out;
  out.result = solve_self_calibration(problem, problem.initial_state(), options);
  out.report = analyse_identifiability(problem, out.result.estimate);
  out.errors = geometry_errors(out.result.estimate.geometry, *data.truth);
  return out;
}

class MatchingModel : public ::testing::TestWithParam<CalibrationModel> {};

// Seed protocol with +-10 deg orientations: identifiable, converges from the seed's guess.
TEST_P(MatchingModel, TiltedSeedPosesConvergeToTheTruth) {
  const Outcome o = run(GetParam(), GetParam(), 10.0);
  EXPECT_LT(o.result.residual_norm, 1e-8);
  EXPECT_TRUE(o.report.identifiable);
  EXPECT_EQ(o.report.rank, o.report.parameter_count);
  EXPECT_LT(o.errors.max_exit_point_error, 1e-3);
  EXPECT_LT(o.errors.max_initial_length_error, 1e-3);
  EXPECT_LT(o.errors.max_pose_position_error, 1e-3);
}

// Seed protocol as published (level poses): zero residual but the geometry is not determined,
// and the analysis says so (M1: at least 3 null directions, M2/M3: 1).
TEST_P(MatchingModel, LevelSeedPosesAreReportedNotIdentifiable) {
  const Outcome o = run(GetParam(), GetParam(), 0.0);
  EXPECT_LT(o.result.residual_norm, 1e-8);
  EXPECT_FALSE(o.report.identifiable);
  const int expected_null = GetParam() == CalibrationModel::kM1 ? 3 : 1;
  EXPECT_GE(o.report.parameter_count - o.report.rank, expected_null);
  ASSERT_FALSE(o.report.directions.empty());
  EXPECT_TRUE(o.report.directions.front().null_space);
  EXPECT_FALSE(o.report.recommendations.empty());
  // And indeed the geometry is wrong although the residual is zero.
  EXPECT_GT(o.errors.max_exit_point_error, 2e-3);
}

INSTANTIATE_TEST_SUITE_P(Models, MatchingModel,
                         ::testing::Values(CalibrationModel::kM1, CalibrationModel::kM2,
                                           CalibrationModel::kM3));

// The measured tensions (static equilibrium, known platform) make level poses identifiable.
TEST(SelfCalibration, TensionsMakeLevelPosesIdentifiable) {
  const Outcome o = run(CalibrationModel::kM2, CalibrationModel::kM2, 0.0, true);
  EXPECT_TRUE(o.report.identifiable);
  EXPECT_LT(o.result.residual_norm, 1e-8);
  EXPECT_LT(o.errors.max_exit_point_error, 1e-3);
}

// Mismatched models (seed: degradation): no zero residual and errors of centimetres.
TEST(SelfCalibration, MismatchedModelsDegrade) {
  const Outcome m2_with_m1 = run(CalibrationModel::kM2, CalibrationModel::kM1, 10.0);
  EXPECT_GT(m2_with_m1.result.rms_length_residual, 1e-4);
  EXPECT_GT(m2_with_m1.errors.max_exit_point_error, 0.02);
  const Outcome m3_with_m2 = run(CalibrationModel::kM3, CalibrationModel::kM2, 10.0);
  EXPECT_GT(m3_with_m2.result.rms_length_residual, 5e-5);
  EXPECT_GT(m3_with_m2.errors.max_exit_point_error, 0.01);
  const Outcome m3_with_m3 = run(CalibrationModel::kM3, CalibrationModel::kM3, 10.0);
  EXPECT_LT(m3_with_m3.errors.max_exit_point_error, 0.1 * m3_with_m2.errors.max_exit_point_error);
}

TEST(SelfCalibration, SchurDenseAndFiniteDifferenceAgree) {
  const Outcome schur = run(CalibrationModel::kM2, CalibrationModel::kM2, 10.0, false, 1e-4, 3);
  const Outcome dense = run(CalibrationModel::kM2, CalibrationModel::kM2, 10.0, false, 1e-4, 3,
                            LinearSolver::kDense);
  const Outcome fd = run(CalibrationModel::kM2, CalibrationModel::kM2, 10.0, false, 1e-4, 3,
                         LinearSolver::kSchurComplement, JacobianMethod::kFiniteDifference);
  const auto& a = schur.result.estimate.geometry;
  EXPECT_LT((a.exit_points - dense.result.estimate.geometry.exit_points).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((a.exit_points - fd.result.estimate.geometry.exit_points).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(schur.result.residual_norm, fd.result.residual_norm, 1e-8);
}

// Reported standard deviations against the observed errors over repeated seeds (sigma = 0.1 mm):
// the RMS of the normalised errors (error / reported std) must lie within [0.5, 2].
TEST(SelfCalibration, StandardDeviationsMatchObservedErrors) {
  double sum_z2 = 0.0;
  int count = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const Outcome o = run(CalibrationModel::kM2, CalibrationModel::kM2, 10.0, false, 1e-4, seed);
    ASSERT_TRUE(o.report.identifiable) << "seed " << seed;
    const auto& u = o.report.uncertainty;
    const CellModel cell = test::romp_cell();
    for (int i = 0; i < kCableCount; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (u.exit_point_std(k, i) == 0.0) continue;  // fixed
        const double e = o.result.estimate.geometry.exit_points(k, i) - cell.exit_points(k, i);
        sum_z2 += (e / u.exit_point_std(k, i)) * (e / u.exit_point_std(k, i));
        ++count;
      }
    }
    // Variance factor ~ 1 when the declared sigma equals the true noise.
    EXPECT_GT(u.variance_factor, 0.4);
    EXPECT_LT(u.variance_factor, 2.5);
  }
  const double rms_z = std::sqrt(sum_z2 / count);
  EXPECT_GT(rms_z, 0.5);
  EXPECT_LT(rms_z, 2.0);
}

}  // namespace
}  // namespace cdpr::calibration
