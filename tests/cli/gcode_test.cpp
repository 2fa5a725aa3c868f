#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;
const std::string kData = std::string(CDPR_SOURCE_DIR) + "/tests/data/gcode/";

TEST(GcodeCli, CheckAcceptsAGoodProgram) {
  const auto r = run_cdpr("gcode check " + kData + "golden/square_g61.ngc --cell romp");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(": ok (8 lines"), std::string::npos) << r.out;
}

TEST(GcodeCli, CheckPrintsTheErrorsAndFails) {
  const std::string file = kData + "bad/unknown_word.ngc";
  const auto r = run_cdpr("gcode check " + file + " --cell romp");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(file + ":2:15: S500: unsupported word (letter S)"), std::string::npos) << r.err;
  const auto j = run_cdpr("gcode check " + kData + "bad/missing_feed.ngc --cell romp --json");
  EXPECT_NE(j.exit_code, 0);
  const auto json = j.json();
  EXPECT_FALSE(json["ok"].get<bool>());
  EXPECT_EQ(json["errors"][0]["line"].get<int>(), 2);
  EXPECT_EQ(json["errors"][0]["column"].get<int>(), 1);
}

TEST(GcodeCli, PlanReportsDurationExtremesAndEvents) {
  const std::string csv = ::testing::TempDir() + "gcode_samples.csv";
  const auto r = run_cdpr("gcode plan " + kData + "golden/events.ngc --cell romp --json --samples " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_GT(j["duration"].get<double>(), 5.0);
  EXPECT_NEAR(j["max_speed"].get<double>(), 0.1, 1e-3);
  EXPECT_LE(j["max_acceleration"].get<double>(), 0.5 * 1.002);
  EXPECT_LE(j["max_jerk"].get<double>(), 1.0 * 1.002);
  ASSERT_EQ(j["events"].size(), 6u);
  EXPECT_EQ(j["events"][0]["kind"], "magnet_on");
  EXPECT_EQ(j["events"][0]["line"].get<int>(), 4);
  EXPECT_EQ(j["events"][5]["kind"], "program_end");
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,x,y,z,", 0), 0u);
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, static_cast<int>(std::ceil(j["duration"].get<double>() * 500.0 - 1e-9)) + 1);
}

TEST(GcodeCli, BuiltinProgramsByName) {
  const auto r = run_cdpr("gcode plan romp-test-trajectory --cell romp --start=-0.3,-1.4,1.0,0,0,0 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(r.json()["duration"].get<double>(), 60.0, 1e-6);
  const auto line = run_cdpr("gcode plan rowc-test-line --cell rowc --json");
  ASSERT_EQ(line.exit_code, 0) << line.err;
  EXPECT_NEAR(line.json()["max_acceleration"].get<double>(), 0.5, 0.01);  // G0 at machine limits
  const auto bad = run_cdpr("gcode plan no-such-program --cell romp");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("no-such-program"), std::string::npos);
}

TEST(GcodeCli, MassMakesTheCheckFail) {
  const auto r = run_cdpr("gcode check romp-test-trajectory --cell romp --mass 2000");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no feasible tension distribution"), std::string::npos) << r.err;
}

}  // namespace
