// cdpr-trajectory as a real process with cdpr-sim (lockstep) and cdpr-control:
//  (1) ROWC rowc-test-line runs to completion, SimTruth follows the setpoint, MotionStatus line and
//      progress advance, the jet IoCommands come where the program has them;
//  (2) ROMP: a bad program sent over DDS is refused with line:column, the loaded one stays, the
//      platform does not move; requests in the wrong state and a move-to outside the workspace are
//      refused with a reason; a `cdpr motion` CLI round trip (status / load) against the service;
//  (3) ROWC pause -> stops at rest on the path, resume continues to the end;
//  (4) ROWC SafetyState STOPPING (written by the test) -> the cell's stop profile, start refused
//      until NORMAL, then a new start begins at the measured pose (no jump).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/stop_profile.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

Vec3 vec3(const double (&v)[3]) { return {v[0], v[1], v[2]}; }
Vec3 linear(const double (&v)[6]) { return {v[0], v[1], v[2]}; }

struct StatusCopy {
  std::uint64_t cycle = 0;
  cdpr_MotionState state = cdpr_MOTION_STATE_IDLE;
  std::string program_name;
  int line = 0;
  int line_count = 0;
  double progress = 0.0;
  std::string error_text;
  int error_line = 0;
  int error_column = 0;
  std::uint64_t last_request_id = 0;
  bool accepted = false;
  std::string reason;
};

// The processes of one test and the test's DDS endpoints, with bookkeeping of every cycle.
class Rig {
 public:
  explicit Rig(const std::string& cell_name)
      : cell(test::cell(cell_name)), env(cell_name), group(env.group_options()) {
    // cdpr-trajectory is a lockstep follower: one setpoint per cycle however loaded the machine (a
    // service that skipped a cycle would leave the cycle before a stop unseen).
    group.start(sim_process(env, {.mode = "lockstep",
                                  .lockstep_timeout_ms = 200,
                                  .extra = {"--lockstep-follow", "setpoint", "--lockstep-follow-timeout-ms", "200"}}));
    if (cell.force_sensors.present) {
      group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
    } else {
      group.start(env.service("control", {"--architecture", "TC1"}));
    }
    group.start(env.service("trajectory"));
    probe = std::make_unique<DdsProbe>(env, cell.control.rate);
    loop = std::make_unique<DriveLoop>(*probe);
    statuses.emplace(probe->reader<cdpr_MotionStatus>(64));
    setpoints.emplace(probe->reader<cdpr_PlatformSetpoint>(4000));
    truths.emplace(probe->reader<cdpr_SimTruth>(4000));
    io_commands.emplace(probe->reader<cdpr_IoCommand>(64));
    requests.emplace(probe->writer<cdpr_MotionRequest>());
  }

  ::testing::AssertionResult start() {
    const auto ready = group.wait_ready({"sim", "control", "trajectory"}, kReadyTimeout);
    if (!ready) return ::testing::AssertionFailure() << ready.message;
    if (!loop->wait_for_sim(kDiscoveryTimeout, cell.force_sensors.present)) {
      return ::testing::AssertionFailure() << "no sim";
    }
    if (!requests->wait_for_readers(1, kDiscoveryTimeout)) {
      return ::testing::AssertionFailure() << "cdpr-trajectory's MotionRequest reader not matched";
    }
    start_position = vec3(loop->first_truth().position);
    // Let the service publish its first setpoints and status.
    if (!observe_until([&] { return have_setpoint && have_status; }, 2000)) {
      return ::testing::AssertionFailure() << "no PlatformSetpoint / MotionStatus from cdpr-trajectory";
    }
    return ::testing::AssertionSuccess();
  }

