// CLI tests of `cdpr fk`: recovers the pose `cdpr igm` started from, elastic correction, errors.

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <sstream>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;

std::string csv(const nlohmann::json& values) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < values.size(); ++i) s << (i ? "," : "") << values[i].get<double>();
  return s.str();
}
std::string csv(const cdpr::CableVector& v) {
  std::ostringstream s;
  s.precision(17);
  for (int i = 0; i < v.size(); ++i) s << (i ? "," : "") << v(i);
  return s.str();
}

TEST(CliFk, RecoversThePoseOfCdprIgmFromAColdStart) {
  const auto igm = run_cdpr("igm --cell romp --pose 0.3,-0.8,1.2,3,-2,5 --json");
  ASSERT_EQ(igm.exit_code, 0) << igm.err;
  const std::string lengths = csv(igm.json()["igm"]["lengths"]);
  const auto r = run_cdpr("fk --cell romp --lengths " + lengths + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  ASSERT_EQ(j["pose"].size(), 6u);
  const double expected[6] = {0.3, -0.8, 1.2, 3, -2, 5};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(j["pose"][k].get<double>(), expected[k], 1e-8) << k;
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_LT(j["residual"].get<double>(), 1e-9);
  EXPECT_GE(j["iterations"].get<int>(), 1);
  EXPECT_EQ(j["model"], "pulleys");
}

TEST(CliFk, PointModelAndHumanReadableOutput) {
  const auto igm = run_cdpr("igm --cell rowc --pose 1.2,0.35,0.8,0,0,0 --model points --json");
  ASSERT_EQ(igm.exit_code, 0) << igm.err;
  const std::string lengths = csv(igm.json()["igm"]["lengths"]);
  const auto r = run_cdpr("fk --cell rowc --model points --lengths " + lengths);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("x 1.200000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("converged"), std::string::npos) << r.out;
}

TEST(CliFk, ElasticCorrectionFromTensions) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  cdpr::Pose pose = cell.home;
  pose.position += cdpr::Vec3(0.2, 0.3, -0.2);
  cdpr::CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(cdpr::compute_cable_geometry(cell, cdpr::KinematicModel::kPulleys, pose, g),
            cdpr::GeometryStatus::kOk);
  // Static tensions for 615 kg (closed form around the median).
  cdpr::MassProperties body = cell.platform;
  body.mass = 615.0;
  cdpr::PlatformDynamics dyn;
  cdpr::compute_platform_dynamics(body, pose, cdpr::Twist::Zero(), dyn);
  const cdpr::CableVector t_m = cdpr::CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max));
  const Eigen::MatrixXd W = g.W;
  const Eigen::VectorXd dt = W.completeOrthogonalDecomposition().solve(-dyn.gravity - g.W * t_m);
  const cdpr::CableVector t = t_m + dt;
  const cdpr::CableVector encoder =
      g.length - cdpr::elastic_elongations(cell, g.length, t, cell.calibration_tensions);
  const auto r = run_cdpr("fk --cell romp --lengths " + csv(encoder) + " --tensions " + csv(t) +
                          " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_NEAR(j["pose"][0].get<double>(), 0.2, 1e-8);
  EXPECT_NEAR(j["pose"][1].get<double>(), -0.12 + 0.3, 1e-8);
  EXPECT_NEAR(j["pose"][2].get<double>(), 1.5175 - 0.2, 1e-8);
  EXPECT_TRUE(j["elastic_correction"].get<bool>());
  // Without the tensions the pose is off (the platform "sinks" on stretched cables).
  const auto raw = run_cdpr("fk --cell romp --lengths " + csv(encoder) + " --json");
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  EXPECT_GT(std::abs(raw.json()["pose"][2].get<double>() - (1.5175 - 0.2)), 1e-4);
}

TEST(CliFk, BadArgumentsAreUsageErrors) {
  const auto r = run_cdpr("fk --cell romp --lengths 1,2,3 --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--lengths"), std::string::npos) << r.err;
  const auto neg = run_cdpr("fk --cell romp --lengths 3,3,3,3,3,3,3,-1");
  EXPECT_EQ(neg.exit_code, 2);
  EXPECT_NE(neg.err.find("cable 8"), std::string::npos) << neg.err;
  const auto model = run_cdpr("fk --cell romp --lengths 3,3,3,3,3,3,3,3 --model springs");
  EXPECT_EQ(model.exit_code, 2);
  EXPECT_NE(model.err.find("springs"), std::string::npos) << model.err;
  const auto missing = run_cdpr("fk --cell romp");
  EXPECT_NE(missing.exit_code, 0);
}

TEST(CliFk, ReportsNonConvergence) {
  const auto igm = run_cdpr("igm --cell romp --pose 0.5,1.0,0.8,0,0,0 --json");
  ASSERT_EQ(igm.exit_code, 0) << igm.err;
  const auto r = run_cdpr("fk --cell romp --max-iterations 1 --lengths " +
                          csv(igm.json()["igm"]["lengths"]) + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.json()["converged"].get<bool>());
  EXPECT_NE(r.err.find("no convergence"), std::string::npos) << r.err;
}

}  // namespace
