// cdpr-estimation as a real process with cdpr-sim (lockstep) and cdpr-control holding (ROMP: PCE
// with the known mass of the load) on loopback DDS. The sim follows the estimation and the test
// (which writes the PlatformSetpoint of every cycle, holding or moving): it steps k -> k + 1 only
// once the PayloadEstimate of cycle k and the test's setpoint are out (bounded waits), so neither
// lags behind on a loaded machine. Every measurement starts once the platform is vertically at rest.
//  - the payload estimate converges to SimTruth's payload: model II within 1 %, model I biased low;
//  - the centre of mass of MP+M2 comes out off-axis along x_p;
//  - the PoseEstimate is valid and within a fraction of a millimetre of SimTruth's pose;
//  - a plate drop (SimCommand) invalidates the estimate at once and it is re-estimated soon after
//    the platform's bounce on the elastic cables has died out (~5 s of drive time in simulation);
//  - along a vertical motion (setpoints written by the test) the force sensors beat the torques
//    minus friction and inertia, which beat the raw torques (error against the ideal estimate from
//    SimTruth's tensions);
//  - ROWC (no force sensors): a valid estimate of the platform mass from the motor torques.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <functional>
#include <string>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/estimation/low_pass_filter.hpp"
#include "cdpr/estimation/payload_estimator.hpp"
#include "cdpr/model/pose.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;

// Reader histories [samples]: as deep as the DriveLoop's, so that a test process starved for a
// while on a loaded machine (the sim does not wait for the observer) loses nothing.
constexpr std::int32_t kDepth = 4096;

Vec3 position_of(const double (&p)[3]) { return {p[0], p[1], p[2]}; }
Mat3 rotation_of(const double (&q)[4]) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

// Total mass [kg] and its centre of mass in F_p [m] according to SimTruth.
struct TrueBody {
  double mass = 0.0;
  Vec3 center_of_mass = Vec3::Zero();
};
TrueBody true_body(const CellModel& cell, const cdpr_SimTruth& truth) {
  TrueBody body;
  body.mass = cell.platform.mass + truth.payload_mass;
  body.center_of_mass =
      (cell.platform.mass * cell.platform.center_of_mass + truth.payload_mass * position_of(truth.payload_center_of_mass)) /
      body.mass;
  return body;
}

// The estimation topics and SimTruth, every sample (deep histories), drained from a DriveLoop predicate.
class EstimationObserver {
 public:
  explicit EstimationObserver(const DdsProbe& probe)
      : payloads_(probe.reader<cdpr_PayloadEstimate>(kDepth)),
        poses_(probe.reader<cdpr_PoseEstimate>(kDepth)),
        truths_(probe.reader<cdpr_SimTruth>(kDepth)) {}

  void drain() {
    std::array<cdpr_PayloadEstimate, 64> payload_batch{};
    for (;;) {
      const auto r = payloads_.take_all(payload_batch);
      payloads.insert(payloads.end(), payload_batch.begin(), payload_batch.begin() + static_cast<std::ptrdiff_t>(r.count));
      if (r.count < payload_batch.size()) break;
    }
    std::array<cdpr_PoseEstimate, 64> pose_batch{};
    for (;;) {
      const auto r = poses_.take_all(pose_batch);
      poses.insert(poses.end(), pose_batch.begin(), pose_batch.begin() + static_cast<std::ptrdiff_t>(r.count));
      if (r.count < pose_batch.size()) break;
    }
    std::array<cdpr_SimTruth, 64> truth_batch{};
    for (;;) {
      const auto r = truths_.take_all(truth_batch);
      for (std::size_t i = 0; i < r.count; ++i) truths[truth_batch[i].cycle] = truth_batch[i];
      if (r.count < truth_batch.size()) break;
    }
  }

  // Consecutive cycles, up to the newest SimTruth, in which the true vertical acceleration (backward
  // difference of the true twist) stayed below `limit` [m/s^2]; a missing cycle restarts the count.
  std::uint64_t vertically_quiet_cycles(double limit, double rate) {
    for (auto it = truths.upper_bound(quiet_checked_); it != truths.end(); ++it) {
      const auto previous = truths.find(it->first - 1);
      const bool quiet =
          previous != truths.end() && std::abs(it->second.twist[2] - previous->second.twist[2]) * rate < limit;
      quiet_cycles_ = quiet ? quiet_cycles_ + 1 : 0;
      quiet_checked_ = it->first;
    }
    return quiet_cycles_;
  }

  [[nodiscard]] bool wait_for_estimates(std::chrono::nanoseconds timeout) const {
    return payloads_.wait_for_writers(1, timeout) && poses_.wait_for_writers(1, timeout);
  }