  // Drains the test's readers (called for every DriveState the loop sees).
  void drain() {
    std::array<cdpr_PlatformSetpoint, 64> sp{};
    for (;;) {
      const auto r = setpoints->take_all(sp);
      for (std::size_t i = 0; i < r.count; ++i) {
        setpoint_by_cycle[sp[i].cycle] = sp[i];
        if (sp[i].mode == cdpr_MOTION_MODE_STOPPING) {
          if (stopping_setpoints == 0) {
            stop_begin = vec3(last_setpoint.position);
            stop_from = last_setpoint;
            stop_first_cycle = sp[i].cycle;
          }
          stop_last_cycle = sp[i].cycle;
          ++stopping_setpoints;
        }
        last_setpoint = sp[i];
        have_setpoint = true;
      }
      if (r.count < sp.size()) break;
    }
    std::array<cdpr_SimTruth, 64> tr{};
    for (;;) {
      const auto r = truths->take_all(tr);
      for (std::size_t i = 0; i < r.count; ++i) {
        last_truth = tr[i];
        truth_position_min = truth_position_min.cwiseMin(vec3(tr[i].position));
        truth_position_max = truth_position_max.cwiseMax(vec3(tr[i].position));
        const auto it = setpoint_by_cycle.find(tr[i].cycle);
        if (track && it != setpoint_by_cycle.end()) {
          const double e = (vec3(tr[i].position) - vec3(it->second.position)).norm();
          max_tracking_error = std::max(max_tracking_error, e);
          sum_tracking_error += e;
          ++tracking_samples;
        }
      }
      if (r.count < tr.size()) break;
    }
    // Keep the map bounded: forget setpoints far behind the truth.
    while (setpoint_by_cycle.size() > 3000) setpoint_by_cycle.erase(setpoint_by_cycle.begin());
    std::array<dds::OwnedSample<cdpr_MotionStatus>, 16> st;
    for (;;) {
      const auto r = statuses->take_all(std::span(st));
      for (std::size_t i = 0; i < r.count; ++i) {
        const cdpr_MotionStatus& s = *st[i];
        StatusCopy c{s.cycle, s.state, std::string(dds::view(s.program_name)), s.line, s.line_count, s.progress,
                     std::string(dds::view(s.error_text)), s.error_line, s.error_column, s.last_request_id,
                     static_cast<bool>(s.last_request_accepted), std::string(dds::view(s.last_request_reason))};
        if (c.state == cdpr_MOTION_STATE_RUNNING) {
          work_offsets_seen.emplace(s.work_offset, std::string(dds::view(s.work_piece)));
          if (s.work_offset == 3) work_origin_g56 = Vec3(s.work_origin[0], s.work_origin[1], s.work_origin[2]);
          lines_seen.insert(c.line);
          if (c.progress + 1e-12 < last_running_progress) progress_monotonic = false;
          last_running_progress = c.progress;
        }
        status = c;
        have_status = true;
      }
      if (r.count < st.size()) break;
    }
    std::array<cdpr_IoCommand, 16> io{};
    for (;;) {
      const auto r = io_commands->take_all(io);
      for (std::size_t i = 0; i < r.count; ++i) {
        io_seen.push_back(io[i]);
        io_line.push_back(status.line);
      }
      if (r.count < io.size()) break;
    }
  }

  // Observes DriveStates (at most `cycles`) until `done` holds; true if it did.
  template <class Done>
  bool observe_until(Done&& done, std::uint64_t cycles, std::chrono::seconds timeout = 120s) {
    bool reached = false;
    (void)loop->observe(cycles, timeout, [&](const cdpr_DriveState&) {
      drain();
      reached = done();
      return reached;
    });
    if (!reached) {
      drain();
      reached = done();
    }
    return reached;
  }

  // Writes a request and waits for the MotionStatus that echoes it.
  std::optional<StatusCopy> request(cdpr_MotionRequestKind kind, const std::string& name = {},
                                    const std::string& text = {}, const Vec6& target = Vec6::Zero()) {
    dds::OwnedSample<cdpr_MotionRequest> r;
    r->request_id = ++next_request_id;
    r->kind = kind;
    dds::assign_string(r->program_name, name);
    dds::assign_string(r->program_text, text);
    for (int k = 0; k < 6; ++k) r->target_pose[k] = target(k);
    dds::assign_string(r->operator_id, "integration-test");
    if (requests->write(*r) != dds::WriteResult::ok) return std::nullopt;
    const std::uint64_t id = r->request_id;
    if (!observe_until([&] { return status.last_request_id == id; }, 60000)) return std::nullopt;
    return status;
  }

