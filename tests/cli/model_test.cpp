// The model subcommands of the cdpr tool: igm, stiffness, dynamics.
#include <gtest/gtest.h>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cli_runner.hpp"

namespace cdpr::test {
namespace {

TEST(CliIgm, JsonHasEveryDocumentedKeyWithTheRightShapes) {
  const CliResult r = run_cdpr("igm --cell romp --pose 0.1,-0.2,1.4,2,-3,5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto igm = r.json().at("igm");
  EXPECT_EQ(igm.at("lengths").size(), 8u);
  EXPECT_EQ(igm.at("directions").size(), 8u);
  EXPECT_EQ(igm.at("directions")[0].size(), 3u);
  EXPECT_EQ(igm.at("wrench_matrix").size(), 6u);
  EXPECT_EQ(igm.at("wrench_matrix")[0].size(), 8u);
  EXPECT_EQ(igm.at("swivel_angles").size(), 8u);
  EXPECT_EQ(igm.at("wrap_angles").size(), 8u);
  EXPECT_EQ(igm.at("motor_angles").size(), 8u);
  EXPECT_EQ(igm.at("model"), "pulleys");
}

TEST(CliIgm, MatchesTheLibraryAtTheSamePose) {
  const CliResult r = run_cdpr("igm --cell romp --pose 0.1,-0.2,1.4,2,-3,5 --model points --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto igm = r.json().at("igm");
  const CellModel& romp = cell("romp");
  Vec6 x;
  x << 0.1, -0.2, 1.4, 2.0 * M_PI / 180, -3.0 * M_PI / 180, 5.0 * M_PI / 180;
  CableGeometry g;
  g.reset(romp);
  ASSERT_EQ(compute_cable_geometry(romp, KinematicModel::kPoints, pose_from_xyz_rpy(x), g), GeometryStatus::kOk);
  for (int i = 0; i < kCableCount; ++i) {
    EXPECT_NEAR(igm["lengths"][static_cast<std::size_t>(i)].get<double>(), g.length(i), 1e-12);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(igm["directions"][static_cast<std::size_t>(i)][static_cast<std::size_t>(k)].get<double>(),
                  g.direction(k, i), 1e-12);
    }
    EXPECT_EQ(igm["wrap_angles"][static_cast<std::size_t>(i)].get<double>(), 0.0);
  }
}

TEST(CliIgm, MotorAnglesAreZeroAtHome) {
  const CliResult r = run_cdpr("igm --cell rowc --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& q : r.json()["igm"]["motor_angles"]) EXPECT_NEAR(q.get<double>(), 0.0, 1e-12);
}

TEST(CliIgm, BadArgumentsGiveAUsageErrorNamingTheOption) {
  const CliResult few = run_cdpr("igm --cell romp --pose 0,0,1");
  EXPECT_EQ(few.exit_code, 2);
  EXPECT_NE(few.err.find("--pose: 3 values given, 6 expected"), std::string::npos) << few.err;
  const CliResult nan = run_cdpr("igm --cell romp --pose 0,0,abc,0,0,0");
  EXPECT_EQ(nan.exit_code, 2);
  EXPECT_NE(nan.err.find("'abc' is not a number"), std::string::npos) << nan.err;
  const CliResult model = run_cdpr("igm --cell romp --model wires");
  EXPECT_EQ(model.exit_code, 2);
  EXPECT_NE(model.err.find("--model"), std::string::npos);
  const CliResult missing = run_cdpr("igm");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("--cell"), std::string::npos) << missing.err;
  const CliResult nofile = run_cdpr("igm --cell /nonexistent/cell.textproto");
  EXPECT_NE(nofile.exit_code, 0);
  EXPECT_NE(nofile.err.find("/nonexistent/cell.textproto"), std::string::npos) << nofile.err;
}

TEST(CliStiffness, PrintsSymmetricPassivePartAndChecksTensions) {
  const CliResult r = run_cdpr(
      "stiffness --cell rowc --pose 1.5,0.35,0.59,0,0,0 --tensions 70,80,80,70,73,82,82,73 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = r.json().at("stiffness");
  ASSERT_EQ(s.at("K").size(), 6u);
  ASSERT_EQ(s.at("K")[0].size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    for (std::size_t j = 0; j < 6; ++j) {
      EXPECT_NEAR(s["K_p"][i][j].get<double>(), s["K_p"][j][i].get<double>(), 1e-6);
      EXPECT_NEAR(s["K"][i][j].get<double>(), s["K_p"][i][j].get<double>() + s["K_a"][i][j].get<double>(), 1e-6);
    }
  }
  const CliResult negative = run_cdpr("stiffness --cell rowc --tensions 70,80,80,70,73,82,82,-1");
  EXPECT_EQ(negative.exit_code, 2);
  EXPECT_NE(negative.err.find("--tensions"), std::string::npos);
}

TEST(CliDynamics, StaticWrenchBalancesGravity) {
  const CliResult r = run_cdpr("dynamics --cell romp --pose 0,0,1.5,0,0,0 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto w = r.json().at("dynamics").at("wrench");
  ASSERT_EQ(w.size(), 6u);
  EXPECT_NEAR(w[2].get<double>(), cell("romp").platform.mass * 9.81, 1e-6);
  const CliResult heavy = run_cdpr("dynamics --cell romp --mass 615 --accel 0,0,1,0,0,0 --json");
  ASSERT_EQ(heavy.exit_code, 0) << heavy.err;
  EXPECT_NEAR(heavy.json()["dynamics"]["wrench"][2].get<double>(), 615.0 * (9.81 + 1.0), 1e-6);
  const CliResult bad = run_cdpr("dynamics --cell romp --mass -3");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--mass"), std::string::npos);
}

}  // namespace
}  // namespace cdpr::test
