// `cdpr calibrate manual` against a running ROMP cell (cdpr-sim with its home stops and
// cdpr-control; lockstep, so that a busy 2-core machine cannot make control miss a realtime
// deadline: the tool and control's request timeout run on the wall clock): the tool's CalibrationTorque requests drive the motors through control, the
// platform rests on the stops without lifting, the recorded pre-tensions are those of motors
// winding in against their friction, the calibration file loads, and control returns to position
// control. Refusals (platform away from home) and a killed tool end in position control too.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/plant/static_equilibrium.hpp"
#include "cdpr/runtime/calibration/manual_calibration_client.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A ROMP cell with the home stops, observed while the tool runs.
struct CalibrationCell {
  explicit CalibrationCell(const std::string& start_pose = {})
      : cell(test::cell("romp")), env("romp"), group(env.group_options()) {
    SimArguments sim;
    sim.mode = "lockstep";
    sim.lockstep_timeout_ms = 500;
    sim.start_pose = start_pose;
    sim.extra = {"--home-stops"};
    group.start(sim_process(env, sim));
    group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
    probe = std::make_unique<DdsProbe>(env, cell.control.rate);
    truths.emplace(probe->reader<cdpr_SimTruth>());
    statuses.emplace(probe->reader<cdpr_ControlStatus>());
    states.emplace(probe->reader<cdpr_DriveState>());
  }

  // Ready services and a ControlStatus (control answering), then `settle` of holding.
  bool start(std::chrono::milliseconds settle = 1500ms) {
    const auto ready = group.wait_ready({"sim", "control"}, kReadyTimeout);
    if (!ready) {
      ADD_FAILURE() << ready.message;
      return false;
    }
    if (!observe_until([&] { return have_status && have_truth; }, 30s)) return false;
    (void)observe_until([] { return false; }, settle);
    sto_seen = false;  // a realtime start may trip once before control answers in time
    return true;
  }

  void poll() {
    cdpr_SimTruth t{};
    if (truths->take_latest(t).count > 0) {
      truth = t;
      have_truth = true;
      z_max = std::max(z_max, t.position[2]);
      z_min = std::min(z_min, t.position[2]);
    }
    cdpr_ControlStatus c{};
    if (statuses->take_latest(c).count > 0) {
      status = c;
      have_status = true;
      if (c.mode == cdpr_CONTROL_MODE_CALIBRATION_TORQUE) ++torque_cycles;
    }
    cdpr_DriveState d{};
    if (states->take_latest(d).count > 0) {
      drive = d;
      if (d.sto) sto_seen = true;
    }
  }

  template <typename Done>
  bool observe_until(Done done, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll();
      if (done()) return true;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }

  // Runs `arguments` of the cdpr tool while observing; returns its output.
  std::string tool(const std::string& arguments, int& code, std::chrono::seconds timeout = 120s) {
    const std::filesystem::path cdpr = binary_dir() / "services" / "tools" / "cdpr";
    const std::string command = "env -u CYCLONEDDS_URI CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string() + " " +
                                cdpr.string() + " " + arguments + " --cell " + cell_file("romp").string() +
                                " --domain " + std::to_string(env.domain_id()) + " --partition " + env.partition();
    std::atomic<bool> done{false};
    std::string out;
    std::thread runner([&] {
      out = run_command(command, code);
      done = true;
    });
    (void)observe_until([&] { return done.load(); }, timeout);
    runner.join();
    return out;
  }

  void reset_extremes() {
    z_max = -1e300;
    z_min = 1e300;
  }

  const CellModel& cell;
  TestEnvironment env;
  launch::ProcessGroup group;
  std::unique_ptr<DdsProbe> probe;
  std::optional<dds::Reader<cdpr_SimTruth>> truths;
  std::optional<dds::Reader<cdpr_ControlStatus>> statuses;
  std::optional<dds::Reader<cdpr_DriveState>> states;
  cdpr_SimTruth truth{};
  cdpr_ControlStatus status{};
  cdpr_DriveState drive{};
  bool have_truth = false, have_status = false, sto_seen = false;
  std::uint64_t torque_cycles = 0;
  double z_max = -1e300, z_min = 1e300;  // [m] of the true P
};

