// cdpr calibrate: simulate -> self round trips, identifiability verdicts, malformed data files,
// friction identification into a calibration file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "cdpr/calibration/friction_identification.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cli_runner.hpp"

namespace cdpr::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path dir = fs::temp_directory_path() / ("cdpr_calibrate_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string simulate(const std::string& name, const std::string& options) {
  const std::string path = (temp_dir() / name).string();
  const auto r = run_cdpr("calibrate simulate --cell romp " + options + " --out " + path);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return path;
}

TEST(CalibrateCli, TiltedSeedDataSolvedWithTheMatchingModel) {
  const auto data = simulate("m2_tilted.json", "--model m2 --orientation-deg 10 --seed 2");
  const auto r = run_cdpr("calibrate self --cell romp --data " + data + " --model m2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_TRUE(j["identifiable"].get<bool>());
  EXPECT_LT(j["residual_norm"].get<double>(), 1e-8);
  EXPECT_LT(j["errors"]["max_exit_point"].get<double>(), 1e-3);
  EXPECT_EQ(j["exit_points"].size(), 8u);
  EXPECT_EQ(j["exit_points"][0].size(), 3u);
  EXPECT_EQ(j["initial_lengths"].size(), 8u);
  EXPECT_EQ(j["poses"].size(), 30u);
  EXPECT_EQ(j["poses"][0].size(), 6u);
  EXPECT_EQ(j["rank"].get<int>(), j["parameter_count"].get<int>());
  EXPECT_EQ(j["singular_values"].size(), static_cast<std::size_t>(j["parameter_count"].get<int>()));
  EXPECT_TRUE(j["condition_number"].is_number());
  EXPECT_TRUE(j.contains("standard_deviations"));
  EXPECT_TRUE(j.contains("non_identifiable_directions"));
  // The analysis before solving describes the level initial guess.
  EXPECT_FALSE(j["before"]["identifiable"].get<bool>());
}

TEST(CalibrateCli, LevelSeedDataAreDeclaredNotIdentifiable) {
  const auto data = simulate("m1_level.json", "--model m1");
  const auto r = run_cdpr("calibrate self --cell romp --data " + data + " --model m1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  EXPECT_FALSE(j["identifiable"].get<bool>());
  EXPECT_LT(j["rank"].get<int>(), j["parameter_count"].get<int>());
  EXPECT_FALSE(j["recommendations"].empty());
  const auto human = run_cdpr("calibrate self --cell romp --data " + data + " --model m1");
  EXPECT_NE(human.out.find("NOT IDENTIFIABLE"), std::string::npos);
  EXPECT_NE(human.out.find("must not be used"), std::string::npos);
  // With measured tensions the same poses become identifiable.
  const auto t = run_cdpr("calibrate self --cell romp --data " + data + " --model m1 --use-tensions --json");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_TRUE(t.json()["identifiable"].get<bool>());
}

TEST(CalibrateCli, SeedFixedSetIsFlagged) {
  const auto data = simulate("m2_seedfixed.json", "--model m2 --orientation-deg 10 --fixed A2x,A2y,A2z,A3x,A3z,A4z");
  const auto r = run_cdpr("calibrate self --cell romp --data " + data + " --model m2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(r.json()["identifiable"].get<bool>());
  EXPECT_EQ(r.json()["rigid_body_freedoms_removed"].get<int>(), 5);
}

TEST(CalibrateCli, MismatchedModelDegrades) {
  const auto data = simulate("m3.json", "--model m3 --orientation-deg 10");
  const auto m2 = run_cdpr("calibrate self --cell romp --data " + data + " --model m2 --json").json();
  const auto m3 = run_cdpr("calibrate self --cell romp --data " + data + " --model m3 --json").json();
  EXPECT_GT(m2["residual_norm"].get<double>(), 1e-3);
  EXPECT_GT(m2["errors"]["max_exit_point"].get<double>(), 0.01);
  EXPECT_LT(m3["errors"]["max_exit_point"].get<double>(), 1e-3);
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(CalibrateCli, MalformedDataFilesNameTheField) {
  const auto data = simulate("base.json", "--model m2");
  std::ifstream in(data);
  const auto base = nlohmann::json::parse(in);
  const auto dir = temp_dir();
  const auto check = [&](const nlohmann::json& j, const std::string& expected, const std::string& extra = "") {
    const auto path = dir / "bad.json";
    write(path, j.dump());
    const auto r = run_cdpr("calibrate self --cell romp --data " + path.string() + " --model m2" + extra);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find(expected), std::string::npos) << "stderr: " << r.err;
  };
  auto missing = base;
  missing.erase("initial");
  check(missing, "initial: missing");
  auto size = base;
  size["poses"][3]["delta_lengths"].erase(7);
  check(size, "poses[3].delta_lengths: 7 entries, expected 8");
  auto null = base;
  null["poses"][2]["delta_lengths"][5] = nullptr;
  check(null, "poses[2].delta_lengths[5]: expected a number, got null");
  auto few = base;
  few["poses"] = nlohmann::json(std::vector<nlohmann::json>(base["poses"].begin(), base["poses"].begin() + 10));
  few["initial"]["poses"] = nlohmann::json(std::vector<nlohmann::json>(base["initial"]["poses"].begin(), base["initial"]["poses"].begin() + 10));
  few.erase("truth");
  check(few, "at least 13");
  auto exits = base;
  exits["initial"]["exit_points"][2].erase(1);
  check(exits, "initial.exit_points[2]: 2 entries, expected 3");
  auto fixed = base;
  fixed["fixed"][0] = "B2x";
  check(fixed, "fixed[0]");
  auto no_tensions = base;
  no_tensions["poses"][0].erase("tensions");
  check(no_tensions, "poses[0].tensions: missing", " --use-tensions");
  // NaN is not JSON: reported as such.
  const auto nan_path = dir / "nan.json";
  write(nan_path, "{\"poses\": [{\"delta_lengths\": [NaN, 0, 0, 0, 0, 0, 0, 0]}]}");
  const auto r = run_cdpr("calibrate self --cell romp --data " + nan_path.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("NaN"), std::string::npos);
  // Bad options.
  EXPECT_EQ(run_cdpr("calibrate self --cell romp --data " + data + " --model m4").exit_code, 2);
  EXPECT_EQ(run_cdpr("calibrate simulate --cell romp --poses many --out /tmp/x.json").exit_code, 2);
}

TEST(CalibrateCli, FrictionSweepIntoACalibrationFile) {
  const auto& cell = test::cell("romp");
  calibration::FrictionSweepOptions so;
  so.torque_noise = 0.005;
  const auto sweeps = calibration::simulate_friction_sweep(cell, so);
  const auto dir = temp_dir();
  std::ofstream csv(dir / "sweep.csv");
  csv << "motor,speed,torque\n";
  for (int i = 0; i < kCableCount; ++i) {
    for (const auto& s : sweeps[static_cast<std::size_t>(i)]) csv << i + 1 << "," << s.speed << "," << s.torque << "\n";
  }
  csv.close();
  const auto out = dir / "calibration.textproto";
  fs::remove(out);
  const auto r = run_cdpr("calibrate friction --cell romp --data " + (dir / "sweep.csv").string() +
                          " --out " + out.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.json();
  ASSERT_EQ(j["motors"].size(), 8u);
  for (int i = 0; i < kCableCount; ++i) {
    EXPECT_NEAR(j["motors"][static_cast<std::size_t>(i)]["coulomb_nm"].get<double>(),
                cell.drives[static_cast<std::size_t>(i)].coulomb_friction, 0.003);
    EXPECT_GT(j["motors"][static_cast<std::size_t>(i)]["r_squared"].get<double>(), 0.95);
  }
  const auto calibration = runtime::read_calibration(out);
  ASSERT_TRUE(calibration.coulomb_friction.has_value());
  EXPECT_NEAR((*calibration.coulomb_friction)(6), 0.35, 0.003);
  EXPECT_EQ(calibration.cell, cell.name);
  // The manual procedure (simulated cell) adds the pre-tensions to the same file.
  const auto m = run_cdpr("calibrate manual --cell romp --simulate --out " + out.string() + " --json");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const auto both = runtime::read_calibration(out);
  EXPECT_TRUE(both.coulomb_friction.has_value());
  ASSERT_TRUE(both.calibration_tensions.has_value());
  EXPECT_NEAR((*both.calibration_tensions)(0), cell.calibration_tensions(0), 10.0);
  // Against the running cell (tests/integration/manual_calibration_test.cpp): without a terminal
  // the operator must confirm the home stops with --confirm-home; a torque over the cell's
  // maximum tension is refused before anything is sent.
  const auto unconfirmed = run_cdpr("calibrate manual --cell romp");
  EXPECT_EQ(unconfirmed.exit_code, 2) << unconfirmed.err;
  EXPECT_NE(unconfirmed.err.find("--confirm-home"), std::string::npos) << unconfirmed.err;
  const auto too_strong = run_cdpr("calibrate manual --cell romp --confirm-home --torque 9");
  EXPECT_EQ(too_strong.exit_code, 2) << too_strong.err;
  EXPECT_NE(too_strong.err.find("--torque 9 N·m: expected > 0 and <= 4"), std::string::npos) << too_strong.err;
}

}  // namespace
}  // namespace cdpr::test
