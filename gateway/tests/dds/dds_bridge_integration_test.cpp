// cdpr-gateway --cell against real processes: cdpr-sim (lockstep) and cdpr-control on ROMP, the
// gateway as its own process, a Foxglove WebSocket client and a DDS probe in the test.
//  - /cell/snapshot: the pose agrees with SimTruth, tensions are measured, non-zero and agree
//    with the true tensions; /cell/geometry comes from the cell file;
//  - an operator's e-stop over the WebSocket appears on DDS as SafetyRequest EMERGENCY_STOP with
//    the authenticated name;
//  - a viewer's teleop is refused and nothing is written on TeleopCommand / MotionRequest;
//  - an operator's single dead-man input (then silence) becomes TELEOP_ON and a TeleopCommand
//    stream repeated by the gateway (same seq) until the lease times out, then one stop
//    (dead-man released, zero twist) and nothing more;
//  - /cell/scene: the stands of the cell file under the plates at rest, the plates on them;
//  - /log: the log lines of the services (here cdpr-sim's answer to a SimCommand) arrive as
//    foxglove.Log with level, name, message and time.
// There is no cdpr-estimation / cdpr-trajectory here: the test stands in for trajectory with one
// PlatformSetpoint at the true start pose (control holds it), so the snapshot's pose comes from
// the setpoint (pose_source SETPOINT) and is checked against the simulation truth.
// The audit trail: cdpr-recorder records every line of the gateway's --audit-log file as an
// /AuditRecord message (DDS AuditRecord), read back from the MCAP file.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <span>
#include <thread>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/mcap/mcap_reader.hpp"
#include "cdpr/proto/recording.pb.h"
#include "cdpr/proto/hmi.pb.h"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cdpr/model/plate_poses.hpp"
#include "example_cell_messages.hpp"
#include "foxglove/SceneUpdate.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove_test_client.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
using gateway::testing::FoxgloveTestClient;

constexpr double kPositionTolerance = 0.010;    // [m] snapshot pose vs SimTruth (control holds within ~5 mm)
constexpr double kAngleTolerance = 0.02;        // [rad]
constexpr const char* kViewerToken = "viewer-token-0123456789abcdef";
constexpr const char* kOperatorToken = "operator-token-0123456789abcdef";
constexpr const char* kMaintainerToken = "maintainer-token-0123456789abcdef";

launch::ProcessSpec gateway_process(const TestEnvironment& env, const std::filesystem::path& tokens,
                                    std::vector<std::string> extra = {}) {
  std::vector<std::string> arguments{"--bind", "127.0.0.1", "--port", "0", "--tokens", tokens.string(),
                                     "--snapshot-rate", "50"};
  arguments.insert(arguments.end(), extra.begin(), extra.end());
  launch::ProcessSpec spec = env.service("gateway", std::move(arguments));
  spec.executable = CDPR_GATEWAY_EXECUTABLE;
  return spec;
}

// The port from the gateway's "listening on http://127.0.0.1:PORT" log line (0 if not found in time).
std::uint16_t gateway_port(launch::ProcessGroup& group, std::chrono::seconds timeout) {
  const auto info = group.info("gateway");
  const std::regex pattern(R"(listening on http://127\.0\.0\.1:([0-9]+))");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& log : {info.stdout_log, info.stderr_log}) {
      std::ifstream file(log);
      std::stringstream text;
      text << file.rdbuf();
      const std::string content = text.str();
      std::smatch match;
      if (std::regex_search(content, match, pattern)) return static_cast<std::uint16_t>(std::stoi(match[1]));
    }
    std::this_thread::sleep_for(50ms);
  }
  return 0;
}

struct Client {
  std::unique_ptr<FoxgloveTestClient> client;
  nlohmann::json advertise;
};

// The test's token file, owner-only as the gateway requires: "ROLE NAME TOKEN" lines.
std::filesystem::path write_tokens(const TestEnvironment& env, const std::string& lines) {
  const auto tokens = env.log_directory() / "gateway.tokens";
  std::ofstream(tokens) << lines;
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  return tokens;
}

// cdpr-sim (lockstep), cdpr-control (PCE with the platform's mass) and cdpr-gateway with one viewer
// token on the ROMP cell; the gateway's port, or 0 after a failure (reported).
std::uint16_t start_sim_control_gateway(const TestEnvironment& env, launch::ProcessGroup& group) {
  const CellModel& cell = test::cell("romp");
  group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 200}));
  group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
  group.start(gateway_process(env, write_tokens(env, std::string("viewer vera ") + kViewerToken + "\n")));
  const auto ready = group.wait_ready({"sim", "control", "gateway"}, kReadyTimeout);
  if (!ready) {
    ADD_FAILURE() << ready.message;
    return 0;
  }
  const std::uint16_t port = gateway_port(group, 15s);
  if (port == 0) ADD_FAILURE() << "no 'listening on' line in the gateway log";
  return port;
}


