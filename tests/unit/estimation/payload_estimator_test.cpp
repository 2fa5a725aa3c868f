// Payload estimation: model II recovers mass and centre of mass from tensions generated with
// model II; model I shows the seed's bias on ROMP; torque-based tensions; validity; the filter.
#include "cdpr/estimation/payload_estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <numbers>
#include <random>

#include "cdpr/estimation/low_pass_filter.hpp"
#include "cdpr/estimation/tension_estimator.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

// Tensions holding `body` statically at `pose` with `model`: the closed form around the median
// tension (an independent distribution, not the TDA library).
CableVector static_tensions(const CellModel& cell, KinematicModel model, const Pose& pose,
                            const MassProperties& body) {
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
  PlatformDynamics dyn;
  compute_platform_dynamics(body, pose, Twist::Zero(), dyn);
  const CableVector t_m = CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max));
  const Eigen::MatrixXd W = g.W;
  const Eigen::VectorXd dt = W.completeOrthogonalDecomposition().solve(-dyn.gravity - g.W * t_m);
  const CableVector t = t_m + dt;
  EXPECT_LE((g.W * t + dyn.gravity).norm(), 1e-8);
  return t;
}

MassProperties body_with(double mass, const Vec3& com, const CellModel& cell) {
  MassProperties b = cell.platform;
  b.mass = mass;
  b.center_of_mass = com;
  return b;
}

// The ROMP test trajectory's corner points (docs/design/cells.md "Test trajectories") and the home pose.
std::vector<Pose> romp_trajectory_poses(const CellModel& cell) {
  const Vec3 A(-0.3, -1.4, 1.0);
  const Vec3 B = A + Vec3(0, 0, 0.2);
  const Vec3 C = B + Vec3(0.3, 1.4, 0.3);
  const Vec3 D = C + Vec3(0.3, 1.4, -0.3);
  const Vec3 E = D - Vec3(0, 0, 0.2);
  std::vector<Pose> poses;
  for (const Vec3& p : {A, B, C, D, E}) {
    Pose x;
    x.position = p;
    poses.push_back(x);
  }
  poses.push_back(cell.home);
  return poses;
}

TEST(PayloadEstimation, ModelTwoRecoversMassAndCentreOfMassExactly) {
  const CellModel& cell = test::cell("romp");
  const Vec3 com(0.09, 0.01, 0.0);  // seed: MP + M2
  const MassProperties body = body_with(615.0, com, cell);
  CableGeometry work;
  work.reset(cell);
  for (const Pose& pose : romp_trajectory_poses(cell)) {
    const CableVector t = static_tensions(cell, KinematicModel::kPulleys, pose, body);
    PayloadResult r;
    ASSERT_EQ(compute_payload(cell, KinematicModel::kPulleys, pose, t, work, r),
              PayloadComputeStatus::kOk);
    EXPECT_NEAR(r.mass, 615.0, 1e-9 * 615.0);
    EXPECT_NEAR(r.center_of_mass.x(), com.x(), 1e-9);
    EXPECT_NEAR(r.center_of_mass.y(), com.y(), 1e-9);
  }
}

TEST(PayloadEstimation, ModelTwoRecoversTheCentreOfMassOnATiltedPlatform) {
  const CellModel& cell = test::cell("romp");
  const Vec3 com(0.09, -0.04, 0.0);
  const MassProperties body = body_with(488.0, com, cell);
  Pose pose = cell.home;
  pose.rotation = rotation_from_rpy(0.15, -0.1, 0.3);  // the seed's 15-degree rotations
  const CableVector t = static_tensions(cell, KinematicModel::kPulleys, pose, body);
  CableGeometry work;
  work.reset(cell);
  PayloadResult r;
  ASSERT_EQ(compute_payload(cell, KinematicModel::kPulleys, pose, t, work, r),
            PayloadComputeStatus::kOk);
  EXPECT_NEAR(r.mass, 488.0, 1e-9 * 488.0);
  EXPECT_LE((r.center_of_mass - com).norm(), 1e-9);
  // The static equilibrium cross-check: W t = -w_g of the estimated body.
  PlatformDynamics dyn;
  compute_platform_dynamics(body_with(r.mass, r.center_of_mass, cell), pose, Twist::Zero(), dyn);
  EXPECT_LE((r.cable_wrench + dyn.gravity).head<5>().norm(), 1e-6);
}

