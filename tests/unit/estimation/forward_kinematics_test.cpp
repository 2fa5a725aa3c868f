// Forward kinematics: FK o IGM = identity (warm and cold starts, both cells, both models), the
// analytic Jacobian against finite differences, the elastic correction on stretched-cable lengths,
// slack-cable exclusion and the failure reasons.
#include "cdpr/estimation/forward_kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

CableVector igm_lengths(const CellModel& cell, KinematicModel model, const Pose& pose) {
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
  return g.length;
}

double position_error(const Pose& a, const Pose& b) { return (a.position - b.position).norm(); }
double rotation_error(const Pose& a, const Pose& b) {
  return rotation_log(a.rotation * b.rotation.transpose()).norm();
}

// Tensions holding the platform statically at `pose` (closed form around the median, inside
// [t_min, t_max] when the pose is feasible), computed here independently of the TDA library.
CableVector static_tensions(const CellModel& cell, KinematicModel model, const Pose& pose) {
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
  PlatformDynamics dyn;
  compute_platform_dynamics(cell.platform, pose, Twist::Zero(), dyn);
  const Wrench w = -dyn.gravity;
  const CableVector t_m = CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max));
  const Eigen::MatrixXd W = g.W;
  const Eigen::VectorXd dt = W.completeOrthogonalDecomposition().solve(w - g.W * t_m);
  return t_m + dt;
}

struct CellAndModel {
  const char* cell;
  KinematicModel model;
};

class ForwardKinematicsIdentity : public ::testing::TestWithParam<CellAndModel> {};

TEST_P(ForwardKinematicsIdentity, WarmStartRecoversRandomPoses) {
  const CellModel& cell = test::cell(GetParam().cell);
  ForwardKinematicsOptions options = ForwardKinematicsOptions::from_cell(cell);
  options.model = GetParam().model;
  ForwardKinematics fk(cell, options);
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  int total_iterations = 0;
  for (int k = 0; k < 200; ++k) {
    const Pose truth = test::random_pose(cell, rng, 0.2, 0.1);
    Vec6 perturbation;
    for (int j = 0; j < 6; ++j) perturbation(j) = (j < 3 ? 2e-3 : 2e-3) * n(rng);  // previous cycle
    ForwardKinematicsInput in;
    in.lengths = igm_lengths(cell, options.model, truth);
    in.guess = apply_increment(truth, perturbation);
    ForwardKinematicsOutput out;
    ASSERT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConverged) << k << " " << to_string(out.status);
    ASSERT_LE(position_error(out.pose, truth), 1e-9) << k;
    ASSERT_LE(rotation_error(out.pose, truth), 1e-9) << k;
    ASSERT_LE(out.residual, 1e-10);
    total_iterations += out.iterations;
  }
  EXPECT_LE(total_iterations, 200 * 6);  // Gauss-Newton-like near the solution
}

TEST_P(ForwardKinematicsIdentity, ColdStartFromHomeRecoversPosesInTheWorkspace) {
  const CellModel& cell = test::cell(GetParam().cell);
  ForwardKinematicsOptions options = ForwardKinematicsOptions::from_cell(cell);
  options.model = GetParam().model;
  ForwardKinematics fk(cell, options);
  std::mt19937 rng(7);
  for (int k = 0; k < 100; ++k) {
    const Pose truth = test::random_pose(cell, rng, 0.1, 0.2);
    ForwardKinematicsInput in;
    in.lengths = igm_lengths(cell, options.model, truth);
    in.guess = cell.home;
    ForwardKinematicsOutput out;
    ASSERT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConverged) << k;
    ASSERT_LE(position_error(out.pose, truth), 1e-9) << k;
    ASSERT_LE(rotation_error(out.pose, truth), 1e-9) << k;
  }
}