  bool wait_state(cdpr_MotionState state, std::uint64_t cycles) {
    return observe_until([&] { return status.state == state; }, cycles);
  }

  double setpoint_speed() const { return linear(last_setpoint.twist).norm(); }

  std::set<std::pair<int, std::string>> work_offsets_seen;  // (MotionStatus.work_offset, work_piece) running
  Vec3 work_origin_g56 = Vec3::Zero();

  const CellModel& cell;
  TestEnvironment env;
  launch::ProcessGroup group;
  std::unique_ptr<DdsProbe> probe;
  std::unique_ptr<DriveLoop> loop;
  std::optional<dds::Reader<cdpr_MotionStatus>> statuses;
  std::optional<dds::Reader<cdpr_PlatformSetpoint>> setpoints;
  std::optional<dds::Reader<cdpr_SimTruth>> truths;
  std::optional<dds::Reader<cdpr_IoCommand>> io_commands;
  std::optional<dds::Writer<cdpr_MotionRequest>> requests;

  Vec3 start_position = Vec3::Zero();
  std::map<std::uint64_t, cdpr_PlatformSetpoint> setpoint_by_cycle;
  cdpr_PlatformSetpoint last_setpoint{};
  bool have_setpoint = false;
  cdpr_SimTruth last_truth{};
  Vec3 truth_position_min = Vec3::Constant(1e300);
  Vec3 truth_position_max = Vec3::Constant(-1e300);
  bool track = false;
  double max_tracking_error = 0.0;
  double sum_tracking_error = 0.0;
  std::uint64_t tracking_samples = 0;
  std::uint64_t stopping_setpoints = 0;
  std::uint64_t stop_first_cycle = 0;
  std::uint64_t stop_last_cycle = 0;
  Vec3 stop_begin = Vec3::Zero();  // setpoint position just before the first STOPPING setpoint
  cdpr_PlatformSetpoint stop_from{};  // the setpoint just before the first STOPPING one (the stop's start)
  StatusCopy status;
  bool have_status = false;
  std::set<int> lines_seen;
  double last_running_progress = 0.0;
  bool progress_monotonic = true;
  std::vector<cdpr_IoCommand> io_seen;
  std::vector<int> io_line;
  std::uint64_t next_request_id = 1000;
};

// A short ROWC program along the test line: 0.3 m out at 0.1 m/s and back.
constexpr const char* kRowcShort =
    "(short line)\n"
    "G21 G90 G61\n"
    "G1 X1800 F6000\n"
    "G1 X1500\n"
    "M2\n";

