// The seed's experiments (docs/design/reference-results.md) as scenario tests of the whole cell: each run is
// deploy/run's launcher in lockstep (every service a process, the sim waiting for each of them
// every cycle) with the report JSON it writes; the assertions are the effects the seed measured,
// with tolerances for a simulator that is not the prototype. The figures go into the test
// summaries (tests/integration/results/Scenarios.*.json) and the table of docs/results.md.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

struct CellRun {
  nlohmann::json report;
  fs::path run_dir;
};

// One whole-cell run in lockstep, headless; the report (asserts it completed).
::testing::AssertionResult run_cell(const TestEnvironment& env, const std::string& name,
                                    const std::vector<std::string>& arguments, CellRun& run) {
  launch::ProcessGroup group(env.group_options());
  run.run_dir = env.log_directory() / name;
  const fs::path report_path = run.run_dir / "report.json";
  std::vector<std::string> all{"--lockstep", "--headless", "--run-dir", run.run_dir.string(), "--report",
                               report_path.string()};
  all.insert(all.end(), arguments.begin(), arguments.end());
  launch::ProcessSpec spec = launcher_process(env, all);
  spec.name = "launcher";
  group.start(spec);
  const auto status = group.wait_exit("launcher", 600s);
  if (!status) return ::testing::AssertionFailure() << name << ": the launcher did not finish within 600 s";
  if (!fs::exists(report_path)) {
    return ::testing::AssertionFailure() << name << ": no report\n" << group.stderr_tail("launcher", 30);
  }
  run.report = nlohmann::json::parse(read_text(report_path));
  if (exit_code(status) != 0 || !run.report["completed"].get<bool>()) {
    std::ostringstream events;
    for (const auto& e : run.report["safety_events"]) events << "\n  " << e["text"].get<std::string>();
    return ::testing::AssertionFailure() << name << ": not completed (exit " << exit_code(status) << ", "
                                         << run.report["end_reason"].get<std::string>() << ")" << events.str();
  }
  return ::testing::AssertionSuccess();
}

double max_of(const nlohmann::json& values) {
  double m = 0.0;
  for (const auto& v : values) m = std::max(m, v.get<double>());
  return m;
}

// PCE versus PC2+ (docs/design/reference-results.md "Position control"): with the total mass known, the
// platform sinks with the payload through the cable elasticity (seed: about 10 mm per 100 kg,
// 15-20 mm spread over 366 / 488 / 615 kg); PCE's elongation compensation keeps the height within
// about 4 mm. Height error = SimTruth z minus the setpoint z, mean over the second half of the
// ROMP test trajectory (F_b).
TEST(Scenarios, PceKeepsThePlatformHeightAcrossLoadsPc2PlusSinks) {
  TestEnvironment env("romp");
  TestSummary summary;
  const std::vector<std::pair<std::string, double>> loads{{"MP", 366.0}, {"MPM1", 488.0}, {"MPM2", 615.0}};
  std::map<std::string, std::vector<double>> height;  // architecture -> mean z error per load [m]
  for (const char* architecture : {"PC2+", "PCE"}) {
    for (const auto& [load, mass] : loads) {
      CellRun run;
      const std::string name = std::string(architecture) + "-" + load;
      ASSERT_TRUE(run_cell(env, name,
                           {"--program", "romp-test-trajectory", "--load", load, "--architecture", architecture,
                            "--known-mass", std::to_string(mass)},
                           run));
      const double z = run.report["cartesian_error_m"]["mean"][2].get<double>();
      height[architecture].push_back(z);
      summary[name + "_height_error_mm"] = 1e3 * z;
      summary[name + "_max_cartesian_error_mm"] = 1e3 * max_of(run.report["cartesian_error_m"]["max"]);
      EXPECT_FALSE(run.report["tension_n"]["any_slack"].get<bool>()) << name;
    }
  }
  const auto spread = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  const double pc2p_spread = spread(height["PC2+"]);
  const double pce_spread = spread(height["PCE"]);
  const double sink_per_100kg = (height["PC2+"][0] - height["PC2+"][2]) / (615.0 - 366.0) * 100.0;
  summary["pc2plus_spread_mm"] = 1e3 * pc2p_spread;
  summary["pce_spread_mm"] = 1e3 * pce_spread;
  summary["pc2plus_sink_mm_per_100kg"] = 1e3 * sink_per_100kg;
  // PC2+: lower with every load, 5-15 mm per 100 kg (seed: about 10).
  EXPECT_LT(height["PC2+"][1], height["PC2+"][0]);
  EXPECT_LT(height["PC2+"][2], height["PC2+"][1]);
  EXPECT_GT(sink_per_100kg, 0.005);
  EXPECT_LT(sink_per_100kg, 0.015);
  // PCE: within 5 mm across the loads, and clearly tighter than PC2+ (seed: 4 versus 15-20 mm).
  EXPECT_LT(pce_spread, 0.005);
  EXPECT_GT(pc2p_spread, 0.010);
  EXPECT_GT(pc2p_spread, 3.0 * pce_spread);
}