Client connect(std::uint16_t port, const std::string& token) {
  Client c;
  auto result = FoxgloveTestClient::connect(port, token);
  if (!result.client) {
    ADD_FAILURE() << "connect failed: " << result.error << " (HTTP " << result.http_status << ")";
    return c;
  }
  c.client = std::move(result.client);
  EXPECT_TRUE(c.client->read_op("serverInfo", 5s));
  auto advertise = c.client->read_op("advertise", 5s);
  EXPECT_TRUE(advertise);
  if (advertise) c.advertise = *advertise;
  return c;
}

double angle_between(const hmi::Quaternion& q, const double (&wxyz)[4]) {
  const Eigen::Quaterniond a(q.w(), q.x(), q.y(), q.z());
  const Eigen::Quaterniond b(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  return a.normalized().angularDistance(b.normalized());
}

TEST(GatewayDdsBridge, SnapshotEstopAndViewerTeleopAgainstSimAndControl) {
  const CellModel& cell = test::cell("romp");
  TestSummary summary;
  TestEnvironment env("romp");
  const auto tokens = env.log_directory() / "gateway.tokens";
  std::ofstream(tokens) << "viewer vera " << kViewerToken << "\noperator olga " << kOperatorToken << "\n";
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);

  launch::ProcessGroup group(env.group_options());
  group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 200}));
  group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
  group.start(gateway_process(env, tokens));
  const auto ready = group.wait_ready({"sim", "control", "gateway"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;

  DdsProbe probe(env);
  auto truths = probe.reader<cdpr_SimTruth>(2048);  // deep: the truth of the snapshot's own cycle
  auto safety_requests = probe.reader<cdpr_SafetyRequest>(8);
  auto teleop_commands = probe.reader<cdpr_TeleopCommand>(64);
  auto motion_requests = probe.reader<cdpr_MotionRequest>(8);
  auto setpoints = probe.writer<cdpr_PlatformSetpoint>();

  // Stand-in for cdpr-trajectory: hold the true start pose.
  ASSERT_TRUE(truths.wait_for_data(kDiscoveryTimeout)) << "no SimTruth";
  cdpr_SimTruth truth{};
  ASSERT_GT(truths.take_latest(truth).count, 0U);
  ASSERT_TRUE(setpoints.wait_for_readers(2, kDiscoveryTimeout)) << "control and gateway should read PlatformSetpoint";
  cdpr_PlatformSetpoint setpoint{};
  setpoint.cycle = truth.cycle;
  for (int i = 0; i < 3; ++i) setpoint.position[i] = truth.position[i];
  for (int i = 0; i < 4; ++i) setpoint.orientation[i] = truth.orientation[i];
  setpoint.mode = cdpr_MOTION_MODE_HOLD;
  ASSERT_EQ(setpoints.write(setpoint), dds::WriteResult::ok);
  ASSERT_TRUE(setpoints.wait_for_acknowledgments(5s));

  const std::uint16_t port = gateway_port(group, 15s);
  ASSERT_NE(port, 0) << "no 'listening on' line in the gateway log";
  summary["gateway_port"] = port;

  // --- /cell/geometry and /cell/snapshot ------------------------------------------------------
  Client op = connect(port, kOperatorToken);
  ASSERT_TRUE(op.client);
  const std::uint32_t snapshot_channel = FoxgloveTestClient::channel_id(op.advertise, "/cell/snapshot");
  const std::uint32_t geometry_channel = FoxgloveTestClient::channel_id(op.advertise, "/cell/geometry");
  ASSERT_NE(snapshot_channel, 0U);
  ASSERT_NE(geometry_channel, 0U);
  ASSERT_TRUE(op.client->subscribe(2, geometry_channel));
  const auto geometry_data = op.client->read_message_data(2, 5s);
  ASSERT_TRUE(geometry_data) << "no /cell/geometry";
  hmi::CellGeometry geometry;
  ASSERT_TRUE(geometry.ParseFromString(geometry_data->payload));
  EXPECT_EQ(geometry.cell_name(), cell.name);
  ASSERT_EQ(geometry.cables_size(), kCableCount);
  EXPECT_NEAR(geometry.cables(0).exit_point().x(), cell.exit_points(0, 0), 1e-12);
  EXPECT_EQ(geometry.magnets_size(), static_cast<int>(cell.magnets.size()));

  ASSERT_TRUE(op.client->subscribe(1, snapshot_channel));
  hmi::CellSnapshot snapshot;
  bool found = false;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  int snapshots = 0;
  while (!found && std::chrono::steady_clock::now() < deadline) {
    const auto data = op.client->read_message_data(1, 2s);
    if (!data) continue;
    ASSERT_TRUE(snapshot.ParseFromString(data->payload));
    ++snapshots;
    // Every input of this test's cell present: the setpoint pose, control figures, measured tensions.
    found = snapshot.pose_source() == hmi::POSE_SOURCE_SETPOINT && snapshot.cycle() > setpoint.cycle + 50 &&
            snapshot.has_control() && snapshot.cables_size() == kCableCount && snapshot.cables(0).tension_measured();
  }
  ASSERT_TRUE(found) << "no snapshot with the setpoint pose, control figures and measured tensions after "
                     << snapshots << " snapshots (last: cycle " << snapshot.cycle() << ", control "
                     << snapshot.has_control() << ")";
  // The truth of the snapshot's cycle (or the nearest one kept): no timing in the comparison.
  {
    std::vector<cdpr_SimTruth> history(2048);
    std::uint64_t best = ~0ULL;
    for (;;) {
      const auto taken = truths.take_all(std::span(history));
      for (std::size_t i = 0; i < taken.count; ++i) {
        const std::uint64_t c = history[i].cycle;
        const std::uint64_t distance = c > snapshot.cycle() ? c - snapshot.cycle() : snapshot.cycle() - c;
        if (distance < best) {
          best = distance;
          truth = history[i];
        }
      }
      if (taken.count < history.size()) break;
    }
    summary["truth_cycle_distance"] = best;
  }
  EXPECT_TRUE(snapshot.simulated());
  const auto& p = snapshot.pose_estimate().position();
  const double position_error =
      std::hypot(p.x() - truth.position[0], p.y() - truth.position[1], p.z() - truth.position[2]);
  const double angle_error = angle_between(snapshot.pose_estimate().orientation(), truth.orientation);
  EXPECT_LT(position_error, kPositionTolerance) << "[m] snapshot pose vs SimTruth";
  EXPECT_LT(angle_error, kAngleTolerance) << "[rad] snapshot orientation vs SimTruth";
  ASSERT_EQ(snapshot.cables_size(), kCableCount);
  double max_tension_error = 0.0;
  for (int i = 0; i < kCableCount; ++i) {
    const auto& c = snapshot.cables(i);
    EXPECT_TRUE(c.tension_measured()) << "cable " << i + 1;
    EXPECT_GT(c.tension(), cell.tension.min * 0.5) << "cable " << i + 1;
    EXPECT_NEAR(c.tension(), truth.tension[i], 0.1 * truth.tension[i] + 5.0 * cell.force_sensors.noise_sigma + 1.0)
        << "cable " << i + 1;
    max_tension_error = std::max(max_tension_error, std::abs(c.tension() - truth.tension[i]));
    EXPECT_DOUBLE_EQ(c.tension_max(), cell.tension.max);
    const auto& d = c.direction();
    EXPECT_NEAR(std::sqrt(d.x() * d.x() + d.y() * d.y() + d.z() * d.z()), 1.0, 1e-9);
    EXPECT_TRUE(c.has_tangent_point());
    EXPECT_GT(c.length(), 0.0);
  }
  EXPECT_EQ(snapshot.safety().state(), hmi::SAFETY_STATE_UNKNOWN);  // no cdpr-safety in this test
  EXPECT_EQ(snapshot.motion().state(), hmi::MOTION_STATE_UNKNOWN);  // no cdpr-trajectory
  EXPECT_EQ(snapshot.plates_size(), static_cast<int>(cell.plates.size()));
  EXPECT_TRUE(snapshot.has_control());
  summary["snapshots_read"] = snapshots;
  summary["position_error_m"] = position_error;
  summary["angle_error_rad"] = angle_error;
  summary["max_tension_error_n"] = max_tension_error;
  summary["snapshot_cycle"] = snapshot.cycle();
  summary["truth_cycle"] = truth.cycle;

  // --- viewer teleop: refused, nothing on DDS ---------------------------------------------------
  Client viewer = connect(port, kViewerToken);
  ASSERT_TRUE(viewer.client);
  ASSERT_TRUE(viewer.client->advertise(1, "/operator/teleop", "cdpr.hmi.TeleopInput"));
  ASSERT_TRUE(viewer.client->publish(1, gateway::testing::example_teleop(1, true)));
  const auto status = viewer.client->read_op("status", 5s);
  ASSERT_TRUE(status) << "no status message for the viewer's teleop";
  EXPECT_EQ(status->at("level"), 2);
  EXPECT_NE(status->at("message").get<std::string>().find("operator or maintainer role"), std::string::npos)
      << status->at("message");
  EXPECT_FALSE(teleop_commands.wait_for_data(1s)) << "a TeleopCommand was written for a viewer";
  EXPECT_FALSE(motion_requests.wait_for_data(100ms)) << "a MotionRequest was written for a viewer";

  // --- operator teleop: one held input, then silence ----------------------------------------------
  // The gateway repeats the held input (the browser's stream may stall for a few frames) for at
  // most its lease timeout (250 ms by default), then releases the lease and sends the stop.
  ASSERT_TRUE(op.client->advertise(4, "/operator/teleop", "cdpr.hmi.TeleopInput"));
  ASSERT_TRUE(op.client->publish(4, gateway::testing::example_teleop(7, true)));
  ASSERT_TRUE(motion_requests.wait_for_data(5s)) << "no MotionRequest TELEOP_ON for the operator's dead-man";
  {
    dds::OwnedSample<cdpr_MotionRequest> on;
    ASSERT_GT(motion_requests.take_latest(on).count, 0U);
    EXPECT_EQ(on->kind, cdpr_MOTION_REQUEST_TELEOP_ON);
  }
  std::vector<cdpr_TeleopCommand> stream;
  const auto stream_deadline = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < stream_deadline && (stream.empty() || stream.back().dead_man)) {
    (void)teleop_commands.wait_for_data(200ms);
    std::array<cdpr_TeleopCommand, 64> taken{};
    const auto result = teleop_commands.take_all(std::span(taken));
    stream.insert(stream.end(), taken.begin(), taken.begin() + static_cast<std::ptrdiff_t>(result.count));
  }
  ASSERT_FALSE(stream.empty()) << "no TeleopCommand for the operator's dead-man";
  std::size_t held = 0;
  for (const cdpr_TeleopCommand& c : stream) {
    if (!c.dead_man) break;
    ++held;
    EXPECT_EQ(c.seq, 7U) << "a repeated TeleopCommand carries the seq of the input it repeats";
    EXPECT_DOUBLE_EQ(c.twist[0], 0.5);
    EXPECT_EQ(std::string(c.operator_id), "olga");
  }
  summary["teleop_held_samples"] = held;
  EXPECT_GE(held, 3U) << "the held input was not repeated while the lease was valid";
  ASSERT_FALSE(stream.back().dead_man) << "no stop after the lease timed out";
  EXPECT_EQ(held + 1, stream.size()) << "TeleopCommand after the stop";
  for (const double v : stream.back().twist) EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(teleop_commands.wait_for_data(500ms)) << "TeleopCommand written after the stop";
  {
    const auto off = motion_requests.wait_for_data(2s);
    ASSERT_TRUE(off) << "no TELEOP_OFF after the lease timed out";
    dds::OwnedSample<cdpr_MotionRequest> request;
    ASSERT_GT(motion_requests.take_latest(request).count, 0U);
    EXPECT_EQ(request->kind, cdpr_MOTION_REQUEST_TELEOP_OFF);
  }

  // --- a refused TELEOP_ON is sent again with the next input --------------------------------------
  // (after a lease timeout the operator's next input may reach cdpr-trajectory while the cell is
  // still decelerating from the stop; the test answers as trajectory would: refused).
  auto motion_statuses = probe.writer<cdpr_MotionStatus>();
  ASSERT_TRUE(motion_statuses.wait_for_readers(1, kDiscoveryTimeout)) << "the gateway's MotionStatus reader";
  ASSERT_TRUE(op.client->publish(4, gateway::testing::example_teleop(8, true)));
  ASSERT_TRUE(motion_requests.wait_for_data(5s)) << "no TELEOP_ON for the new dead-man input";
  std::uint64_t refused_id = 0;
  {
    dds::OwnedSample<cdpr_MotionRequest> on;
    ASSERT_GT(motion_requests.take_latest(on).count, 0U);
    ASSERT_EQ(on->kind, cdpr_MOTION_REQUEST_TELEOP_ON);
    refused_id = on->request_id;
  }
  {
    dds::OwnedSample<cdpr_MotionStatus> answer;
    answer->state = cdpr_MOTION_STATE_IDLE;
    answer->last_request_id = refused_id;
    answer->last_request_accepted = false;
    dds::assign_string(answer->last_request_reason, "teleop refused: teleop stopping (wait for the stop)");
    ASSERT_EQ(motion_statuses.write(*answer), dds::WriteResult::ok);
  }
  // The bridge reads MotionStatus at its snapshot rate; the held stick keeps sending inputs (as the
  // HMI does, every 50 ms here, within the 250 ms lease) until one of them carries the retry, so a
  // loaded machine that delays the refusal does not end the stream before the bridge has seen it.
  bool retried = false;
  std::uint64_t retried_id = 0;
  std::uint64_t seq = 9;
  const auto retry_deadline = std::chrono::steady_clock::now() + 5s;
  while (!retried && std::chrono::steady_clock::now() < retry_deadline) {
    ASSERT_TRUE(op.client->publish(4, gateway::testing::example_teleop(seq++, true)));
    if (!motion_requests.wait_for_data(50ms)) continue;
    std::array<dds::OwnedSample<cdpr_MotionRequest>, 8> requests;
    const auto taken = motion_requests.take_all(std::span(requests));
    for (std::size_t i = 0; i < taken.count; ++i) {  // every request (a TELEOP_OFF may follow at once)
      if (requests[i]->kind == cdpr_MOTION_REQUEST_TELEOP_ON && requests[i]->request_id != refused_id) {
        retried = true;
        retried_id = requests[i]->request_id;
      }
    }
  }
  EXPECT_TRUE(retried) << "the refused TELEOP_ON was not sent again with the next dead-man input";
  summary["teleop_on_retried_id"] = retried_id;
  // Silence again: the lease times out, the stop and TELEOP_OFF follow; drain them.
  const auto drain_deadline = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < drain_deadline) {
    std::array<cdpr_TeleopCommand, 64> taken{};
    (void)teleop_commands.take_all(std::span(taken));
    dds::OwnedSample<cdpr_MotionRequest> request;
    (void)motion_requests.take_latest(request);
    std::this_thread::sleep_for(100ms);
  }

  // --- operator e-stop: SafetyRequest on DDS ------------------------------------------------------
  ASSERT_TRUE(safety_requests.wait_for_writers(1, kDiscoveryTimeout)) << "the gateway's SafetyRequest writer";
  ASSERT_TRUE(op.client->advertise(3, "/operator/safety", "cdpr.hmi.SafetyCommand"));
  ASSERT_TRUE(op.client->publish(3, gateway::testing::example_safety_command(hmi::SAFETY_ACTION_ESTOP)));
  ASSERT_TRUE(safety_requests.wait_for_data(5s)) << "no SafetyRequest after the e-stop";
  dds::OwnedSample<cdpr_SafetyRequest> request;
  ASSERT_GT(safety_requests.take_latest(request).count, 0U);
  EXPECT_EQ(request->kind, cdpr_SAFETY_REQUEST_EMERGENCY_STOP);
  EXPECT_EQ(dds::view(request->operator_id), "olga");
  EXPECT_GT(request->request_id, 0U);
  summary["estop_reason"] = std::string(dds::view(request->reason));

  op.client.reset();
  viewer.client.reset();
  const auto forced = group.stop_all();
  EXPECT_TRUE(std::find(forced.begin(), forced.end(), "gateway") == forced.end()) << "the gateway needed SIGKILL";
  const auto info = group.info("gateway");
  ASSERT_TRUE(info.exit_code.has_value()) << "gateway did not exit normally";
  EXPECT_EQ(*info.exit_code, 0);
}

