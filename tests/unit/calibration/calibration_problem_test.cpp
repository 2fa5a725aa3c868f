#include "cdpr/calibration/calibration_problem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibration_test_cell.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"

namespace cdpr::calibration {
namespace {

// Central-difference Jacobian of the stacked residuals.
Eigen::MatrixXd central_jacobian(CalibrationProblem& problem, const CalibrationState& state) {
  const int p = problem.layout().total_count;
  Eigen::MatrixXd J(problem.residual_count(), p);
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(p), rp, rm;
  const double h = 1e-6;
  for (int k = 0; k < p; ++k) {
    dx(k) = h;
    EXPECT_EQ(problem.residuals(problem.apply_step(state, dx), rp), ResidualStatus::kOk);
    dx(k) = -h;
    EXPECT_EQ(problem.residuals(problem.apply_step(state, dx), rm), ResidualStatus::kOk);
    dx(k) = 0.0;
    J.col(k) = (rp - rm) / (2 * h);
  }
  return J;
}

struct Case {
  CalibrationModel model;
  bool tensions;
  bool mass;
};

class AnalyticJacobian : public ::testing::TestWithParam<Case> {};

TEST_P(AnalyticJacobian, MatchesCentralDifferences) {
  const CellModel cell = test::romp_cell();
  CalibrationSimulationOptions so;
  so.model = GetParam().model;
  so.pose_set = PoseSet::kRandom;
  so.random_pose_count = 15;
  so.orientation_amplitude = 0.3;
  so.seed = 7;
  MassProperties platform = cell.platform;
  platform.center_of_mass = Vec3(0.09, 0.01, -0.2);
  so.platform = platform;
  const SelfCalibrationData data = simulate_self_calibration(cell, so);
  ResidualOptions ro;
  ro.model = GetParam().model;
  ro.use_tensions = GetParam().tensions;
  ro.estimate_mass = GetParam().mass;
  ro.platform = platform;
  CalibrationProblem problem(cell, data, default_fixed_coordinates(), ro);
  // Away from the truth (the initial guess, with orientations) so that no term vanishes.
  CalibrationState state = problem.initial_state();
  for (std::size_t j = 0; j < state.geometry.poses.size(); ++j) {
    state.geometry.poses[j].rotation = data.truth->poses[j].rotation;
  }
  Eigen::MatrixXd J;
  ASSERT_EQ(problem.jacobian(state, J), ResidualStatus::kOk);
  const Eigen::MatrixXd J_fd = central_jacobian(problem, state);
  const double scale = J_fd.cwiseAbs().maxCoeff();
  EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-6 * scale);
  // Row by row relative check of the equilibrium part (much smaller entries than the lengths).
  for (int r = 0; r < J.rows(); ++r) {
    EXPECT_LT((J.row(r) - J_fd.row(r)).norm(), 1e-5 * (1.0 + J_fd.row(r).norm())) << "row " << r;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, AnalyticJacobian,
                         ::testing::Values(Case{CalibrationModel::kM1, false, false},
                                           Case{CalibrationModel::kM2, false, false},
                                           Case{CalibrationModel::kM3, false, false},
                                           Case{CalibrationModel::kM1, true, true},
                                           Case{CalibrationModel::kM2, true, true},
                                           Case{CalibrationModel::kM3, true, false}));

// dl/dA_i = e_i for the pulley model: the swivel frame translates with A_i.
TEST(PulleyLengthDerivative, WithRespectToExitPointIsTheCableDirection) {
  CellModel cell = test::romp_cell();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  CableGeometry g, gp, gm;
  g.reset(cell);
  gp.reset(cell);
  gm.reset(cell);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose pose = pose_from_xyz_rpy((Vec6() << 0.8 * u(rng), 1.8 * u(rng), 1.5 + 0.8 * u(rng),
                                         0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)).finished());
    ASSERT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, pose, g), GeometryStatus::kOk);
    for (int i = 0; i < kCableCount; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double h = 1e-6;
        CellModel plus = cell, minus = cell;
        plus.exit_points(k, i) += h;
        minus.exit_points(k, i) -= h;
        ASSERT_EQ(compute_cable_geometry(plus, KinematicModel::kPulleys, pose, gp), GeometryStatus::kOk);
        ASSERT_EQ(compute_cable_geometry(minus, KinematicModel::kPulleys, pose, gm), GeometryStatus::kOk);
        const double dl = (gp.length(i) - gm.length(i)) / (2 * h);
        EXPECT_NEAR(dl, g.direction(k, i), 1e-7) << "cable " << i + 1 << " axis " << k;
      }
    }
  }
}

TEST(CalibrationProblem, ResidualsVanishAtTheTruthForEveryModel) {
  const CellModel cell = test::romp_cell();
  for (const auto model : {CalibrationModel::kM1, CalibrationModel::kM2, CalibrationModel::kM3}) {
    CalibrationSimulationOptions so;
    so.model = model;
    so.orientation_amplitude = 0.2;
    const SelfCalibrationData data = simulate_self_calibration(cell, so);
    ResidualOptions ro;
    ro.model = model;
    ro.use_tensions = true;
    ro.platform = cell.platform;
    CalibrationProblem problem(cell, data, default_fixed_coordinates(), ro);
    CalibrationState truth = problem.initial_state();
    truth.geometry = *data.truth;
    Eigen::VectorXd r;
    ASSERT_EQ(problem.residuals(truth, r), ResidualStatus::kOk);
    EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-8) << to_string(model);
    EXPECT_EQ(r.size(), 30 * 14);
  }
}

}  // namespace
}  // namespace cdpr::calibration