TEST(TrajectoryService, RowcTestLineRunsToCompletionAndTheTruthFollows) {
  Rig rig("rowc");
  ASSERT_TRUE(rig.start());
  TestSummary summary;
  const auto load = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "rowc-test-line");
  ASSERT_TRUE(load);
  ASSERT_TRUE(load->accepted) << load->reason;
  EXPECT_EQ(load->state, cdpr_MOTION_STATE_LOADED);
  EXPECT_GT(load->line_count, 5);
  rig.track = true;
  const auto start = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(start);
  ASSERT_TRUE(start->accepted) << start->reason;
  const std::uint64_t start_cycle = rig.loop->last_state().cycle;
  ASSERT_TRUE(rig.observe_until(
      [&] { return rig.status.state == cdpr_MOTION_STATE_LOADED && rig.status.progress >= 1.0; }, 40000, 170s))
      << "program did not finish; state " << rig.status.state << " progress " << rig.status.progress;
  const std::uint64_t end_cycle = rig.loop->last_state().cycle;
  (void)rig.observe_until([] { return false; }, 250);  // settle
  EXPECT_TRUE(rig.status.error_text.empty()) << rig.status.error_text;
  EXPECT_TRUE(rig.progress_monotonic);
  EXPECT_GE(rig.lines_seen.size(), 3U) << "MotionStatus.line did not advance";
  // The jet: M8 then M9 (IO_APPLY_WATER_JET), on before off.
  int jet_on = -1, jet_off = -1;
  for (std::size_t i = 0; i < rig.io_seen.size(); ++i) {
    if ((rig.io_seen[i].apply_mask & cdpr_IO_APPLY_WATER_JET) == 0) continue;
    if (rig.io_seen[i].water_jet_on && jet_on < 0) jet_on = static_cast<int>(i);
    if (!rig.io_seen[i].water_jet_on && jet_on >= 0 && jet_off < 0) jet_off = static_cast<int>(i);
  }
  EXPECT_GE(jet_on, 0) << "no jet-on IoCommand";
  EXPECT_GT(jet_off, jet_on) << "no jet-off IoCommand after the jet-on";
  // The platform went along the line x 0.8 .. 2.2 m and came back to x = 1.5.
  EXPECT_LT(rig.truth_position_min.x(), 0.81);
  EXPECT_GT(rig.truth_position_max.x(), 2.19);
  EXPECT_NEAR(rig.last_truth.position[0], 1.5, 0.005);
  const double mean = rig.sum_tracking_error / static_cast<double>(std::max<std::uint64_t>(rig.tracking_samples, 1));
  // ROWC TC1 along the line: measured 20.3 mm max, 3.9 mm mean on a quiet machine, 38 mm max on a
  // loaded one (setpoints that reach control late are held: the one-clock gap, docs/design/architecture.md "One clock").
  EXPECT_LT(rig.max_tracking_error, 0.06) << "[m] |SimTruth - setpoint| max";
  summary["cell"] = "rowc";
  summary["program_cycles"] = end_cycle - start_cycle;
  summary["max_tracking_error_m"] = rig.max_tracking_error;
  summary["mean_tracking_error_m"] = mean;
  summary["tracking_samples"] = rig.tracking_samples;
  summary["lines_seen"] = rig.lines_seen.size();
  summary["io_commands"] = rig.io_seen.size();
  std::printf("rowc-test-line: %llu cycles, tracking error max %.4f mm, mean %.4f mm over %llu samples\n",
              static_cast<unsigned long long>(end_cycle - start_cycle), rig.max_tracking_error * 1e3, mean * 1e3,
              static_cast<unsigned long long>(rig.tracking_samples));
}

TEST(TrajectoryService, RowcMotionStatusNamesTheActiveWorkOffset) {
  Rig rig("rowc");
  ASSERT_TRUE(rig.start());
  // Pane 1 (G55), pane 2 (G56), then back home in cell coordinates (G54).
  const std::string text = "G21 G90 G61 F6000\nG55 G1 X100 Z100\nG56 G1 X100 Z100\nG54 G1 X1500 Z590\nM2\n";
  const auto load = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "panes.ngc", text);
  ASSERT_TRUE(load);
  ASSERT_TRUE(load->accepted) << load->reason;
  const auto start = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(start);
  ASSERT_TRUE(start->accepted) << start->reason;
  ASSERT_TRUE(rig.observe_until(
      [&] { return rig.status.state == cdpr_MOTION_STATE_LOADED && rig.status.progress >= 1.0; }, 20000, 120s))
      << "program did not finish; state " << rig.status.state << " progress " << rig.status.progress;
  EXPECT_TRUE(rig.status.error_text.empty()) << rig.status.error_text;
  EXPECT_TRUE(rig.work_offsets_seen.count({2, "pane 1"})) << "G55 pane 1 not reported";
  EXPECT_TRUE(rig.work_offsets_seen.count({3, "pane 2"})) << "G56 pane 2 not reported";
  EXPECT_TRUE(rig.work_offsets_seen.count({1, ""})) << "G54 not reported";
  EXPECT_NEAR((rig.work_origin_g56 - Vec3(1.3, 0.35, 0.7)).norm(), 0.0, 1e-12);
  // The platform went to pane 2's (100, 100) mm: x = 1.4 m at z = 0.8 m.
  EXPECT_GT(rig.truth_position_max.x(), 1.39);
  EXPECT_GT(rig.truth_position_max.z(), 0.79);
}