TEST_P(ForwardKinematicsIdentity, WarmStartsFromThePreviousSolutionAlongAPath) {
  const CellModel& cell = test::cell(GetParam().cell);
  ForwardKinematicsOptions options = ForwardKinematicsOptions::from_cell(cell);
  options.model = GetParam().model;
  ForwardKinematics fk(cell, options);
  fk.set_warm_start(cell.home);
  const Vec3 start = cell.home.position;
  for (int k = 0; k <= 250; ++k) {  // 0.5 s at 500 Hz, 0.2 m/s along x plus a slow rotation
    Pose truth;
    truth.position = start + Vec3(0.2 * k * 0.002, 0.0, 0.0);
    truth.rotation = rotation_from_rpy(0.0, 0.0, 0.1 * k * 0.002);
    ForwardKinematicsInput in;
    in.lengths = igm_lengths(cell, options.model, truth);
    ForwardKinematicsOutput out;
    ASSERT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConverged);
    ASSERT_LE(position_error(out.pose, truth), 1e-9);
    ASSERT_LE(out.iterations, 4);
  }
}

INSTANTIATE_TEST_SUITE_P(
    BothCells, ForwardKinematicsIdentity,
    ::testing::Values(CellAndModel{"romp", KinematicModel::kPulleys},
                      CellAndModel{"romp", KinematicModel::kPoints},
                      CellAndModel{"rowc", KinematicModel::kPoints},
                      CellAndModel{"rowc", KinematicModel::kPulleys}),
    [](const auto& info) {
      return std::string(info.param.cell) +
             (info.param.model == KinematicModel::kPulleys ? "_pulleys" : "_points");
    });

TEST(ForwardKinematics, AnalyticJacobianMatchesFiniteDifferences) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    for (KinematicModel model : {KinematicModel::kPoints, KinematicModel::kPulleys}) {
      std::mt19937 rng(5);
      const Pose pose = test::random_pose(cell, rng, 0.2, 0.1);
      CableGeometry g;
      g.reset(cell);
      ASSERT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
      const Eigen::Matrix<double, 8, 6> J = -g.W.transpose();
      const double h = 1e-6;
      for (int j = 0; j < 6; ++j) {
        const Vec6 d = Vec6::Unit(j) * h;
        const CableVector fd = (igm_lengths(cell, model, apply_increment(pose, d)) -
                                igm_lengths(cell, model, apply_increment(pose, -d))) / (2 * h);
        EXPECT_LE((fd - J.col(j)).cwiseAbs().maxCoeff(), 1e-7) << name << " column " << j;
      }
    }
  }
}

TEST(ForwardKinematics, ElasticCorrectionRecoversThePoseFromStretchedCableLengths) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    const KinematicModel model = cell.kinematic_model;
    ForwardKinematics fk(cell);
    std::mt19937 rng(9);
    int tested = 0;
    for (int k = 0; k < 40; ++k) {
      const Pose truth = test::random_pose(cell, rng, 0.3, 0.05);
      const CableVector l = igm_lengths(cell, model, truth);
      const CableVector t = static_tensions(cell, model, truth);
      if (t.minCoeff() < cell.tension.min) continue;  // the median closed form is not feasible here
      ++tested;
      // The encoders see the geometric length minus the elastic elongation since calibration.
      const CableVector stretch = elastic_elongations(cell, l, t, cell.calibration_tensions);
      ForwardKinematicsInput in;
      in.lengths = l - stretch;
      in.tensions = t;
      in.guess = cell.home;
      ForwardKinematicsOutput out;
      ASSERT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConverged);
      EXPECT_LE(position_error(out.pose, truth), 1e-9) << name << " " << k;
      EXPECT_LE(rotation_error(out.pose, truth), 1e-9) << name << " " << k;
      EXPECT_LE((out.geometric_lengths - l).cwiseAbs().maxCoeff(), 1e-9);

      // Without the correction the pose is off by the elongation (ROMP: ~1 mm per 100 kg).
      ForwardKinematicsInput raw = in;
      raw.tensions.reset();
      ForwardKinematicsOutput out_raw;
      ASSERT_TRUE(fk.solve(raw, out_raw) == ForwardKinematicsStatus::kConverged);
      if (stretch.cwiseAbs().maxCoeff() > 1e-4) {
        EXPECT_GT(position_error(out_raw.pose, truth), 1e-5) << name << " " << k;
      }
    }
    EXPECT_GE(tested, 10) << name;
  }
}