  std::vector<cdpr_PayloadEstimate> payloads;
  std::vector<cdpr_PoseEstimate> poses;
  std::map<std::uint64_t, cdpr_SimTruth> truths;

 private:
  dds::Reader<cdpr_PayloadEstimate> payloads_;
  dds::Reader<cdpr_PoseEstimate> poses_;
  dds::Reader<cdpr_SimTruth> truths_;
  std::uint64_t quiet_checked_ = 0;
  std::uint64_t quiet_cycles_ = 0;
};

// The true vertical acceleration [m/s^2] of SimTruth at `cycle` (backward difference of the twist),
// nullopt without the previous cycle.
std::optional<double> true_vertical_acceleration(const EstimationObserver& o, std::uint64_t cycle, double rate) {
  const auto now = o.truths.find(cycle);
  const auto previous = o.truths.find(cycle - 1);
  if (now == o.truths.end() || previous == o.truths.end()) return std::nullopt;
  return (now->second.twist[2] - previous->second.twist[2]) * rate;
}

// Statistics of the payload estimates with cycle in [from, to).
struct PayloadStats {
  std::size_t samples = 0;
  std::size_t valid = 0;
  double mean_mass = 0.0;            // [kg] over the valid samples
  double std_mass = 0.0;             // [kg]
  double mean_abs_error = 0.0;       // [kg] |m - m_true| over the valid samples
  double max_abs_error = 0.0;        // [kg]
  Vec3 mean_com = Vec3::Zero();      // [m] F_p
};
PayloadStats payload_stats(const EstimationObserver& o, const CellModel& cell, std::uint64_t from, std::uint64_t to) {
  PayloadStats s;
  double sum = 0.0;
  double sum2 = 0.0;
  for (const cdpr_PayloadEstimate& p : o.payloads) {
    if (p.cycle < from || p.cycle >= to) continue;
    ++s.samples;
    if (!p.valid) continue;
    const auto truth = o.truths.find(p.cycle);
    if (truth == o.truths.end()) continue;
    const double error = std::abs(p.mass - true_body(cell, truth->second).mass);
    ++s.valid;
    sum += p.mass;
    sum2 += p.mass * p.mass;
    s.mean_abs_error += error;
    s.max_abs_error = std::max(s.max_abs_error, error);
    s.mean_com += position_of(p.center_of_mass);
  }
  if (s.valid > 0) {
    const double n = static_cast<double>(s.valid);
    s.mean_mass = sum / n;
    s.std_mass = std::sqrt(std::max(0.0, sum2 / n - s.mean_mass * s.mean_mass));
    s.mean_abs_error /= n;
    s.mean_com /= n;
  }
  return s;
}

struct PoseStats {
  std::size_t samples = 0;
  std::size_t valid = 0;
  double max_position_error = 0.0;     // [m] over the samples matched with SimTruth
  double max_orientation_error = 0.0;  // [rad]
  double max_residual = 0.0;           // [m]
  double mean_iterations = 0.0;
};
PoseStats pose_stats(const EstimationObserver& o, std::uint64_t from, std::uint64_t to) {
  PoseStats s;
  for (const cdpr_PoseEstimate& p : o.poses) {
    if (p.cycle < from || p.cycle >= to) continue;
    ++s.samples;
    if (!p.valid) continue;
    ++s.valid;
    s.max_residual = std::max(s.max_residual, p.residual);
    s.mean_iterations += p.iterations;
    const auto truth = o.truths.find(p.cycle);
    if (truth == o.truths.end()) continue;
    s.max_position_error =
        std::max(s.max_position_error, (position_of(p.position) - position_of(truth->second.position)).norm());
    const Mat3 dR = rotation_of(p.orientation) * rotation_of(truth->second.orientation).transpose();
    s.max_orientation_error = std::max(s.max_orientation_error, rotation_log(dR).norm());
  }
  if (s.valid > 0) s.mean_iterations /= static_cast<double>(s.valid);
  return s;
}

nlohmann::json json_of(const PayloadStats& s) {
  return {{"samples", s.samples},           {"valid", s.valid},
          {"mean_mass_kg", s.mean_mass},    {"std_mass_kg", s.std_mass},
          {"mean_abs_error_kg", s.mean_abs_error}, {"max_abs_error_kg", s.max_abs_error},
          {"mean_com_m", {s.mean_com.x(), s.mean_com.y(), s.mean_com.z()}}};
}
nlohmann::json json_of(const PoseStats& s) {
  return {{"samples", s.samples},
          {"valid", s.valid},
          {"max_position_error_m", s.max_position_error},
          {"max_orientation_error_rad", s.max_orientation_error},
          {"max_residual_m", s.max_residual},
          {"mean_iterations", s.mean_iterations}};
}