TEST(TrajectoryService, RompRefusesBadRequestsAndTheCliTalksToIt) {
  Rig rig("romp");
  ASSERT_TRUE(rig.start());
  TestSummary summary;
  const Vec3 p0 = rig.start_position;

  // Wrong state: nothing loaded, not paused, no dead-man.
  const auto start = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(start);
  EXPECT_FALSE(start->accepted);
  EXPECT_NE(start->reason.find("no program loaded"), std::string::npos) << start->reason;
  const auto resume = rig.request(cdpr_MOTION_REQUEST_RESUME);
  ASSERT_TRUE(resume);
  EXPECT_FALSE(resume->accepted);
  EXPECT_NE(resume->reason.find("not paused"), std::string::npos) << resume->reason;
  const auto teleop = rig.request(cdpr_MOTION_REQUEST_TELEOP_ON);
  ASSERT_TRUE(teleop);
  EXPECT_FALSE(teleop->accepted);
  EXPECT_NE(teleop->reason.find("dead-man"), std::string::npos) << teleop->reason;

  // A good program, then a bad one: refused with line:column, the good one stays loaded.
  const std::string good = "G21 G91 G61\nG1 Z-20 F600\nG1 Z20\nM2\n";
  const auto loaded = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "good.ngc", good);
  ASSERT_TRUE(loaded);
  ASSERT_TRUE(loaded->accepted) << loaded->reason;
  const std::string bad = "G21 G90\nG1 X0 Y-120 Z1500 F600\nG1 X5000 F600\nM2\n";
  const auto refused = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "bad.ngc", bad);
  ASSERT_TRUE(refused);
  EXPECT_FALSE(refused->accepted);
  EXPECT_EQ(refused->error_line, 3) << refused->error_text;
  EXPECT_GT(refused->error_column, 0) << refused->error_text;
  EXPECT_NE(refused->error_text.find("bad.ngc:3:"), std::string::npos) << refused->error_text;
  EXPECT_NE(refused->reason.find("bad.ngc:3:"), std::string::npos) << refused->reason;
  EXPECT_EQ(refused->program_name, "good.ngc");
  EXPECT_EQ(refused->state, cdpr_MOTION_STATE_LOADED);

  // Move-to outside the workspace (z = 5 m).
  const auto move = rig.request(cdpr_MOTION_REQUEST_MOVE_TO, {}, {}, (Vec6() << 0.0, -0.12, 5.0, 0, 0, 0).finished());
  ASSERT_TRUE(move);
  EXPECT_FALSE(move->accepted);
  EXPECT_NE(move->reason.find("outside the workspace"), std::string::npos) << move->reason;

  // The `cdpr motion` CLI against the running service.
  const std::filesystem::path cdpr = binary_dir() / "services" / "tools" / "cdpr";
  ASSERT_TRUE(std::filesystem::exists(cdpr)) << cdpr;
  const std::string prefix = "env -u CYCLONEDDS_URI CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string() + " " +
                             cdpr.string() + " motion ";
  const std::string where = " --cell " + cell_file("romp").string() + " --domain " + std::to_string(rig.env.domain_id()) +
                            " --partition " + rig.env.partition() + " --timeout 60";
  // The CLI runs while the lockstep loop is observed on another thread (control keeps answering
  // by itself; the observer only drains).
  std::atomic<bool> cli_done{false};
  int code_status = -1, code_bad = -1, code_good = -1;
  std::string out_status, out_bad, out_good;
  const std::filesystem::path bad_file = rig.env.log_directory() / "bad_cli.ngc";
  const std::filesystem::path good_file = rig.env.log_directory() / "good_cli.ngc";
  std::ofstream(bad_file) << bad;
  std::ofstream(good_file) << good;
  std::thread cli([&] {
    out_status = run_command(prefix + "status --json" + where, code_status);
    out_bad = run_command(prefix + "load " + bad_file.string() + where, code_bad);
    out_good = run_command(prefix + "load " + good_file.string() + where, code_good);
    cli_done = true;
  });
  (void)rig.observe_until([&] { return cli_done.load(); }, 1000000, 150s);
  cli.join();
  EXPECT_EQ(code_status, 0) << out_status;
  EXPECT_NE(out_status.find("\"state\": \"LOADED\""), std::string::npos) << out_status;
  EXPECT_NE(out_status.find("good.ngc"), std::string::npos) << out_status;
  EXPECT_EQ(code_bad, 1) << out_bad;
  EXPECT_NE(out_bad.find("refused"), std::string::npos) << out_bad;
  EXPECT_NE(out_bad.find(":3:"), std::string::npos) << out_bad;
  EXPECT_EQ(code_good, 0) << out_good;
  EXPECT_NE(out_good.find("accepted"), std::string::npos) << out_good;
  EXPECT_EQ(rig.status.program_name, good_file.string());

  // Nothing moved: the setpoint stayed a hold at the start pose and the platform stayed put.
  (void)rig.observe_until([] { return false; }, 100);
  EXPECT_EQ(rig.last_setpoint.mode, cdpr_MOTION_MODE_IDLE);
  EXPECT_LT(linear(rig.last_setpoint.twist).norm(), 1e-12);
  const double excursion = std::max((rig.truth_position_max - p0).cwiseAbs().maxCoeff(),
                                    (rig.truth_position_min - p0).cwiseAbs().maxCoeff());
  EXPECT_LT(excursion, 0.002) << "[m] the platform moved";
  EXPECT_LT((vec3(rig.last_setpoint.position) - p0).norm(), 0.005) << "[m] hold setpoint away from the platform";
  summary["cell"] = "romp";
  summary["excursion_m"] = excursion;
  summary["hold_setpoint_offset_m"] = (vec3(rig.last_setpoint.position) - p0).norm();
  summary["bad_program_error"] = refused->error_text;
  summary["move_to_reason"] = move->reason;
}