// Joint errors of the PD family (docs/design/reference-results.md "Position control"): PC1-PD's static error grows with the load;
// PC2 (platform mass only) removes part of it; PC3-PD (estimated mass) is the most accurate PD
// variant. Largest motor error over the second half of the test trajectory [deg].
TEST(Scenarios, JointErrorsOfThePdFamilyFollowTheSeed) {
  TestEnvironment env("romp");
  TestSummary summary;
  std::map<std::string, double> max_deg;
  for (const auto& [architecture, load] : std::vector<std::pair<std::string, std::string>>{
           {"PC1", "MP"}, {"PC1", "MPM2"}, {"PC2", "MPM2"}, {"PC3", "MPM2"}}) {
    CellRun run;
    const std::string name = architecture + "-PD-" + load;
    ASSERT_TRUE(run_cell(env, name,
                         {"--program", "romp-test-trajectory", "--load", load, "--architecture", architecture,
                          "--controller", "PD"},
                         run));
    max_deg[name] = max_of(run.report["joint_error_deg"]["max"]);
    summary[name + "_joint_max_deg"] = max_deg[name];
    summary[name + "_joint_rms_max_deg"] = max_of(run.report["joint_error_deg"]["rms"]);
  }
  EXPECT_GT(max_deg["PC1-PD-MPM2"], 1.2 * max_deg["PC1-PD-MP"]) << "PC1-PD: the static error grows with the load";
  EXPECT_LT(max_deg["PC2-PD-MPM2"], max_deg["PC1-PD-MPM2"]) << "PC2's feedforward removes part of it";
  EXPECT_LT(max_deg["PC3-PD-MPM2"], max_deg["PC2-PD-MPM2"]) << "PC3-PD is the most accurate PD variant";
}

// Pick and place with PC3's mass tracking (issue: scenario tests): the ROMP program picks plate M1
// with the magnets, carries it and sets it down, then the same with M2 (centre of mass off-axis);
// cdpr-estimation follows the mass changes, each part event records the plate and its estimated
// mass, and the control keeps tracking with the plate on, no cable slack. The control is PCE on top
// of PC3 (`--pce-mass estimate`: the feedforward mass is the payload estimate, as in PC3, and the
// cables' elastic stretch is compensated). The plates rest on stands (the plant): a set-down hands
// the plate's weight over to the stand as the platform comes down, a pick takes it over as the
// platform lifts. Before the stands, the magnets let a carried plate go in the air and the
// released weight threw the elastic platform up: cable 3 from 111 N to 24 N within 20 ms near
// M2's stand (a cable-failure stop) in about one run of ten. Measured over fourteen runs: lowest
// true tension 84-157 N, Cartesian error at most 18.3 mm, no safety event. While a plate is carried
// the loaded platform oscillates slightly and the estimate is valid only in short windows
// ("platform acceleration too high"); a record without a settled estimate within 20 s is flagged
// `mass_settled: false` and carries the last valid estimate (one run of fourteen: M1 107.0 kg). The
// settled estimates come during the lift and the carry, not at rest, and read low: over fourteen
// runs M1 109.5-119.7 kg (122), M2 229.6-254.9 kg (249). Held to 15 % when settled, 20 % when not.
TEST(Scenarios, PickAndPlaceOfM1AndM2WithPc3TracksTheMassChanges) {
  TestEnvironment env("romp");
  TestSummary summary;
  CellRun run;
  ASSERT_TRUE(run_cell(env, "pick-place-PCE-estimate",
                       {"--program", "romp-pick-place", "--architecture", "PCE", "--pce-mass", "estimate"}, run));
  const fs::path parts = run.run_dir / "parts.jsonl";
  ASSERT_TRUE(fs::exists(parts));
  std::vector<nlohmann::json> records;
  std::istringstream lines(read_text(parts));
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) records.push_back(nlohmann::json::parse(line));
  }
  summary["parts"] = records;
  int settled = 0;
  for (const nlohmann::json& r : records) settled += r.value("mass_settled", false) ? 1 : 0;
  summary["records_from_settled_estimates"] = settled;
  summary["max_cartesian_error_mm"] = 1e3 * max_of(run.report["cartesian_error_m"]["max"]);
  summary["tension_min_n"] = run.report["tension_n"]["min"];
  summary["safety_events"] = run.report["safety_events"];
  const CellModel& cell = test::cell("romp");
  const auto plate_mass = [&](const std::string& id) {
    for (const Plate& plate : cell.plates) {
      if (plate.id == id) return plate.mass;
    }
    return 0.0;
  };
  // picked M1, placed M1, picked M2, placed M2
  ASSERT_EQ(records.size(), 4u) << read_text(parts);
  const std::vector<std::pair<std::string, std::string>> expected{
      {"picked", "M1"}, {"placed", "M1"}, {"picked", "M2"}, {"placed", "M2"}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& r = records[i];
    EXPECT_EQ(r["event"].get<std::string>(), expected[i].first) << r.dump();
    EXPECT_EQ(r["plate_id"].get<std::string>(), expected[i].second) << r.dump();
    const double truth = plate_mass(expected[i].second);  // [kg]
    ASSERT_GT(truth, 0.0);
    EXPECT_TRUE(r["mass_estimated"].get<bool>()) << r.dump();
    const double tolerance = r.value("mass_settled", false) ? 0.15 : 0.2;  // [-] of the truth
    EXPECT_NEAR(r["mass_kg"].get<double>(), truth, tolerance * truth) << r.dump();
  }
  EXPECT_FALSE(run.report["tension_n"]["any_slack"].get<bool>());
  EXPECT_LT(max_of(run.report["cartesian_error_m"]["max"]), 0.05) << "[m] PC3 keeps tracking with the plates";
}

}  // namespace
}  // namespace cdpr::integration