TEST(ManualCalibrationClient, AStalledCallerDoesNotStepTheReleaseTorque) {
  // The release ramps control's holding torques to zero in 2 s. A caller that stalls for 1 s
  // (a loaded gateway) must not step the torque by half of it: the procedure's clock advances by
  // at most kMaxProcedureStep per update.
  const CellModel& cell = test::cell("romp");
  runtime::ManualCalibrationClient client(cell, 1.0, 7);
  cdpr_DriveState drive{};
  cdpr_ControlStatus status{};
  status.calibration_session = 7;
  status.mode = cdpr_CONTROL_MODE_CALIBRATION_TORQUE;
  for (int i = 0; i < kCableCount; ++i) status.tau[i] = 0.8;  // [N·m] held by position control
  double now = 100.0;
  const auto tau0 = [](const cdpr_CalibrationTorque& r) { return r.tau[0]; };
  double previous = tau0(client.update(now, drive, nullptr, status, false));
  for (int k = 0; k < 10; ++k) {
    now += 0.02;
    previous = tau0(client.update(now, drive, nullptr, status, false));
  }
  ASSERT_FALSE(client.finished()) << client.failure();
  ASSERT_EQ(client.output().step, calibration::ManualCalibrationStep::kRelease);
  EXPECT_LT(previous, 0.8);
  EXPECT_GT(previous, 0.7);
  now += 1.0;  // the stall
  const double after = tau0(client.update(now, drive, nullptr, status, false));
  EXPECT_NEAR(previous - after, 0.8 * runtime::kMaxProcedureStep / 2.0, 1e-9) << "[N·m] one bounded step";
  // Regular updates go on ramping at 0.4 N·m/s.
  now += 0.02;
  const double next = tau0(client.update(now, drive, nullptr, status, false));
  EXPECT_NEAR(after - next, 0.8 * 0.02 / 2.0, 1e-9);
}

TEST(ManualCalibration, RompRecordsPretensionsOnTheHomeStopsThroughControl) {
  CalibrationCell rig;
  ASSERT_TRUE(rig.start());
  TestSummary summary;
  const CellModel& cell = rig.cell;
  const double home_z = cell.home.position.z();
  ASSERT_EQ(rig.status.mode, cdpr_CONTROL_MODE_POSITION);
  rig.reset_extremes();

  const std::filesystem::path out_file = rig.env.log_directory() / "calibration.textproto";
  int code = -1;
  const std::string out =
      rig.tool("calibrate manual --confirm-home --json --out " + out_file.string(), code);
  ASSERT_EQ(code, 0) << out;
  const auto brace = out.find('{');
  ASSERT_NE(brace, std::string::npos) << out;
  const nlohmann::json result = nlohmann::json::parse(out.substr(brace));
  ASSERT_EQ(result.at("calibration_tensions").size(), 8u) << out;
  ASSERT_EQ(result.at("home_motor_angles").size(), 8u) << out;

  // Control applied the tool's torques, and the platform stayed on the stops.
  EXPECT_GT(rig.torque_cycles, 500u) << "[cycles] ControlStatus in calibration torque mode";
  EXPECT_FALSE(rig.sto_seen);
  EXPECT_LT(rig.z_max - home_z, 0.5e-3) << "[m] the platform lifted off the home stops";
  EXPECT_GT(rig.z_min - home_z, -3e-3) << "[m] the platform sank below the stops";

  // Each motor ended stuck after winding in against its Coulomb friction F_c:
  // (1 N·m - F_c) / (r_w / N) <= t < 1 N·m / (r_w / N) (a frictionless drive: 667 N).
  const CableVector rho = length_per_radian(cell);
  // The encoders at home agree with the elastic cable model for the recorded tensions: the
  // unstrained length s = g / (1 + t / (E S)) (g: dead length + IGM length at home), so
  // q_home = q_home,cell + (s_home - s) / (r_w / N) (docs/design/model.md "Elastic cables", plant.hpp).
  CableGeometry geometry;
  geometry.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, cell.home, geometry), GeometryStatus::kOk);
  const CableVector s_home = home_unstrained_lengths(cell, cell.kinematic_model);
  CableVector t_cal, q_home;
  for (int i = 0; i < kCableCount; ++i) {
    t_cal(i) = result["calibration_tensions"][static_cast<std::size_t>(i)].get<double>();
    q_home(i) = result["home_motor_angles"][static_cast<std::size_t>(i)].get<double>();
    const double fc = cell.drives[static_cast<std::size_t>(i)].coulomb_friction;
    EXPECT_GT(t_cal(i), (1.0 - fc) / rho(i) - 15.0) << "cable " << i + 1;
    EXPECT_LT(t_cal(i), 1.0 / rho(i)) << "cable " << i + 1;
    const auto& cable = cell.cables[static_cast<std::size_t>(i)];
    const double g = cable.dead_length + geometry.length(i);
    const double s = g / (1.0 + t_cal(i) / cable.axial_stiffness());
    const double expected = cell.home_motor_angles(i) + (s_home(i) - s) / rho(i);
    EXPECT_NEAR(q_home(i), expected, 0.2e-3 / rho(i)) << "cable " << i + 1 << " [rad] (0.2 mm of cable)";
  }

  // The calibration file holds the record and loads over the cell file.
  CellModel calibrated = cell;
  ASSERT_NO_THROW(runtime::load_calibration(out_file.string(), calibrated));
  EXPECT_LT((calibrated.calibration_tensions - t_cal).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((calibrated.home_motor_angles - q_home).cwiseAbs().maxCoeff(), 1e-9);

  // Control is back in position control, holding the platform at home.
  ASSERT_TRUE(rig.observe_until([&] { return rig.status.mode == cdpr_CONTROL_MODE_POSITION; }, 2s));
  (void)rig.observe_until([] { return false; }, 1s);
  EXPECT_FALSE(rig.drive.sto);
  EXPECT_LT(std::abs(rig.truth.position[2] - home_z), 2e-3);
  summary["torque_cycles"] = rig.torque_cycles;
  summary["lift_mm"] = 1e3 * (rig.z_max - home_z);
  summary["sink_mm"] = 1e3 * (home_z - rig.z_min);
  for (int i = 0; i < kCableCount; ++i) {
    summary["t_cal_n"].push_back(t_cal(i));
    summary["q_home_rad"].push_back(q_home(i));
  }
  std::printf("[calibration] t_cal [N]:");
  for (int i = 0; i < kCableCount; ++i) std::printf(" %.1f", t_cal(i));
  std::printf("; lift %.3f mm, sink %.3f mm\n", 1e3 * (rig.z_max - home_z), 1e3 * (home_z - rig.z_min));
}