TEST(TrajectoryService, RowcPauseStopsAtRestAndResumeRunsToTheEnd) {
  Rig rig("rowc");
  ASSERT_TRUE(rig.start());
  TestSummary summary;
  const auto load = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "short.ngc", kRowcShort);
  ASSERT_TRUE(load);
  ASSERT_TRUE(load->accepted) << load->reason;
  rig.track = true;
  const auto start = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(start && start->accepted);
  ASSERT_TRUE(rig.observe_until([&] { return rig.setpoint_speed() > 0.095; }, 5000)) << "not cruising";
  const auto pause = rig.request(cdpr_MOTION_REQUEST_PAUSE);
  ASSERT_TRUE(pause);
  ASSERT_TRUE(pause->accepted) << pause->reason;
  ASSERT_TRUE(rig.wait_state(cdpr_MOTION_STATE_PAUSED, 2000));
  (void)rig.observe_until([] { return false; }, 50);  // the setpoints of the cycles after the status
  const double paused_progress = rig.status.progress;
  EXPECT_GT(paused_progress, 0.0);
  EXPECT_LT(paused_progress, 1.0);
  EXPECT_EQ(rig.last_setpoint.mode, cdpr_MOTION_MODE_HOLD);
  EXPECT_LT(rig.setpoint_speed(), 1e-9);
  // At rest: the platform settles and stays (0.5 s).
  (void)rig.observe_until([] { return false; }, 100);
  const Vec3 paused_at = vec3(rig.last_truth.position);
  (void)rig.observe_until([] { return false; }, 250);
  const double drift = (vec3(rig.last_truth.position) - paused_at).norm();
  const double truth_speed = linear(rig.last_truth.twist).norm();
  EXPECT_LT(drift, 0.001) << "[m] moved while paused";
  EXPECT_LT(truth_speed, 0.005) << "[m/s] not at rest while paused";
  EXPECT_NEAR(rig.last_truth.position[1], 0.35, 0.005);  // on the line
  EXPECT_EQ(rig.status.state, cdpr_MOTION_STATE_PAUSED);
  EXPECT_NEAR(rig.status.progress, paused_progress, 1e-9);
  const auto resume = rig.request(cdpr_MOTION_REQUEST_RESUME);
  ASSERT_TRUE(resume);
  ASSERT_TRUE(resume->accepted) << resume->reason;
  ASSERT_TRUE(rig.observe_until(
      [&] { return rig.status.state == cdpr_MOTION_STATE_LOADED && rig.status.progress >= 1.0; }, 10000));
  (void)rig.observe_until([] { return false; }, 250);
  EXPECT_GT(rig.truth_position_max.x(), 1.795);  // reached X1800 after the resume
  EXPECT_NEAR(rig.last_truth.position[0], 1.5, 0.003);
  EXPECT_LT(rig.max_tracking_error, 0.06);
  summary["paused_progress"] = paused_progress;
  summary["pause_drift_m"] = drift;
  summary["pause_truth_speed_m_s"] = truth_speed;
  summary["max_tracking_error_m"] = rig.max_tracking_error;
  std::printf("pause: progress %.3f, drift %.3f mm, speed %.4f m/s; tracking max %.3f mm\n", paused_progress,
              drift * 1e3, truth_speed, rig.max_tracking_error * 1e3);
}

