#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace {

using cdpr::test::run_cdpr;

TEST(StopProfileCli, FixedWindow) {
  const auto r = run_cdpr("stop-profile --v0 0.4 --window 0.5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(r.json()["duration"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(r.json()["distance"].get<double>(), 0.1, 1e-12);
}

TEST(StopProfileCli, TimeOptimal) {
  const auto r = run_cdpr("stop-profile --v0 0.4 --jmax 10 --amax 10 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(r.json()["duration"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(r.json()["distance"].get<double>(), 0.08, 1e-12);
  const auto human = run_cdpr("stop-profile --v0 0.4 --jmax 10 --amax 10");
  EXPECT_EQ(human.exit_code, 0);
  EXPECT_NE(human.out.find("0.0800 m"), std::string::npos) << human.out;
}

TEST(StopProfileCli, BadUsage) {
  EXPECT_EQ(run_cdpr("stop-profile --v0 0.4").exit_code, 2);
  EXPECT_EQ(run_cdpr("stop-profile --v0 0.4 --window 0.5 --jmax 10 --amax 10").exit_code, 2);
  EXPECT_EQ(run_cdpr("stop-profile --v0 0.4 --jmax 10").exit_code, 2);
  const auto r = run_cdpr("stop-profile --v0 0.4 --window -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--window"), std::string::npos);
}

}  // namespace