TEST(PayloadEstimation, ModelOneUnderestimatesTheRompMassLikeTheSeed) {
  const CellModel& cell = test::cell("romp");
  CableGeometry work;
  work.reset(cell);
  for (double mass : {366.0, 488.0, 615.0}) {
    const MassProperties body = body_with(mass, Vec3::Zero(), cell);
    double mean_bias = 0.0;
    const auto poses = romp_trajectory_poses(cell);
    for (const Pose& pose : poses) {
      const CableVector t = static_tensions(cell, KinematicModel::kPulleys, pose, body);
      PayloadResult r1, r2;
      ASSERT_EQ(compute_payload(cell, KinematicModel::kPoints, pose, t, work, r1),
                PayloadComputeStatus::kOk);
      ASSERT_EQ(compute_payload(cell, KinematicModel::kPulleys, pose, t, work, r2),
                PayloadComputeStatus::kOk);
      const double bias = (r1.mass - mass) / mass;
      mean_bias += bias / static_cast<double>(poses.size());
      EXPECT_NEAR(r2.mass, mass, 1e-9 * mass);
      // Seed: -4.1 % to -4.5 %. The simulator's geometry is not the prototype: a few percent low.
      EXPECT_LT(bias, -0.03) << "mass " << mass;
      EXPECT_GT(bias, -0.06) << "mass " << mass;
    }
    RecordProperty("model_I_bias_percent_" + std::to_string(static_cast<int>(mass)),
                   std::to_string(100.0 * mean_bias));
  }
}

TEST(PayloadEstimator, ForceSensorTensionsGiveAValidFilteredEstimate) {
  const CellModel& cell = test::cell("romp");
  PayloadEstimator estimator(cell);
  const MassProperties body = body_with(488.0, Vec3(0.02, 0.0, 0.0), cell);
  const Pose pose = cell.home;
  const CableVector t = static_tensions(cell, estimator.options().model, pose, body);
  PayloadInput in;
  in.pose = pose;
  in.measured_tensions = t;
  PayloadOutput out;
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kValid);
  EXPECT_NEAR(out.estimate.mass, 488.0, 1e-6);  // first sample initialises the filter
  EXPECT_TRUE(out.has_valid);

  // A sudden mass change is followed by the first-order filter.
  const MassProperties lighter = body_with(366.0, Vec3::Zero(), cell);
  in.measured_tensions = static_tensions(cell, estimator.options().model, pose, lighter);
  const double a = CableLowPassFilter(estimator.options().tensions.filter_cutoff,
                                      estimator.options().tensions.period).gain();
  for (int k = 1; k <= 100; ++k) {
    (void)estimator.update(in, out);
    const double expected = 366.0 + (488.0 - 366.0) * std::pow(1.0 - a, k);
    ASSERT_NEAR(out.estimate.mass, expected, 1e-6) << k;
  }
}

TEST(PayloadEstimator, ValidityRequiresLowDynamicsAndTautCables) {
  const CellModel& cell = test::cell("romp");
  PayloadEstimatorOptions options = PayloadEstimatorOptions::from_cell(cell);
  options.max_speed = 0.5;
  options.max_acceleration = 0.3;
  options.min_tension = 50.0;
  PayloadEstimator estimator(cell, options);
  const CableVector t =
      static_tensions(cell, options.model, cell.home, body_with(366.0, Vec3::Zero(), cell));
  PayloadInput in;
  in.pose = cell.home;
  in.measured_tensions = t;
  PayloadOutput out;
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kValid);
  in.twist(1) = 0.6;
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kTooFast);
  EXPECT_FALSE(out.valid());
  EXPECT_TRUE(out.has_valid);  // the last valid estimate is held
  EXPECT_NEAR(out.last_valid.mass, 366.0, 1e-6);
  in.twist.setZero();
  in.acceleration(2) = 0.5;
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kTooMuchAcceleration);
  in.acceleration.setZero();
  estimator.reset();
  CableVector slack = t;
  slack(4) = 10.0;
  in.measured_tensions = slack;
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kLowTension);
  EXPECT_EQ(out.low_tension_cables, 1u << 4);
  in.measured_tensions.reset();
  EXPECT_EQ(estimator.update(in, out), PayloadValidity::kNoTensions);
}