// Publishes SafetyState (seq +1) every 20 ms: the sim's drives need a fresh one once they saw any.
class SafetyPublisher {
 public:
  explicit SafetyPublisher(const DdsProbe& probe) : writer_(probe.writer<cdpr_SafetyState>()) {
    thread_ = std::thread([this] {
      while (!stop_) {
        publish();
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~SafetyPublisher() {
    stop_ = true;
    thread_.join();
  }
  void set(cdpr_SafetyStateKind state) {
    state_ = state;
    publish();
  }

 private:
  void publish() {
    std::lock_guard lock(mutex_);
    dds::OwnedSample<cdpr_SafetyState> s;
    s->seq = ++seq_;
    s->state = state_.load();
    s->stop_category = s->state == cdpr_SAFETY_NORMAL ? cdpr_STOP_CATEGORY_NONE : cdpr_STOP_CATEGORY_SS1;
    s->latched = s->state != cdpr_SAFETY_NORMAL;
    s->reset_allowed = false;
    (void)writer_.write(*s);
  }
  dds::Writer<cdpr_SafetyState> writer_;
  std::mutex mutex_;
  std::atomic<cdpr_SafetyStateKind> state_{cdpr_SAFETY_NORMAL};
  std::atomic<bool> stop_{false};
  std::uint64_t seq_ = 0;
  std::thread thread_;
};

TEST(TrajectoryService, RowcSafetyStoppingUsesTheStopProfileAndRefusesStartUntilNormal) {
  Rig rig("rowc");
  ASSERT_TRUE(rig.start());
  TestSummary summary;
  SafetyPublisher safety(*rig.probe);
  const auto load = rig.request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, "short.ngc", kRowcShort);
  ASSERT_TRUE(load && load->accepted);
  const auto start = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(start && start->accepted) << (start ? start->reason : "");
  ASSERT_TRUE(rig.observe_until([&] { return rig.setpoint_speed() > 0.095; }, 5000)) << "not cruising";
  const double v0 = rig.setpoint_speed();
  const Vec3 p_stop0 = vec3(rig.last_setpoint.position);
  safety.set(cdpr_SAFETY_STOPPING);
  rig.stopping_setpoints = 0;
  // The stop profile: setpoints in STOPPING mode, then at rest.
  ASSERT_TRUE(rig.observe_until(
      [&] { return rig.stopping_setpoints > 0 && rig.last_setpoint.mode != cdpr_MOTION_MODE_STOPPING; }, 3000))
      << "no stop profile";
  const double stop_seconds =
      static_cast<double>(rig.stop_last_cycle - rig.stop_first_cycle) / rig.cell.control.rate;
  const double stop_distance = (vec3(rig.last_setpoint.position) - rig.stop_begin).norm();
  const double stop_lag = (rig.stop_begin - p_stop0).norm();  // [m] travelled before the service saw STOPPING
  EXPECT_EQ(rig.last_setpoint.mode, cdpr_MOTION_MODE_HOLD);
  EXPECT_LT(rig.setpoint_speed(), 1e-9);
  // The service plans the stop from its last PROGRAM setpoint (speed and acceleration along the path):
  // that may still be on the ramp to the feed when STOPPING arrives.
  ASSERT_EQ(rig.stop_from.mode, cdpr_MOTION_MODE_PROGRAM);
  ASSERT_EQ(rig.stop_from.cycle + 1, rig.stop_first_cycle)
      << "the setpoint before the stop was not seen; cycles seen before the first STOPPING one: "
      << ::testing::PrintToString([&] {
           std::vector<std::uint64_t> seen;
           for (std::uint64_t c = rig.stop_first_cycle - 5; c < rig.stop_first_cycle; ++c) {
             if (rig.setpoint_by_cycle.contains(c)) seen.push_back(c);
           }
           return seen;
         }());
  const Vec3 v_from = linear(rig.stop_from.twist);
  const double v_stop = v_from.norm();
  const double a_stop = v_from.normalized().dot(linear(rig.stop_from.acceleration));
  EXPECT_GE(v_stop, v0 - 1e-9);
  StopProfile expected;
  (void)time_optimal_stop(v_stop, a_stop, rig.cell.stop.jerk_limit, rig.cell.stop.deceleration_limit, expected);
  // The stop starts on the cycle the STOPPING state is taken (a few cycles after it is written).
  EXPECT_NEAR(stop_seconds, expected.total, 0.015) << "[s] stop duration";
  EXPECT_NEAR(stop_distance, expected.distance, 0.004) << "[m] stop distance (from the last PROGRAM setpoint)";
  // Start refused while not NORMAL.
  const auto refused = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(refused);
  EXPECT_FALSE(refused->accepted);
  EXPECT_NE(refused->reason.find("safety state STOPPING"), std::string::npos) << refused->reason;
  (void)rig.observe_until([] { return false; }, 250);
  const double truth_speed = linear(rig.last_truth.twist).norm();
  EXPECT_LT(truth_speed, 0.005) << "[m/s] not at rest after the stop";
  // NORMAL again: nothing moves by itself; a new start begins at the measured pose.
  safety.set(cdpr_SAFETY_NORMAL);
  (void)rig.observe_until([] { return false; }, 100);
  EXPECT_LT(rig.setpoint_speed(), 1e-9);
  const Vec3 truth_before = vec3(rig.last_truth.position);
  const std::uint64_t restart_cycle = rig.last_truth.cycle;
  const auto again = rig.request(cdpr_MOTION_REQUEST_START);
  ASSERT_TRUE(again);
  ASSERT_TRUE(again->accepted) << again->reason;
  (void)rig.observe_until([] { return false; }, 5);
  // The first program setpoints are at the platform (no jump), within control's hold error.
  double first_offset = 1e9;
  for (const auto& [cycle, sp] : rig.setpoint_by_cycle) {
    if (cycle >= restart_cycle && sp.mode == cdpr_MOTION_MODE_PROGRAM) {
      first_offset = (vec3(sp.position) - truth_before).norm();
      break;
    }
  }
  EXPECT_LT(first_offset, 0.003) << "[m] the restarted program jumped";
  const auto abort = rig.request(cdpr_MOTION_REQUEST_ABORT);
  ASSERT_TRUE(abort && abort->accepted);
  summary["v0_m_s"] = v0;
  summary["stop_start_speed_m_s"] = v_stop;
  summary["stop_start_acceleration_m_s2"] = a_stop;
  summary["stop_seconds"] = stop_seconds;
  summary["stop_expected_seconds"] = expected.total;
  summary["stop_distance_m"] = stop_distance;
  summary["stop_expected_distance_m"] = expected.distance;
  summary["restart_offset_m"] = first_offset;
  summary["stop_lag_m"] = stop_lag;
  std::printf("safety stop from %.3f m/s, %.3f m/s^2: %.3f s (expected %.3f), %.1f mm (expected %.1f); restart offset "
              "%.2f mm\n",
              v_stop, a_stop, stop_seconds, expected.total, stop_distance * 1e3, expected.distance * 1e3, first_offset * 1e3);
}

}  // namespace
}  // namespace cdpr::integration