// sim (lockstep) + control holding + estimation, the test's probe, loop and observer.
class EstimationCell {
 public:
  // The motion of the setpoints written by the test: fills `setpoint` (holding the sim's start
  // pose on entry) for t [s] since the motion start.
  using Motion = std::function<void(double t, cdpr_PlatformSetpoint& setpoint)>;

  // The sim follows (--lockstep-follow setpoint,payload, bounded waits) the PayloadEstimate of every
  // cycle and the PlatformSetpoint this test writes for every cycle (holding the start pose unless
  // `motion` is set): it steps k -> k + 1 only once cdpr-estimation has published for k and the test
  // has seen DriveState k, so neither the estimation nor this test process (its readers are deep
  // but bounded) falls behind on a loaded machine.
  EstimationCell(const std::string& cell_name, const std::string& load, std::vector<std::string> estimation_args,
                 double known_mass)
      : cell(test::cell(cell_name)), env(cell_name), group(env.group_options()) {
    group.start(sim_process(env, {.mode = "lockstep",
                                  .lockstep_timeout_ms = 200,
                                  .load = load,
                                  .extra = {"--lockstep-follow", "setpoint,payload"}}));
    std::vector<std::string> control_args;
    if (cell.force_sensors.present) control_args = {"--architecture", "PCE"};
    control_args.push_back("--known-mass");
    control_args.push_back(std::to_string(known_mass));
    group.start(env.service("control", control_args));
    group.start(env.service("estimation", std::move(estimation_args)));
  }

  // Starts the probe once every service is READY and waits until the platform is at rest; false
  // (with the reason in `why`) on failure.
  bool start(std::string& why) {
    const auto ready = group.wait_ready({"sim", "control", "estimation"}, kReadyTimeout);
    if (!ready) {
      why = ready.message;
      return false;
    }
    probe.emplace(env);
    loop.emplace(*probe);
    observer.emplace(*probe);
    setpoints.emplace(probe->writer<cdpr_PlatformSetpoint>());
    if (!loop->wait_for_sim(kDiscoveryTimeout, cell.force_sensors.present)) {
      why = "sim not discovered";
      return false;
    }
    if (!observer->wait_for_estimates(kDiscoveryTimeout)) {
      why = "estimation writers not discovered";
      return false;
    }
    if (!setpoints->wait_for_readers(3, kDiscoveryTimeout)) {  // control, estimation, the sim
      why = "PlatformSetpoint readers not discovered";
      return false;
    }
    hold_position = position_of(loop->first_truth().position);
    hold_orientation = Eigen::Quaterniond(rotation_of(loop->first_truth().orientation));
    // The platform vertically at rest before any measurement: a static estimate is off by a_z / g0,
    // and cdpr-control sometimes starts from a pose 45 mm too high (its first forward kinematics
    // without the elastic correction when the first CableTension has not arrived yet), which
    // rings for seconds on ROMP's elastic cables (2 % of critical damping).
    const std::uint64_t first = loop->last_state().cycle;
    const LoopResult rest = loop->observe(kMaxRestCycles, 180s, [&](const cdpr_DriveState& s) {
      pace(s);
      observer->drain();
      return observer->vertically_quiet_cycles(kRestAcceleration, cell.control.rate) >= kRestCycles;
    });
    rest_wait_cycles = loop->last_state().cycle - first;
    if (!rest.reached) {
      why = "the platform did not come to rest within " + std::to_string(kMaxRestCycles) + " cycles";
      return false;
    }
    setpoint_lag_max = 0;  // from here on: the measurement
    return true;
  }

  // |a_z| below 0.1 m/s^2 (1 % of g: a static mass estimate within 1 %) for 0.5 s.
  static constexpr double kRestAcceleration = 0.1;    // [m/s^2]
  static constexpr std::uint64_t kRestCycles = 250;
  static constexpr std::uint64_t kMaxRestCycles = 10000;  // 20 s of drive time

  // Observes `cycles` drive cycles, writing the setpoints and draining the observer.
  LoopResult observe(std::uint64_t cycles) {
    return loop->observe(cycles, 180s, [&](const cdpr_DriveState& s) {
      pace(s);
      observer->drain();
      return false;
    });
  }