TEST(ManualCalibration, ControlRefusesAPlatformAwayFromHomeAndAKilledToolEndsInPositionControl) {
  {
    CalibrationCell away("0,0.2,1.5175,0,0,0");  // 320 mm from home
    ASSERT_TRUE(away.start());
    int code = -1;
    const std::string out = away.tool("calibrate manual --confirm-home", code);
    EXPECT_EQ(code, 1) << out;
    EXPECT_NE(out.find("not at the home pose"), std::string::npos) << out;
    EXPECT_EQ(away.torque_cycles, 0u);
    EXPECT_EQ(away.status.mode, cdpr_CONTROL_MODE_POSITION);
    EXPECT_EQ(away.status.calibration_refusal, cdpr_CALIBRATION_REFUSAL_NOT_AT_HOME);
    EXPECT_FALSE(away.sto_seen);
  }
  CalibrationCell rig;
  ASSERT_TRUE(rig.start());
  // SIGKILL 3 s into the procedure (letting the platform down): no more requests.
  std::string killed_out;
  {
    const std::filesystem::path cdpr = binary_dir() / "services" / "tools" / "cdpr";
    const std::string command = "env -u CYCLONEDDS_URI CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string() +
                                " timeout -s KILL 3 " + cdpr.string() + " calibrate manual --confirm-home --cell " +
                                cell_file("romp").string() + " --domain " + std::to_string(rig.env.domain_id()) +
                                " --partition " + rig.env.partition();
    std::atomic<bool> done{false};
    int killed_code = -1;
    std::thread runner([&] {
      killed_out = run_command(command, killed_code);
      done = true;
    });
    ASSERT_TRUE(rig.observe_until([&] { return rig.status.mode == cdpr_CONTROL_MODE_CALIBRATION_TORQUE; }, 10s))
        << "the second run did not reach torque mode";
    const std::uint32_t session = rig.status.calibration_session;
    ASSERT_TRUE(rig.observe_until([&] { return done.load(); }, 30s));
    runner.join();
    EXPECT_NE(killed_code, 0) << killed_out;
    const auto killed_at = Clock::now();
    ASSERT_TRUE(rig.observe_until([&] { return rig.status.mode == cdpr_CONTROL_MODE_POSITION; }, 2s));
    const double back_after = std::chrono::duration<double>(Clock::now() - killed_at).count();
    EXPECT_LT(back_after, 1.0) << "[s] position control after the tool was killed";
    EXPECT_EQ(rig.status.calibration_session, session);
    EXPECT_EQ(rig.status.calibration_refusal, cdpr_CALIBRATION_REFUSAL_REQUEST_LOST);
  }
  (void)rig.observe_until([] { return false; }, 1500ms);
  EXPECT_FALSE(rig.sto_seen);
  EXPECT_LT(std::abs(rig.truth.position[2] - rig.cell.home.position.z()), 2e-3) << "[m] held at home again";
}

}  // namespace
}  // namespace cdpr::integration