// After fast motion the estimate stays invalid for three time constants of the tension filter:
// by then a step in the tensions (the inertial force of the motion) is down to e^-3 < 5 %.
TEST(PayloadEstimator, ValidityIsHeldForTheFilterMemoryAfterDynamics) {
  const CellModel& cell = test::cell("romp");
  PayloadEstimatorOptions options = PayloadEstimatorOptions::from_cell(cell);
  options.max_speed = 0.5;
  options.max_acceleration = 0.3;
  ASSERT_GT(options.tensions.filter_cutoff, 0.0);
  const double tau = 1.0 / (2.0 * std::numbers::pi * options.tensions.filter_cutoff);  // [s]
  const int hold = static_cast<int>(std::ceil(3.0 * tau / options.tensions.period - 1e-9));
  const double a = CableLowPassFilter(options.tensions.filter_cutoff, options.tensions.period).gain();
  EXPECT_LT(std::pow(1.0 - a, hold), 0.05);
  const CableVector t = static_tensions(cell, options.model, cell.home, body_with(366.0, Vec3::Zero(), cell));
  for (const PayloadValidity reason : {PayloadValidity::kTooFast, PayloadValidity::kTooMuchAcceleration}) {
    PayloadEstimator estimator(cell, options);
    PayloadInput in;
    in.pose = cell.home;
    in.measured_tensions = t;
    PayloadOutput out;
    ASSERT_EQ(estimator.update(in, out), PayloadValidity::kValid);
    if (reason == PayloadValidity::kTooFast) {
      in.twist(2) = 0.6;
    } else {
      in.acceleration(2) = -0.4;
    }
    for (int k = 0; k < 10; ++k) ASSERT_EQ(estimator.update(in, out), reason);
    in.twist.setZero();
    in.acceleration.setZero();
    for (int k = 0; k < hold; ++k) ASSERT_EQ(estimator.update(in, out), reason) << "cycle " << k << " of the hold";
    EXPECT_EQ(estimator.update(in, out), PayloadValidity::kValid);
  }
  // dynamics_hold = 0: valid again at once; reset() ends a hold.
  options.dynamics_hold = 0.0;
  PayloadEstimator immediate(cell, options);
  PayloadInput in;
  in.pose = cell.home;
  in.measured_tensions = t;
  in.acceleration(0) = 0.5;
  PayloadOutput out;
  EXPECT_EQ(immediate.update(in, out), PayloadValidity::kTooMuchAcceleration);
  in.acceleration.setZero();
  EXPECT_EQ(immediate.update(in, out), PayloadValidity::kValid);
  options.dynamics_hold = -1.0;
  PayloadEstimator held(cell, options);
  in.acceleration(0) = 0.5;
  EXPECT_EQ(held.update(in, out), PayloadValidity::kTooMuchAcceleration);
  in.acceleration.setZero();
  EXPECT_EQ(held.update(in, out), PayloadValidity::kTooMuchAcceleration);
  held.reset();
  EXPECT_EQ(held.update(in, out), PayloadValidity::kValid);
}