  const CellModel& cell;
  TestEnvironment env;
  launch::ProcessGroup group;
  std::optional<DdsProbe> probe;
  std::optional<DriveLoop> loop;
  std::optional<EstimationObserver> observer;
  std::optional<dds::Writer<cdpr_PlatformSetpoint>> setpoints;
  Motion motion;                        // empty: hold
  std::uint64_t motion_start = 0;       // cycle of the first setpoint of `motion`
  std::uint64_t rest_wait_cycles = 0;   // drive cycles from the first observed DriveState to rest
  std::uint64_t setpoint_lag_max = 0;   // [cycles] DriveState cycle - newest setpoint written before it, since rest

 private:
  // Writes the setpoint of cycle k + 1 on DriveState k.
  void pace(const cdpr_DriveState& s) {
    if (last_written > 0 && s.cycle > last_written) setpoint_lag_max = std::max(setpoint_lag_max, s.cycle - last_written);
    cdpr_PlatformSetpoint sp{};
    sp.cycle = s.cycle + 1;
    sp.position[0] = hold_position.x();
    sp.position[1] = hold_position.y();
    sp.position[2] = hold_position.z();
    sp.orientation[0] = hold_orientation.w();
    sp.orientation[1] = hold_orientation.x();
    sp.orientation[2] = hold_orientation.y();
    sp.orientation[3] = hold_orientation.z();
    sp.mode = cdpr_MOTION_MODE_PROGRAM;
    if (motion) {
      if (motion_start == 0) motion_start = sp.cycle;
      motion(static_cast<double>(sp.cycle - motion_start) / cell.control.rate, sp);
    }
    (void)setpoints->write(sp);
    last_written = sp.cycle;
  }

  Vec3 hold_position = Vec3::Zero();  // [m] the sim's start pose
  Eigen::Quaterniond hold_orientation = Eigen::Quaterniond::Identity();
  std::uint64_t last_written = 0;
};

double load_mass(const CellModel& cell, const std::string& load) {
  for (const auto& [name, mass] : cell.named_loads) {
    if (name == load) return mass;
  }
  return cell.platform.mass;
}

// ---------------------------------------------------------------------------------------------
// (1) payload convergence, (2) centre of mass, (3) pose estimate, at rest.

struct PayloadCase {
  const char* load;
  const char* model;  // points | pulleys
};

class EstimationPayload : public ::testing::TestWithParam<PayloadCase> {};

TEST_P(EstimationPayload, ConvergesToTheTruePayloadAtRest) {
  const PayloadCase param = GetParam();
  const CellModel& cell = test::cell("romp");
  TestSummary summary;
  EstimationCell run("romp", param.load, {"--model", param.model}, load_mass(cell, param.load));
  std::string why;
  ASSERT_TRUE(run.start(why)) << why;

  const std::uint64_t start = run.loop->last_state().cycle;
  const LoopResult r = run.observe(1000);  // 2 s of drive time
  ASSERT_TRUE(r.reached) << "observed up to cycle " << r.last_cycle;
  run.observer->drain();
  const std::uint64_t end = run.loop->last_state().cycle;
  const std::uint64_t window = start + 500;  // last second: the 1 Hz filter has settled
  const PayloadStats p = payload_stats(*run.observer, cell, window, end + 1);
  const PoseStats pose = pose_stats(*run.observer, window, end + 1);
  const TrueBody truth = true_body(cell, run.loop->last_truth());
  const double relative = (p.mean_mass - truth.mass) / truth.mass;

  summary["load"] = param.load;
  summary["model"] = param.model;
  summary["true_mass_kg"] = truth.mass;
  summary["true_com_m"] = {truth.center_of_mass.x(), truth.center_of_mass.y(), truth.center_of_mass.z()};
  summary["payload"] = json_of(p);
  summary["relative_mass_error"] = relative;
  summary["pose"] = json_of(pose);
  summary["rest_wait_cycles"] = run.rest_wait_cycles;
  summary["setpoint_lag_max_cycles"] = run.setpoint_lag_max;
  summary["cycles"] = {{"first", start}, {"last", end}, {"estimates", run.observer->payloads.size()}};

  ASSERT_GT(p.valid, p.samples / 2) << "valid payload estimates " << p.valid << " of " << p.samples;
  if (std::string(param.model) == "pulleys") {
    EXPECT_LT(std::abs(relative), 0.01) << "model II: " << p.mean_mass << " kg, truth " << truth.mass << " kg";
  } else {
    // Model I (points) underestimates the mass on ROMP: W of IGM I (fixed exit points) has cable
    // directions that differ from those over the pulleys
    // (seed on the real cell: -4.1 % to -4.5 %; this simulation, whose physics is model II:
    // -5.4 % for MP, -5.3 % for MPM2).
    EXPECT_LT(relative, -0.01) << "model I: " << p.mean_mass << " kg, truth " << truth.mass << " kg";
    EXPECT_GT(relative, -0.10) << "model I: " << p.mean_mass << " kg, truth " << truth.mass << " kg";
  }
  // (2) centre of mass of the total mass in F_p.
  const Vec3 com_error = p.mean_com - truth.center_of_mass;
  summary["com_error_xy_m"] = com_error.head<2>().norm();
  if (std::string(param.load) == "MPM2" && std::string(param.model) == "pulleys") {
    // seed: about 9 cm along x_p, 1 cm along y_p.
    EXPECT_GT(p.mean_com.x(), 0.07) << "centre of mass x_p " << p.mean_com.x() << " m";
    EXPECT_LT(std::abs(p.mean_com.y()), 0.03) << "centre of mass y_p " << p.mean_com.y() << " m";
    EXPECT_LT(com_error.head<2>().norm(), 0.01) << "[m] centre of mass off the truth";
  }
  // (3) forward kinematics.
  EXPECT_EQ(pose.valid, pose.samples);
  EXPECT_GT(pose.samples, 400U);
  EXPECT_LT(pose.max_position_error, 1e-3) << "[m] PoseEstimate off SimTruth";
  EXPECT_LT(pose.max_orientation_error, 1e-3) << "[rad] PoseEstimate off SimTruth";
}