// A maintainer starts the guided manual calibration from the HMI channel: the gateway runs the
// procedure (CalibrationTorque through cdpr-control), the snapshot shows its steps and the result,
// and the calibration file is written. The platform rests on the simulated home stops.
TEST(GatewayDdsBridge, AMaintainerRunsTheManualCalibrationOnTheHomeStops) {
  const CellModel& cell = test::cell("romp");
  TestSummary summary;
  TestEnvironment env("romp");
  const auto tokens = env.log_directory() / "gateway.tokens";
  std::ofstream(tokens) << "maintainer max " << kMaintainerToken << "\n";
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const auto out_file = env.log_directory() / "calibration.textproto";

  launch::ProcessGroup group(env.group_options());
  SimArguments sim{.mode = "lockstep", .lockstep_timeout_ms = 500};
  sim.extra = {"--home-stops"};
  group.start(sim_process(env, sim));
  group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
  group.start(gateway_process(env, tokens, {"--calibration-out", out_file.string()}));
  const auto ready = group.wait_ready({"sim", "control", "gateway"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  const std::uint16_t port = gateway_port(group, 15s);
  ASSERT_NE(port, 0) << "no 'listening on' line in the gateway log";

  Client max = connect(port, kMaintainerToken);
  ASSERT_TRUE(max.client);
  const std::uint32_t snapshot_channel = FoxgloveTestClient::channel_id(max.advertise, "/cell/snapshot");
  ASSERT_NE(snapshot_channel, 0U);
  ASSERT_TRUE(max.client->subscribe(1, snapshot_channel));
  // Control answering: a snapshot with control figures first.
  hmi::CellSnapshot snapshot;
  bool live = false;
  for (auto deadline = std::chrono::steady_clock::now() + 20s; !live && std::chrono::steady_clock::now() < deadline;) {
    const auto data = max.client->read_message_data(1, 2s);
    live = data && snapshot.ParseFromString(data->payload) && snapshot.has_control() && snapshot.cycle() > 500;
  }
  ASSERT_TRUE(live) << "no snapshot with control figures";
  EXPECT_FALSE(snapshot.has_calibration());

  ASSERT_TRUE(max.client->advertise(5, "/operator/calibration", "cdpr.hmi.CalibrationCommand"));
  ASSERT_TRUE(max.client->publish(5, gateway::testing::example_calibration_command()));
  std::set<std::string> steps;
  bool finished = false;
  for (auto deadline = std::chrono::steady_clock::now() + 90s;
       !finished && std::chrono::steady_clock::now() < deadline;) {
    const auto data = max.client->read_message_data(1, 2s);
    if (!data || !snapshot.ParseFromString(data->payload) || !snapshot.has_calibration()) continue;
    const auto& c = snapshot.calibration();
    steps.insert(c.step());
    finished = !c.active() && (c.step() == "done" || !c.failure().empty());
  }
  ASSERT_TRUE(finished) << "the calibration did not finish; steps seen: " << steps.size();
  const auto& result = snapshot.calibration();
  ASSERT_EQ(result.failure(), "");
  EXPECT_EQ(result.step(), "done");
  EXPECT_EQ(result.maintainer(), "max");
  for (const char* step : {"release", "ramp", "settle", "record"}) EXPECT_TRUE(steps.contains(step)) << step;
  ASSERT_EQ(result.tensions_size(), kCableCount);
  ASSERT_EQ(result.home_motor_angles_size(), kCableCount);
  EXPECT_EQ(result.file(), out_file.string());
  const auto written = runtime::read_calibration(out_file);
  ASSERT_TRUE(written.calibration_tensions.has_value());
  for (int i = 0; i < kCableCount; ++i) {
    // Winding in against friction: (1 N·m - F_c) / (r_w / N) <= t < 1 N·m / (r_w / N).
    const double rho = cell.drives[static_cast<std::size_t>(i)].length_per_radian();
    const double fc = cell.drives[static_cast<std::size_t>(i)].coulomb_friction;
    EXPECT_GT(result.tensions(i), (1.0 - fc) / rho - 15.0) << "cable " << i + 1;
    EXPECT_LT(result.tensions(i), 1.0 / rho) << "cable " << i + 1;
    EXPECT_NEAR((*written.calibration_tensions)(i), result.tensions(i), 1e-9) << "cable " << i + 1;
    summary["t_cal_n"].push_back(result.tensions(i));
  }
  summary["steps_seen"] = steps.size();

  max.client.reset();
  (void)group.stop_all();
}


TEST(GatewayDdsBridge, TheServicesLogLinesReachFoxgloveClientsOnLog) {
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const std::uint16_t port = start_sim_control_gateway(env, group);
  ASSERT_NE(port, 0);

  Client viewer = connect(port, kViewerToken);
  ASSERT_TRUE(viewer.client);
  const std::uint32_t log_channel = FoxgloveTestClient::channel_id(viewer.advertise, "/log");
  ASSERT_NE(log_channel, 0U) << "/log not advertised";
  for (const auto& channel : viewer.advertise.at("channels")) {
    if (channel.at("topic") == "/log") {
      EXPECT_EQ(channel.at("schemaName"), "foxglove.Log");
    }
  }
  ASSERT_TRUE(viewer.client->subscribe(1, log_channel));

  // cdpr-sim warns "sim: SimCommand <id> at cycle <k>: ..." for every fault it applies; one command a
  // second until its line arrives (the first may precede the discovery of LogLine).
  DdsProbe probe(env);
  auto commands = probe.writer<cdpr_SimCommand>();
  ASSERT_TRUE(commands.wait_for_readers(1, kDiscoveryTimeout)) << "cdpr-sim should read SimCommand";
  const auto wall_ns = [] {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  };
  const std::uint64_t started_ns = wall_ns();
  std::optional<::foxglove::Log> sim_line;
  std::uint64_t sim_line_log_time = 0;
  std::set<std::string> names;
  std::uint64_t request_id = 7000;
  auto next_command = std::chrono::steady_clock::now();
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!sim_line && std::chrono::steady_clock::now() < deadline) {
    if (std::chrono::steady_clock::now() >= next_command) {
      cdpr_SimCommand command{};
      command.request_id = ++request_id;
      command.fault = cdpr_SIM_FAULT_NOISY_SENSOR;
      command.index = 0;
      command.noise_stddev = 1.0;
      command.duration = 0.1;
      ASSERT_EQ(commands.write(command), dds::WriteResult::ok);
      next_command = std::chrono::steady_clock::now() + 1s;
    }
    const auto data = viewer.client->read_message_data(1, 200ms);
    if (!data) continue;
    ::foxglove::Log line;
    ASSERT_TRUE(line.ParseFromString(data->payload));
    names.insert(line.name());
    if (line.name() == "sim" && line.message().find("sim: SimCommand ") == 0) {
      sim_line = line;
      sim_line_log_time = data->log_time_ns;
    }
  }
  std::string seen;
  for (const auto& name : names) seen += " " + name;
  ASSERT_TRUE(sim_line) << "no /log line of cdpr-sim about a SimCommand within 20 s (names seen:" << seen << ")";
  EXPECT_EQ(sim_line->level(), ::foxglove::Log::WARNING) << sim_line->message();
  EXPECT_NE(sim_line->message().find("noisy"), std::string::npos) << sim_line->message();
  const std::uint64_t stamp_ns = static_cast<std::uint64_t>(sim_line->timestamp().seconds()) * 1'000'000'000ULL +
                                 static_cast<std::uint64_t>(sim_line->timestamp().nanos());
  EXPECT_GE(stamp_ns + 1'000'000'000ULL, started_ns);  // wall clock of the log call
  EXPECT_LE(stamp_ns, wall_ns());
  EXPECT_EQ(sim_line_log_time, stamp_ns);
  EXPECT_TRUE(sim_line->file().empty()) << "spdlog::warn records no source location";
}


TEST(GatewayDdsBridge, TheLiveSceneShowsTheStandsOfTheCellFileAndThePlatesOnThem) {
  const CellModel& cell = test::cell("romp");
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  const std::uint16_t port = start_sim_control_gateway(env, group);
  ASSERT_NE(port, 0);
  // The test holds the true start pose on PlatformSetpoint (no cdpr-trajectory in this test), so
  // that the gateway shows a pose.
  DdsProbe probe(env);
  auto truths = probe.reader<cdpr_SimTruth>(8);
  auto setpoints = probe.writer<cdpr_PlatformSetpoint>();
  ASSERT_TRUE(truths.wait_for_data(kDiscoveryTimeout)) << "no SimTruth";
  cdpr_SimTruth truth{};
  ASSERT_GT(truths.take_latest(truth).count, 0U);
  ASSERT_TRUE(setpoints.wait_for_readers(2, kDiscoveryTimeout));
  cdpr_PlatformSetpoint setpoint{};
  setpoint.cycle = truth.cycle;
  for (int i = 0; i < 3; ++i) setpoint.position[i] = truth.position[i];
  for (int i = 0; i < 4; ++i) setpoint.orientation[i] = truth.orientation[i];
  setpoint.mode = cdpr_MOTION_MODE_HOLD;
  ASSERT_EQ(setpoints.write(setpoint), dds::WriteResult::ok);

  Client viewer = connect(port, kViewerToken);
  ASSERT_TRUE(viewer.client);
  const std::uint32_t scene_channel = FoxgloveTestClient::channel_id(viewer.advertise, "/cell/scene");
  ASSERT_NE(scene_channel, 0U);
  ASSERT_TRUE(viewer.client->subscribe(1, scene_channel));

  std::optional<::foxglove::SceneEntity> stands;
  std::optional<::foxglove::SceneEntity> plates;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while ((!stands || !plates) && std::chrono::steady_clock::now() < deadline) {
    const auto data = viewer.client->read_message_data(1, 2s);
    if (!data) continue;
    ::foxglove::SceneUpdate update;
    ASSERT_TRUE(update.ParseFromString(data->payload));
    for (const auto& entity : update.entities()) {
      if (entity.id() == "stands") stands = entity;
      if (entity.id() == "plates" && entity.cubes_size() > 0) plates = entity;
    }
  }
  ASSERT_TRUE(stands) << "no 'stands' entity on /cell/scene within 20 s";
  ASSERT_TRUE(plates) << "no 'plates' entity with cubes on /cell/scene within 20 s";
  ASSERT_EQ(stands->cubes_size(), static_cast<int>(cell.plates.size()));
  ASSERT_EQ(plates->cubes_size(), static_cast<int>(cell.plates.size()));
  for (int i = 0; i < stands->cubes_size(); ++i) {
    const Plate& plate = cell.plates[static_cast<std::size_t>(i)];
    const auto expected = plate_stand(plate);
    ASSERT_TRUE(expected) << plate.id;
    const auto& cube = stands->cubes(i);
    EXPECT_DOUBLE_EQ(cube.pose().position().x(), expected->centre.x()) << plate.id;
    EXPECT_DOUBLE_EQ(cube.pose().position().y(), expected->centre.y()) << plate.id;
    EXPECT_DOUBLE_EQ(cube.pose().position().z(), expected->centre.z()) << plate.id;
    EXPECT_DOUBLE_EQ(cube.size().z(), expected->size.z()) << plate.id;
    EXPECT_DOUBLE_EQ(cube.size().x(), plate.size.x()) << plate.id;
    // Nothing is held at start: the plate lies on its stand (its bottom face on the stand's top).
    const auto& on_top = plates->cubes(i);
    EXPECT_DOUBLE_EQ(on_top.pose().position().x(), plate.position.x()) << plate.id;
    EXPECT_DOUBLE_EQ(on_top.pose().position().z() - on_top.size().z() / 2.0, expected->size.z()) << plate.id;
  }
}

}  // namespace
TEST(GatewayDdsBridge, EveryAuditLineOfTheGatewayIsRecordedByTheRecorder) {
  TestSummary summary;
  TestEnvironment env("romp");
  const auto tokens = env.log_directory() / "gateway.tokens";
  std::ofstream(tokens) << "operator olga " << kOperatorToken << "\nmaintainer max " << kMaintainerToken << "\n";
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const auto audit_file = env.log_directory() / "audit.jsonl";
  std::filesystem::remove(audit_file);
  const auto out = env.log_directory() / "recordings";
  std::filesystem::remove_all(out);

  // The recorder first, so it is there when the gateway's AuditRecord writer appears.
  launch::ProcessGroup group(env.group_options());
  group.start(env.service("recorder", {"--out", out.string(), "--topics", "AuditRecord", "--compression", "none"}));
  auto ready = group.wait_ready({"recorder"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  group.start(gateway_process(env, tokens, {"--audit-log", audit_file.string()}));
  ready = group.wait_ready({"gateway"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  auto audit_reader = probe.reader<cdpr_AuditRecord>(64);
  ASSERT_TRUE(audit_reader.wait_for_writers(1, kDiscoveryTimeout)) << "no AuditRecord writer (gateway)";
  const std::uint16_t port = gateway_port(group, 15s);
  ASSERT_NE(port, 0) << "no 'listening on' line in the gateway log";

  // A refused login, a connection, an e-stop (accepted), an operator's reset (refused: maintainer
  // role) and a maintainer's reset.
  gateway::testing::HttpRequestOptions wrong;
  wrong.method = "POST";
  wrong.target = "/api/session";
  wrong.bearer = "not-a-token-of-this-cell";
  EXPECT_EQ(gateway::testing::http_request(port, wrong).status, 401U);
  Client op = connect(port, kOperatorToken);
  ASSERT_TRUE(op.client);
  ASSERT_TRUE(op.client->advertise(1, "/operator/safety", "cdpr.hmi.SafetyCommand"));
  ASSERT_TRUE(op.client->publish(1, gateway::testing::example_safety_command(hmi::SAFETY_ACTION_ESTOP)));
  ASSERT_TRUE(op.client->publish(1, gateway::testing::example_safety_command(hmi::SAFETY_ACTION_RESET)));
  Client max = connect(port, kMaintainerToken);
  ASSERT_TRUE(max.client);
  ASSERT_TRUE(max.client->advertise(1, "/operator/safety", "cdpr.hmi.SafetyCommand"));
  ASSERT_TRUE(max.client->publish(1, gateway::testing::example_safety_command(hmi::SAFETY_ACTION_RESET)));

  // Wait until the audit file has the maintainer's reset (the last command), then stop the gateway
  // (its last records written) and the recorder (its file closed).
  std::vector<nlohmann::json> lines;
  const auto read_lines = [&] {
    lines.clear();
    std::ifstream in(audit_file);
    for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  };
  const auto has_maintainer_reset = [&] {
    return std::any_of(lines.begin(), lines.end(), [](const nlohmann::json& l) {
      return l.at("command") == "safety.reset" && l.at("name") == "max";
    });
  };
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  for (read_lines(); !has_maintainer_reset() && std::chrono::steady_clock::now() < deadline; read_lines()) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(has_maintainer_reset()) << "the maintainer's reset is not in " << audit_file;
  op.client.reset();
  max.client.reset();
  ASSERT_TRUE(group.stop("gateway"));
  read_lines();
  ASSERT_TRUE(group.stop("recorder"));

  // The recording: one /AuditRecord message per line, in order, field for field.
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(out)) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << "no recording in " << out;
  std::vector<recording::AuditRecord> recorded;
  std::vector<std::uint64_t> log_times;
  for (const auto& file : files) {
    const auto result = mcap::McapReader(file).read([&](const mcap::MessageView& m) {
      if (m.channel.topic != "/AuditRecord") return;
      EXPECT_EQ(m.channel.message_encoding, "protobuf");
      ASSERT_NE(m.schema, nullptr);
      EXPECT_EQ(m.schema->name, "cdpr.recording.AuditRecord");
      recording::AuditRecord record;
      ASSERT_TRUE(record.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
      recorded.push_back(record);
      log_times.push_back(m.log_time);
    });
    EXPECT_TRUE(result.complete) << file;
  }
  summary["audit_lines"] = lines.size();
  summary["recorded_audit_records"] = recorded.size();
  ASSERT_EQ(recorded.size(), lines.size()) << "audit lines and recorded AuditRecord messages differ";
  std::map<std::string, int> commands;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto& line = lines[i];
    const auto& record = recorded[i];
    EXPECT_EQ(record.time(), line.at("time")) << i;
    EXPECT_EQ(record.command(), line.at("command")) << i;
    EXPECT_EQ(record.answer(), line.at("answer")) << i;
    EXPECT_EQ(record.reason(), line.at("reason")) << i;
    EXPECT_EQ(record.detail(), line.at("detail")) << i;
    EXPECT_EQ(record.role(), line.at("role")) << i;
    EXPECT_EQ(record.name(), line.at("name")) << i;
    EXPECT_EQ(record.address(), line.at("address")) << i;
    EXPECT_EQ(record.session(), line.at("session").get<std::uint64_t>()) << i;
    EXPECT_EQ(log_times[i], static_cast<std::uint64_t>(record.stamp_ns())) << i;
    ++commands[record.command() + " " + record.answer() + " " + record.name()];
  }
  // Without cdpr-safety the cell answers the e-stop and the maintainer's reset itself (accepted or
  // unavailable); the operator's reset is refused by the gateway (maintainer role).
  EXPECT_EQ(commands["login refused "], 1) << "the wrong token's login";
  EXPECT_EQ(commands["websocket.connect accepted olga"], 1);
  EXPECT_EQ(commands["websocket.connect accepted max"], 1);
  EXPECT_EQ(commands["safety.estop accepted olga"] + commands["safety.estop refused olga"], 1);
  EXPECT_EQ(commands["safety.reset refused olga"], 1);
  EXPECT_EQ(commands["safety.reset accepted max"] + commands["safety.reset refused max"], 1);
}

}  // namespace cdpr::integration