TEST(ForwardKinematics, ExcludesSlackCables) {
  const CellModel& cell = test::cell("romp");
  ForwardKinematics fk(cell);
  const Pose truth = apply_increment(cell.home, (Vec6() << 0.1, -0.2, 0.1, 0.02, 0.0, 0.03).finished());
  const KinematicModel model = fk.options().model;
  CableVector l = igm_lengths(cell, model, truth);
  CableVector t = static_tensions(cell, model, truth);
  t(2) = 0.0;  // cable 3 slack: its encoder length says nothing about the pose
  ForwardKinematicsInput in;
  in.lengths = l - elastic_elongations(cell, l, t, cell.calibration_tensions);
  in.lengths(2) += 0.05;  // a slack cable is longer than the straight line
  in.tensions = t;
  in.guess = cell.home;
  ForwardKinematicsOutput out;
  EXPECT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConvergedSlackExcluded);
  EXPECT_TRUE(out.converged());
  EXPECT_EQ(out.excluded_cables, 1u << 2);
  EXPECT_LE(position_error(out.pose, truth), 1e-9);
  EXPECT_EQ(out.residuals(2), 0.0);
}

TEST(ForwardKinematics, ReportsFailureReasons) {
  const CellModel& cell = test::cell("romp");
  ForwardKinematicsOptions options = ForwardKinematicsOptions::from_cell(cell);
  ForwardKinematicsInput in;
  std::mt19937 rng(3);
  const Pose truth = test::random_pose(cell, rng, 0.2, 0.1);
  in.lengths = igm_lengths(cell, options.model, truth);

  {  // three cables excluded: five left for six unknowns
    ForwardKinematics fk(cell, options);
    ForwardKinematicsInput bad = in;
    bad.excluded_cables = 0b111;
    ForwardKinematicsOutput out;
    EXPECT_EQ(fk.solve(bad, out), ForwardKinematicsStatus::kTooFewCables);
    EXPECT_FALSE(out.converged());
  }
  {  // iteration limit
    ForwardKinematicsOptions one = options;
    one.max_iterations = 1;
    ForwardKinematics fk(cell, one);
    ForwardKinematicsInput far = in;
    far.guess = cell.home;
    ForwardKinematicsOutput out;
    EXPECT_EQ(fk.solve(far, out), ForwardKinematicsStatus::kNoConvergence);
    EXPECT_EQ(out.iterations, 1);
  }
  {  // six cables on two of the platform's anchors: rank-deficient
    CellModel degenerate = cell;
    for (int i = 0; i < 8; ++i) degenerate.anchors_platform.col(i) = cell.anchors_platform.col(i % 2) * 0.0;
    ForwardKinematicsOptions o = ForwardKinematicsOptions::from_cell(degenerate);
    ForwardKinematics fk(degenerate, o);
    ForwardKinematicsInput sing;
    sing.lengths = igm_lengths(degenerate, o.model, truth);
    sing.guess = apply_increment(truth, Vec6::Constant(1e-3));
    ForwardKinematicsOutput out;
    EXPECT_EQ(fk.solve(sing, out), ForwardKinematicsStatus::kSingular);
  }
}

TEST(ForwardKinematics, LeastSquaresOnInconsistentLengths) {
  const CellModel& cell = test::cell("romp");
  ForwardKinematics fk(cell);
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 1e-4);
  const Pose truth = test::random_pose(cell, rng, 0.2, 0.1);
  ForwardKinematicsInput in;
  in.lengths = igm_lengths(cell, fk.options().model, truth);
  for (int i = 0; i < 8; ++i) in.lengths(i) += noise(rng);
  in.guess = truth;
  ForwardKinematicsOutput out;
  ASSERT_EQ(fk.solve(in, out), ForwardKinematicsStatus::kConverged);
  EXPECT_GT(out.residual, 1e-6);
  EXPECT_LT(position_error(out.pose, truth), 1e-3);
  // Optimality: the gradient W r vanishes at a least-squares minimum.
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, fk.options().model, out.pose, g), GeometryStatus::kOk);
  EXPECT_LT((g.W * out.residuals).norm(), 1e-9);
}

}  // namespace
}  // namespace cdpr