INSTANTIATE_TEST_SUITE_P(Romp, EstimationPayload,
                         ::testing::Values(PayloadCase{"MP", "pulleys"}, PayloadCase{"MPM1", "pulleys"},
                                           PayloadCase{"MPM2", "pulleys"}, PayloadCase{"MP", "points"},
                                           PayloadCase{"MPM2", "points"}),
                         [](const auto& info) {
                           return std::string(info.param.load) + "_" + info.param.model;
                         });

// ---------------------------------------------------------------------------------------------
// (4) plate drop.

// The estimate after a plate drop (MPM2 -> MP, 249 kg off): invalid while the platform bounces on
// the elastic cables (the motors stand still; the vertical motion is seen in the FK pose), valid
// and within 1 % of the platform's mass soon after the bounce has died out.
TEST(EstimationPlateDrop, ReEstimatedWithinAFewSeconds) {
  const CellModel& cell = test::cell("romp");
  const double rate = cell.control.rate;  // [Hz]
  TestSummary summary;
  EstimationCell run("romp", "MPM2", {}, load_mass(cell, "MPM2"));
  std::string why;
  ASSERT_TRUE(run.start(why)) << why;
  summary["rest_wait_cycles"] = run.rest_wait_cycles;
  // Created well before the command: both sides have matched when it is written.
  dds::Writer<cdpr_SimCommand> commands = run.probe->writer<cdpr_SimCommand>();
  ASSERT_TRUE(commands.wait_for_readers(1, kDiscoveryTimeout));

  ASSERT_TRUE(run.observe(750).reached);
  const std::uint64_t before_end = run.loop->last_state().cycle;
  const PayloadStats before = payload_stats(*run.observer, cell, before_end - 250, before_end + 1);
  EXPECT_GT(before.valid, before.samples / 2) << "valid estimates before the drop";
  EXPECT_LT(std::abs(before.mean_mass - load_mass(cell, "MPM2")) / load_mass(cell, "MPM2"), 0.01);

  cdpr_SimCommand drop{};
  drop.request_id = 1;
  drop.fault = cdpr_SIM_FAULT_PLATE_DROP;
  drop.index = -1;
  ASSERT_EQ(commands.write(drop), dds::WriteResult::ok);
  ASSERT_TRUE(commands.wait_for_acknowledgments(kDiscoveryTimeout)) << "SimCommand not acknowledged";

  constexpr std::uint64_t kAfterCycles = 5000;  // 10 s of drive time
  ASSERT_TRUE(run.observe(kAfterCycles).reached);
  run.observer->drain();
  const std::uint64_t end = run.loop->last_state().cycle;
  // Drop cycle: first truth without the payload.
  std::uint64_t drop_cycle = 0;
  for (const auto& [cycle, truth] : run.observer->truths) {
    if (cycle > before_end - 10 && std::abs(truth.payload_mass) < 1.0) {
      drop_cycle = cycle;
      break;
    }
  }
  ASSERT_GT(drop_cycle, 0U) << "the plate was not dropped";
  // Rest: the first cycle from which the true vertical acceleration stays below the cell's
  // validity limit max_acceleration (0.3 m/s^2); before it no estimate may honestly be valid. The
  // plant's bounce (2.6 Hz on the elastic cables with the cell's assumed cable damping, about 2 %
  // of critical) decays with a time constant of about 1.65 s from ~6.7 m/s^2, i.e. for ~5 s: the
  // settling time after the drop is the plant's, not the estimator's (the seed's real cell settled
  // within about 2 s).
  const double max_acceleration = cell.estimation.max_acceleration;  // [m/s^2]
  std::uint64_t rest_cycle = 0;
  double peak_acceleration = 0.0;  // [m/s^2] true |a_z| after the drop
  for (auto it = run.observer->truths.lower_bound(drop_cycle); it != run.observer->truths.end(); ++it) {
    const std::optional<double> a = true_vertical_acceleration(*run.observer, it->first, rate);
    if (!a) continue;
    peak_acceleration = std::max(peak_acceleration, std::abs(*a));
    if (std::abs(*a) >= max_acceleration) rest_cycle = 0;
    else if (rest_cycle == 0) rest_cycle = it->first;
  }
  // Settled: the first cycle from which every estimate is valid and within 1 % of the truth.
  // Detected: the first invalid estimate after the drop. The tensions still carry 615 kg at the
  // drop; what reveals it is the platform accelerating upwards, seen through the 2 Hz motion filter
  // of the FK pose in ~20 ms (0.3 of a 6.7 m/s^2 step): 50 ms allowed. From then on valid estimates
  // must mean something: max_acceleration = 0.3 m/s^2 allows a static error of 0.3 / 9.81 = 3 %,
  // 5 % leaves room for the filtered transient.
  const double true_mass = cell.platform.mass;
  std::uint64_t settled = 0;
  std::uint64_t detected = 0;
  std::uint64_t invalid_after_drop = 0;
  std::uint64_t valid_but_wrong = 0;
  double worst_valid_error = 0.0;  // [-] relative, valid estimates after the detection
  for (const cdpr_PayloadEstimate& p : run.observer->payloads) {
    if (p.cycle < drop_cycle) continue;
    const double error = std::abs(p.mass - true_mass) / true_mass;
    const bool good = p.valid && error < 0.01;
    if (!p.valid) {
      ++invalid_after_drop;
      if (detected == 0) detected = p.cycle;
    }
    if (p.valid && detected > 0) {
      worst_valid_error = std::max(worst_valid_error, error);
      if (error > 0.05) ++valid_but_wrong;
    }
    if (!good) settled = 0;
    else if (settled == 0) settled = p.cycle;
  }
  const auto seconds = [&](std::uint64_t from, std::uint64_t to) {
    return to >= from ? static_cast<double>(to - from) / rate : -static_cast<double>(from - to) / rate;
  };
  const double settle_s = settled > 0 ? seconds(drop_cycle, settled) : -1.0;
  const double rest_s = rest_cycle > 0 ? seconds(drop_cycle, rest_cycle) : -1.0;
  const double settle_after_rest_s = settled > 0 && rest_cycle > 0 ? seconds(rest_cycle, settled) : -1.0;
  const PayloadStats after = payload_stats(*run.observer, cell, end - 250, end + 1);
  summary["before"] = json_of(before);
  summary["after"] = json_of(after);
  summary["drop_cycle"] = drop_cycle;
  summary["rest_cycle"] = rest_cycle;
  summary["settled_cycle"] = settled;
  summary["settle_time_s"] = settle_s;
  summary["rest_time_s"] = rest_s;
  summary["settle_after_rest_s"] = settle_after_rest_s;
  summary["peak_vertical_acceleration_m_s2"] = peak_acceleration;
  summary["invalid_estimates_after_drop"] = invalid_after_drop;
  summary["setpoint_lag_max_cycles"] = run.setpoint_lag_max;
  summary["detected_cycle"] = detected;
  summary["detection_time_s"] = detected > 0 ? seconds(drop_cycle, detected) : -1.0;
  summary["valid_but_off_by_5_percent"] = valid_but_wrong;
  summary["worst_valid_relative_error"] = worst_valid_error;
  EXPECT_GT(peak_acceleration, 1.0) << "[m/s^2] the drop should make the platform bounce";
  ASSERT_GT(detected, 0U) << "the bounce must invalidate the estimate";
  EXPECT_LT(seconds(drop_cycle, detected), 0.05) << "[s] drive time from the drop to an invalid estimate";
  EXPECT_EQ(valid_but_wrong, 0U) << "valid estimates off by more than 5 % after the detection (worst "
                                 << 100.0 * worst_valid_error << " %)";
  ASSERT_GT(rest_cycle, 0U) << "the platform did not come to rest within 10 s of the drop";
  ASSERT_GT(settled, 0U) << "not re-estimated within 10 s of the drop";
  // Once the bounce is below the validity limit the estimator needs at most the dynamics hold
  // (0.48 s) and the 1 Hz tension filter (0.67 s from a 249 kg step to 1 %, less since it has been
  // averaging the bounce); 2 s is the seed's figure after a drop.
  EXPECT_LT(settle_after_rest_s, 2.0) << "[s] drive time from rest to the re-estimate (drop to rest: " << rest_s
                                      << " s)";
  EXPECT_LT(std::abs(after.mean_mass - true_mass) / true_mass, 0.01);
}