TEST(TensionEstimator, InvertsTheMotorDynamicsExactlyWithoutFilter) {
  const CellModel& cell = test::cell("rowc");
  TensionEstimatorOptions options = TensionEstimatorOptions::from_cell(cell);
  options.source = TensionSource::kMotorTorques;
  options.filter_cutoff = 0.0;
  options.friction_sign_speed = 0.0;  // exact sign, as the plant below
  TensionEstimator estimator(cell, options);
  const double T = options.period;
  // Motor dynamics (docs/design/model.md "Motors, winches, cables"): I qddot = tau - (r_w/N) t - F_v qdot - F_c sign(qdot).
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(20.0, 120.0);
  CableVector qdot = CableVector::LinSpaced(-2.0, 3.0);
  TensionEstimatorOutput out;
  for (int k = 0; k < 50; ++k) {
    CableVector t, qddot, tau;
    for (int i = 0; i < 8; ++i) t(i) = u(rng);
    qddot = CableVector::LinSpaced(5.0, -4.0) * std::sin(0.1 * k);
    const CableVector qdot_next = qdot + T * qddot;
    for (int i = 0; i < 8; ++i) {
      const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
      const double v = qdot_next(i);
      tau(i) = d.inertia * qddot(i) + d.length_per_radian() * t(i) + d.viscous_friction * v +
               d.coulomb_friction * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0));
    }
    TensionEstimatorInput in;
    in.motor_torques = tau;
    in.motor_speeds = qdot_next;
    ASSERT_EQ(estimator.update(in, out), TensionEstimateStatus::kOk);
    if (k > 0) {  // from the second sample on, qddot is the backward difference
      ASSERT_LE((out.filtered - t).cwiseAbs().maxCoeff(), 1e-6) << k;
    }
    qdot = qdot_next;
  }
}

TEST(TensionEstimator, FrictionAndInertiaTermsMatter) {
  // Raw torques overestimate the tension while winding in (friction opposes the motion).
  const CellModel& cell = test::cell("rowc");
  TensionEstimatorOptions options = TensionEstimatorOptions::from_cell(cell);
  options.source = TensionSource::kMotorTorques;
  options.filter_cutoff = 0.0;
  TensionEstimator estimator(cell, options);
  const CableVector t = CableVector::Constant(50.0);
  const CableVector qdot = CableVector::Constant(10.0);
  CableVector tau;
  for (int i = 0; i < 8; ++i) {
    const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
    tau(i) = d.length_per_radian() * t(i) + d.viscous_friction * qdot(i) +
             d.coulomb_friction * std::tanh(qdot(i) / options.friction_sign_speed);
  }
  TensionEstimatorInput in;
  in.motor_torques = tau;
  in.motor_speeds = qdot;
  TensionEstimatorOutput out;
  ASSERT_EQ(estimator.update(in, out), TensionEstimateStatus::kOk);
  EXPECT_LE((out.raw - t).cwiseAbs().maxCoeff(), 1e-9);
  const CableVector naive = tau.cwiseQuotient(CableVector::Constant(cell.drives[0].length_per_radian()));
  EXPECT_GT((naive - t).minCoeff(), 1.0);  // [N]
  in.motor_torques.reset();
  EXPECT_EQ(estimator.update(in, out), TensionEstimateStatus::kMissingInput);
}

TEST(LowPassFilter, HasItsCutOffAtMinusThreeDecibels) {
  const double fc = 1.0, T = 0.002;
  CableLowPassFilter f(fc, T);
  // Steady-state amplitude of a sine at f_c.
  const double w = 2.0 * std::numbers::pi * fc;
  double peak = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double y = f.update(CableVector::Constant(std::sin(w * k * T)))(0);
    if (k > 10000) peak = std::max(peak, std::abs(y));
  }
  EXPECT_NEAR(peak, 1.0 / std::sqrt(2.0), 0.01);
  // Pass-through at cut-off 0.
  CableLowPassFilter none(0.0, T);
  EXPECT_EQ(none.update(CableVector::Constant(3.0))(0), 3.0);
  EXPECT_EQ(none.update(CableVector::Constant(5.0))(0), 5.0);
}

}  // namespace
}  // namespace cdpr
