// CLI tests of `cdpr tda`.

#include <gtest/gtest.h>

#include <cmath>

#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;

TEST(CliTda, BarycenterJsonHasTheDocumentedFields) {
  const auto r = run_cdpr("tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --wrench 0,30,0,0,0,0 "
                          "--method barycenter --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_TRUE(j["feasible"].get<bool>());
  ASSERT_EQ(j["tensions"].size(), 8u);
  ASSERT_EQ(j["lambda"].size(), 2u);
  ASSERT_GE(j["polygon"].size(), 3u);
  EXPECT_EQ(j["polygon"][0].size(), 2u);
  ASSERT_EQ(j["displacement"].size(), 6u);
  EXPECT_TRUE(j["blocking_cables"].empty());
  for (const auto& t : j["tensions"]) {
    EXPECT_GE(t.get<double>(), 10.0 - 1e-6);
    EXPECT_LE(t.get<double>(), 150.0 + 1e-6);
  }
  // Balance: the vertical components of W t carry the 14 kg platform (137.3 N).
  EXPECT_NEAR(j["wrench"][2].get<double>(), 14 * 9.81, 1e-9);
  EXPECT_NEAR(j["wrench"][1].get<double>(), -30.0, 1e-9);
  // Probe defaults to --wrench: 30 N along +y moves the platform along +y by millimetres.
  EXPECT_GT(j["displacement"][1].get<double>(), 1e-3);
  EXPECT_LT(j["displacement"][1].get<double>(), 0.1);
}

TEST(CliTda, SotdaIsStifferThanTheBarycenter) {
  const auto bm = run_cdpr("tda --cell rowc --pose 1.2,0.35,0.59,0,0,0 --wrench 0,30,0,0,0,0 "
                           "--method barycenter --json");
  const auto so = run_cdpr("tda --cell rowc --pose 1.2,0.35,0.59,0,0,0 --wrench 0,30,0,0,0,0 "
                           "--method sotda --selection corners --nu 0.9 --direction 0,1,0 --json");
  ASSERT_EQ(bm.exit_code, 0) << bm.err;
  ASSERT_EQ(so.exit_code, 0) << so.err;
  EXPECT_LT(std::abs(so.json()["displacement"][1].get<double>()),
            std::abs(bm.json()["displacement"][1].get<double>()));
  EXPECT_FALSE(so.json()["chosen_vertex"].is_null());
  const auto grid = run_cdpr("tda --cell rowc --pose 1.2,0.35,0.59,0,0,0 --wrench 0,30,0,0,0,0 "
                             "--method sotda --selection grid --grid 30 --nu 1 --json");
  ASSERT_EQ(grid.exit_code, 0) << grid.err;
  EXPECT_GT(grid.json()["candidates"].get<int>(), 100);
}

TEST(CliTda, EveryMethodNameIsAccepted) {
  for (const char* m : {"pinv", "closed-form", "closed-form-improved", "barycenter", "sotda"}) {
    const auto r = run_cdpr(std::string("tda --cell romp --pose 0,-0.12,1.5,0,0,0 --model pulleys --method ") + m +
                            " --json");
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    EXPECT_EQ(r.json()["method"].get<std::string>(), m);
    EXPECT_TRUE(r.json()["feasible"].get<bool>()) << m;
  }
}

TEST(CliTda, InfeasibleWrenchReportsTheBlockingCables) {
  const auto r = run_cdpr("tda --cell rowc --pose 1.5,0.35,1.2,0,0,0 --wrench 0,-1000,0,0,0,0 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_FALSE(j["feasible"].get<bool>());
  EXPECT_TRUE(j["tensions"].is_null());
  EXPECT_FALSE(j["blocking_cables"].empty());
  for (const auto& c : j["blocking_cables"]) {
    EXPECT_GE(c.get<int>(), 1);
    EXPECT_LE(c.get<int>(), 8);
  }
  const auto human = run_cdpr("tda --cell rowc --pose 1.5,0.35,1.2,0,0,0 --wrench 0,-1000,0,0,0,0");
  EXPECT_NE(human.out.find("NOT FEASIBLE"), std::string::npos);
  EXPECT_NE(human.out.find("blocking cables"), std::string::npos);
}

TEST(CliTda, TensionLimitsAndMassOverrideTheCell) {
  const auto r = run_cdpr("tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --mass 20 --tmin 20 --tmax 400 "
                          "--method closed-form --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_NEAR(j["wrench"][2].get<double>(), 20 * 9.81, 1e-9);
  EXPECT_DOUBLE_EQ(j["t_max"].get<double>(), 400.0);
}

TEST(CliTda, BadArgumentsAreUsageErrors) {
  for (const char* args : {"tda --cell rowc --pose 1,2,3 --json",
                           "tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --method fastest",
                           "tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --nu 1.5",
                           "tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --selection all",
                           "tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --tmin 100 --tmax 50",
                           "tda --cell rowc --pose 1.5,0.35,0.59,0,0,0 --direction 0,0,0"}) {
    const auto r = run_cdpr(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
  }
}

}  // namespace