// ---------------------------------------------------------------------------------------------
// (5) tension sources along a vertical motion: sensors < torques - friction < raw torques.
//
// A static estimate in motion carries the inertial error m a_z / g0 of the platform whatever the
// tensions (here up to 1.1 %, ~7 kg on 615 kg, the same for the three sources). The source
// comparison therefore measures each estimate against the ideal one: the same estimator (model,
// low-pass) on the true tensions of SimTruth at the true pose, i.e. the error due to the tensions.

struct SourceResult {
  PayloadStats stats;            // against the true mass
  double mean_source_error = 0;  // [kg] mean |m - m_ideal| over the valid estimates
  double max_source_error = 0;   // [kg]
  std::size_t compared = 0;      // estimates compared with the ideal one
  double setpoint_lag_max = 0;   // [cycles] DriveState cycle - last setpoint cycle seen by the test
};

// The ideal payload mass [kg] by cycle: compute_payload on the low-passed true tensions at the true
// pose, with the cell's estimation model and filter (tension_estimator.hpp), from the first truth.
std::map<std::uint64_t, double> ideal_masses(const EstimationObserver& o, const CellModel& cell) {
  std::map<std::uint64_t, double> out;
  CableLowPassFilter filter(cell.estimation.filter_cutoff, 1.0 / cell.control.rate);
  CableGeometry geometry;
  geometry.reset(cell);
  PayloadResult result;
  for (const auto& [cycle, truth] : o.truths) {
    const CableVector& t = filter.update(Eigen::Map<const CableVector>(truth.tension));
    Pose pose;
    pose.position = position_of(truth.position);
    pose.rotation = rotation_of(truth.orientation);
    if (compute_payload(cell, cell.estimation.model, pose, t, geometry, result) == PayloadComputeStatus::kOk) {
      out[cycle] = result.mass;
    }
  }
  return out;
}

