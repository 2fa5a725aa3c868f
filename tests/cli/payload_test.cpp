// CLI tests of `cdpr payload`: model II recovers the mass, model I is a few percent low (ROMP).

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <sstream>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;

std::string csv(const cdpr::CableVector& v) {
  std::ostringstream s;
  s.precision(17);
  for (int i = 0; i < v.size(); ++i) s << (i ? "," : "") << v(i);
  return s.str();
}

// Tensions holding `mass` with centre of mass `com` (F_p) at `pose`, model II, closed form.
cdpr::CableVector tensions_for(double mass, const cdpr::Vec3& com, const cdpr::Pose& pose) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  cdpr::CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(cdpr::compute_cable_geometry(cell, cdpr::KinematicModel::kPulleys, pose, g),
            cdpr::GeometryStatus::kOk);
  cdpr::MassProperties body = cell.platform;
  body.mass = mass;
  body.center_of_mass = com;
  cdpr::PlatformDynamics dyn;
  cdpr::compute_platform_dynamics(body, pose, cdpr::Twist::Zero(), dyn);
  const cdpr::CableVector t_m = cdpr::CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max));
  const Eigen::MatrixXd W = g.W;
  const Eigen::VectorXd dt = W.completeOrthogonalDecomposition().solve(-dyn.gravity - g.W * t_m);
  return t_m + dt;
}

TEST(CliPayload, ModelTwoRecoversMassAndCentreOfMass) {
  cdpr::Pose pose;
  pose.position = cdpr::Vec3(-0.3, -1.4, 1.0);  // point A of the ROMP test trajectory
  const cdpr::CableVector t = tensions_for(615.0, cdpr::Vec3(0.09, 0.01, 0.0), pose);
  const auto r = run_cdpr("payload --cell romp --pose -0.3,-1.4,1.0,0,0,0 --tensions " + csv(t) +
                          " --model pulleys --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_NEAR(j["mass"].get<double>(), 615.0, 1e-6);
  ASSERT_EQ(j["center_of_mass"].size(), 3u);
  EXPECT_NEAR(j["center_of_mass"][0].get<double>(), 0.09, 1e-8);
  EXPECT_NEAR(j["center_of_mass"][1].get<double>(), 0.01, 1e-8);
  EXPECT_EQ(j["model"], "pulleys");
}

TEST(CliPayload, ModelOneIsAFewPercentLowOnRomp) {
  cdpr::Pose pose;
  pose.position = cdpr::Vec3(0.0, -0.12, 1.5175);
  const cdpr::CableVector t = tensions_for(366.0, cdpr::Vec3::Zero(), pose);
  const auto r = run_cdpr("payload --cell romp --pose 0,-0.12,1.5175,0,0,0 --tensions " + csv(t) +
                          " --model points --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double bias = (r.json()["mass"].get<double>() - 366.0) / 366.0;
  EXPECT_LT(bias, -0.03);  // seed: -4.1 % to -4.5 %
  EXPECT_GT(bias, -0.06);
}

TEST(CliPayload, HumanReadableOutput) {
  const auto r = run_cdpr(
      "payload --cell romp --pose 0,-0.12,1.5175,0,0,0 --tensions 474,538,513,483,516,501,438,522");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mass"), std::string::npos);
  EXPECT_NE(r.out.find("kg"), std::string::npos);
}

TEST(CliPayload, BadArgumentsAreUsageErrors) {
  const auto model = run_cdpr(
      "payload --cell romp --pose 0,0,1,0,0,0 --tensions 1,1,1,1,1,1,1,1 --model cables");
  EXPECT_EQ(model.exit_code, 2);
  EXPECT_NE(model.err.find("cables"), std::string::npos) << model.err;
  const auto count = run_cdpr("payload --cell romp --pose 0,0,1,0,0,0 --tensions 1,2");
  EXPECT_EQ(count.exit_code, 2);
  EXPECT_NE(count.err.find("--tensions"), std::string::npos) << count.err;
  const auto missing = run_cdpr("payload --cell romp --pose 0,0,1,0,0,0");
  EXPECT_NE(missing.exit_code, 0);
}

}  // namespace