SourceResult run_source(const std::string& source_name, TestSummary& summary) {
  const CellModel& cell = test::cell("romp");
  SourceResult out;
  EstimationCell run("romp", "MPM2", {"--source", source_name}, load_mass(cell, "MPM2"));
  std::string why;
  EXPECT_TRUE(run.start(why)) << why;
  if (!why.empty()) return out;
  // From rest at the sim's start pose: z(t) = z0 + A (1 - cos(w t)), 5 cm up and down every 3 s
  // (0.052 m/s, 0.11 m/s^2 at most).
  constexpr double kAmplitude = 0.025;  // [m] half of the stroke
  const double w = 2.0 * std::numbers::pi / 3.0;
  run.motion = [&](double t, cdpr_PlatformSetpoint& sp) {
    sp.position[2] += kAmplitude * (1.0 - std::cos(w * t));
    sp.twist[2] = kAmplitude * w * std::sin(w * t);
    sp.acceleration[2] = kAmplitude * w * w * std::cos(w * t);
  };
  const std::uint64_t start = run.loop->last_state().cycle;
  const LoopResult r = run.observe(2000);  // 4 s of drive time
  EXPECT_TRUE(r.reached);
  run.observer->drain();
  const std::uint64_t end = run.loop->last_state().cycle;
  const std::uint64_t from = start + 500;  // after the filter's start
  out.stats = payload_stats(*run.observer, cell, from, end + 1);
  out.setpoint_lag_max = static_cast<double>(run.setpoint_lag_max);
  const std::map<std::uint64_t, double> ideal = ideal_masses(*run.observer, cell);
  double sum = 0.0;
  for (const cdpr_PayloadEstimate& p : run.observer->payloads) {
    if (p.cycle < from || p.cycle > end || !p.valid) continue;
    const auto m = ideal.find(p.cycle);
    if (m == ideal.end()) continue;
    const double e = std::abs(p.mass - m->second);
    sum += e;
    out.max_source_error = std::max(out.max_source_error, e);
    ++out.compared;
  }
  if (out.compared > 0) out.mean_source_error = sum / static_cast<double>(out.compared);
  const double true_mass = true_body(cell, run.loop->last_truth()).mass;
  nlohmann::json j = json_of(out.stats);
  j["rest_wait_cycles"] = run.rest_wait_cycles;
  j["setpoint_lag_max_cycles"] = run.setpoint_lag_max;
  j["true_mass_kg"] = true_mass;
  j["max_relative_error"] = out.stats.max_abs_error / true_mass;
  j["mean_relative_error"] = out.stats.mean_abs_error / true_mass;
  j["compared_with_ideal"] = out.compared;
  j["mean_source_error_kg"] = out.mean_source_error;
  j["max_source_error_kg"] = out.max_source_error;
  summary[source_name] = j;
  return out;
}

TEST(EstimationSources, SensorsBeatTorquesBeatRawTorquesInMotion) {
  TestSummary summary;
  const SourceResult sensors = run_source("sensors", summary);
  const SourceResult torques = run_source("torques", summary);
  const SourceResult raw = run_source("raw-torques", summary);
  ASSERT_GT(sensors.stats.valid, 1000U);
  ASSERT_GT(torques.stats.valid, 1000U);
  ASSERT_GT(raw.stats.valid, 1000U);
  ASSERT_GT(sensors.compared, 1000U);
  ASSERT_GT(torques.compared, 1000U);
  ASSERT_GT(raw.compared, 1000U);
  // The error due to the tension source.
  EXPECT_LT(sensors.mean_source_error, torques.mean_source_error);
  EXPECT_LT(torques.mean_source_error, raw.mean_source_error);
  EXPECT_LT(sensors.max_source_error, torques.max_source_error);
  EXPECT_LT(torques.max_source_error, raw.max_source_error);
  // Against the true mass (the seed's figures, MP+M2: sensors 3.7 %, torques minus friction
  // 26.8 %, raw torques 44.5 % at most).
  EXPECT_LT(sensors.stats.max_abs_error, raw.stats.max_abs_error);
  EXPECT_LT(torques.stats.max_abs_error, raw.stats.max_abs_error);
  const CellModel& cell = test::cell("romp");
  EXPECT_LT(sensors.stats.max_abs_error / load_mass(cell, "MPM2"), 0.037);
}

// ---------------------------------------------------------------------------------------------
// ROWC: no force sensors, tensions from the motor torques.

// Without force sensors the PoseEstimate carries the cable stretch (no elastic correction: ~1.8 mm
// RMS residual on ROWC, valid below 5 mm) and the payload tensions come from the torques.
TEST(EstimationRowc, ValidPlatformMassFromTorques) {
  const CellModel& cell = test::cell("rowc");
  TestSummary summary;
  EstimationCell run("rowc", "", {}, cell.platform.mass);
  std::string why;
  ASSERT_TRUE(run.start(why)) << why;
  const std::uint64_t start = run.loop->last_state().cycle;
  ASSERT_TRUE(run.observe(1000).reached);
  run.observer->drain();
  const std::uint64_t end = run.loop->last_state().cycle;
  const PayloadStats p = payload_stats(*run.observer, cell, start + 500, end + 1);
  const PoseStats pose = pose_stats(*run.observer, start + 500, end + 1);
  const double relative = (p.mean_mass - cell.platform.mass) / cell.platform.mass;
  summary["payload"] = json_of(p);
  summary["relative_mass_error"] = relative;
  summary["pose"] = json_of(pose);
  summary["rest_wait_cycles"] = run.rest_wait_cycles;
  summary["setpoint_lag_max_cycles"] = run.setpoint_lag_max;
  ASSERT_GT(p.valid, p.samples / 2) << "valid estimates " << p.valid << " of " << p.samples;
  // At rest the motors stick: their Coulomb friction (ROWC 0.05 N·m, i.e. 6.25 N of cable tension)
  // takes any value within +-F_c and cannot be seen in the torque, so every torque-based tension is
  // uncertain by 6.25 N: up to 50 N of vertical force against the platform's 137 N weight. Measured:
  // -0.7 % to -9.5 % (13.9 kg to 12.7 kg for 14 kg), depending on how the motors came to rest.
  EXPECT_LT(std::abs(relative), 0.15) << p.mean_mass << " kg, platform " << cell.platform.mass << " kg";
  EXPECT_EQ(pose.valid, pose.samples);
  EXPECT_LT(pose.max_position_error, 2e-3);
  for (const cdpr_PayloadEstimate& e : run.observer->payloads) {
    EXPECT_EQ(e.source, cdpr_TENSION_SOURCE_TORQUES);
    break;
  }
}

}  // namespace
}  // namespace cdpr::integration
