// The DDS Security profile (deploy/security) on a running cell: cdpr-sim and cdpr-control run with
// their own identities (CYCLONEDDS_URI = local.xml + the identity's <Security> section) in lockstep
// on ROMP and hold the platform, observed through this test's participant with the "monitor"
// identity. Then
//  - an unauthenticated participant (no security) reads and writes DriveCommand for a few seconds:
//    it must see nothing (no DriveState, SimTruth, DriveCommand, no matched reader) and the drives
//    must keep following control (no STO, no brake, same torques, platform still held);
//  - the "intruder" identity (valid certificate of the same CA, no write permission) authenticates
//    and reads DriveState, but is refused a DriveCommand and a SafetyState writer.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// Secure discovery and handshakes of ~4 participants on a loaded 2-core machine.
constexpr auto kSecureReadyTimeout = 90s;

// What the test saw of the drives over a window of cycles.
struct Window {
  std::uint64_t cycles = 0;
  std::uint64_t first_cycle = 0;
  std::uint64_t last_cycle = 0;
  bool any_sto = false;
  bool any_brake = false;
  bool always_enabled = true;
  std::uint32_t fault_bits = 0;
  std::array<double, 8> torque_sum{};  // [N*m] sum of torque_measured
  double max_excursion = 0.0;          // [m] max |p - start| of SimTruth
  Vec3 last_position = Vec3::Zero();   // [m] last SimTruth position
  std::uint64_t truths = 0;
  [[nodiscard]] double mean_torque(std::size_t i) const { return cycles > 0 ? torque_sum[i] / static_cast<double>(cycles) : 0.0; }
};

class SecureObserver {
 public:
  SecureObserver(const dds::Participant& participant, const std::string& partition, double rate_hz)
      : subscriber_(participant, partition),
        states_(subscriber_, deep(dds::qos_for(dds::TopicKind::drive_state, rate_hz))),
        truths_(subscriber_, deep(dds::qos_for(dds::TopicKind::sim_truth, rate_hz))) {}

  // First SimTruth (the start pose); false on timeout.
  bool wait_for_truth(std::chrono::nanoseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (truths_.wait_for_data(100ms) && truths_.take_latest(start_).count > 0) return true;
    }
    return false;
  }
  [[nodiscard]] Vec3 start() const { return {start_.position[0], start_.position[1], start_.position[2]}; }

  // Observes until `cycles` DriveStates were seen, `keep_going()` turns false (when given), or timeout.
  template <class KeepGoing>
  Window observe(std::uint64_t cycles, std::chrono::nanoseconds timeout, KeepGoing keep_going) {
    Window window;
    const auto end = std::chrono::steady_clock::now() + timeout;
    const Vec3 p0 = start();
    while (std::chrono::steady_clock::now() < end && keep_going(window) && window.cycles < cycles) {
      if (!states_.wait_for_data(50ms)) continue;
      const auto taken = states_.take_all(std::span<cdpr_DriveState>(states_batch_));
      for (std::size_t k = 0; k < taken.count; ++k) {
        const cdpr_DriveState& s = states_batch_[k];
        if (window.cycles == 0) window.first_cycle = s.cycle;
        window.last_cycle = s.cycle;
        ++window.cycles;
        window.any_sto = window.any_sto || s.sto;
        for (std::size_t i = 0; i < 8; ++i) {
          window.any_brake = window.any_brake || s.brake_engaged[i];
          window.always_enabled = window.always_enabled && s.enabled[i];
          window.fault_bits |= s.drive_fault[i];
          window.torque_sum[i] += s.torque_measured[i];
        }
      }
      const auto truths = truths_.take_all(std::span<cdpr_SimTruth>(truth_batch_));
      for (std::size_t k = 0; k < truths.count; ++k) {
        const Vec3 p{truth_batch_[k].position[0], truth_batch_[k].position[1], truth_batch_[k].position[2]};
        window.max_excursion = std::max(window.max_excursion, (p - p0).norm());
        window.last_position = p;
        ++window.truths;
      }
    }
    return window;
  }
  Window observe(std::uint64_t cycles, std::chrono::nanoseconds timeout) {
    return observe(cycles, timeout, [](const Window&) { return true; });
  }

 private:
  static dds::Qos deep(dds::Qos qos) {
    qos.keep_last(64);
    return qos;
  }
  dds::Subscriber subscriber_;
  dds::Reader<cdpr_DriveState> states_;
  dds::Reader<cdpr_SimTruth> truths_;
  std::array<cdpr_DriveState, 64> states_batch_{};
  std::array<cdpr_SimTruth, 64> truth_batch_{};
  cdpr_SimTruth start_{};
};

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The last line of a peer's stdout log that parses as JSON.
nlohmann::json peer_result(const launch::ProcessInfo& info) {
  std::istringstream lines(read_file(info.stdout_log));
  nlohmann::json result;
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line.front() == '{') result = nlohmann::json::parse(line, nullptr, false);
  }
  return result;
}

// DDS Security accepts domain ids 0..230 only (governance.xml); TestEnvironment picks 1..232.
constexpr std::uint32_t kMaxSecureDomainId = 230;

TestEnvironment secured_environment(const std::string& cell) {
  TestEnvironment env(cell);
  if (env.domain_id() <= kMaxSecureDomainId) return env;
  ::setenv("CDPR_TEST_DOMAIN", std::to_string(1 + env.domain_id() % kMaxSecureDomainId).c_str(), 1);
  return TestEnvironment(cell);
}

TEST(SecuredCell, HoldsThePlatformAndRefusesOutsiders) {
  const CellModel& cell = test::cell("romp");
  const TestEnvironment env = secured_environment("romp");
  TestSummary summary;

  // 1. Certificates, permissions and Cyclone sections for this test's partition only.
  const fs::path certs = env.log_directory() / "security";
  const std::string make_certs = "CDPR_SECURITY_PARTITIONS='" + env.partition() + "' CDPR_SECURITY_NETWORK_XML='" +
                                 cyclonedds_config().string() + "' '" + CDPR_MAKE_CERTS + "' '" + certs.string() +
                                 "' > '" + (env.log_directory() / "make-certs.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(make_certs.c_str()), 0) << make_certs << "\n" << read_file(env.log_directory() / "make-certs.log");
  // CDPR_SECURITY_BASELINE=1: the same scenario without security (diagnostics only: shows what
  // the outsiders can do to an unsecured cell; the security assertions are then not made).
  const char* baseline_env = std::getenv("CDPR_SECURITY_BASELINE");
  const bool baseline = baseline_env != nullptr && std::string(baseline_env) == "1";
  const auto uri = [&](const std::string& identity) {
    if (baseline) return "file://" + cyclonedds_config().string();
    return "file://" + cyclonedds_config().string() + ",file://" + (certs / (identity + ".xml")).string();
  };
  const auto secured = [&](launch::ProcessSpec spec, const std::string& identity) {
    spec.environment = {"CYCLONEDDS_URI=" + uri(identity)};
    spec.unset_environment = {"CDPR_CYCLONEDDS_CONFIG", "CDPR_DOMAIN"};
    return spec;
  };
  const auto peer = [&](const std::string& name, const std::string& mode, const std::string& cyclonedds_uri,
                        std::vector<std::string> extra) {
    launch::ProcessSpec spec;
    spec.name = name;
    spec.executable = CDPR_DDS_PEER;
    spec.arguments = {"--mode", mode, "--domain", std::to_string(env.domain_id()), "--partition", env.partition(),
                      "--rate", std::to_string(cell.control.rate)};
    spec.arguments.insert(spec.arguments.end(), extra.begin(), extra.end());
    spec.environment = {"CYCLONEDDS_URI=" + cyclonedds_uri};
    spec.unset_environment = {"CDPR_CYCLONEDDS_CONFIG", "CDPR_DOMAIN"};
    return spec;
  };

  // 2. This process joins the domain as "monitor" first: the group's status watcher and the
  //    observer share this secured domain (one domain per id and process).
  const dds::DomainConfig secure{env.domain_id(), uri("monitor"), "security test, identity monitor"};
  const dds::Participant participant(secure, "security-test");
  launch::ProcessGroupOptions group_options = env.group_options();
  group_options.domain = secure;
  launch::ProcessGroup group(group_options);
  group.start(secured(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 200, .lockstep_start_timeout_ms = 90000}), "sim"));
  group.start(secured(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}), "control"));
  const auto ready = group.wait_ready({"sim", "control"}, kSecureReadyTimeout);
  ASSERT_TRUE(ready) << ready.message << "\nsim: " << group.stderr_tail("sim") << "\ncontrol: " << group.stderr_tail("control");

  SecureObserver observer(participant, env.partition(), cell.control.rate);
  ASSERT_TRUE(observer.wait_for_truth(60s)) << "no SimTruth through the secured monitor participant";

  // 3. Secured cell holds the platform (after 500 cycles of settling: the torque reference below
  //    must not contain the start-up transient).
  const Window settle = observer.observe(500, 120s);
  ASSERT_GE(settle.cycles, 500U) << "secured cell did not run (last cycle " << settle.last_cycle << ")";
  const Window hold = observer.observe(1000, 120s);
  ASSERT_GE(hold.cycles, 1000U) << "secured cell did not run 1000 cycles (last " << hold.last_cycle << ")";
  EXPECT_FALSE(hold.any_sto);
  EXPECT_FALSE(hold.any_brake);
  EXPECT_TRUE(hold.always_enabled);
  EXPECT_EQ(hold.fault_bits, 0U);
  summary["start_position_m"] = {observer.start().x(), observer.start().y(), observer.start().z()};
  summary["hold_cycles"] = hold.cycles;
  summary["hold_excursion_m"] = hold.max_excursion;

  // 4. Unauthenticated participant: reads and injects DriveCommand (torque 0, enable false: a
  //    command that would brake the drives if it were accepted) for 4 s.
  group.start(peer("inject", "inject", "file://" + cyclonedds_config().string(), {"--seconds", "4", "--torque", "0"}));
  const Window during = observer.observe(1U << 30, 60s, [&](const Window&) { return group.running("inject"); });
  ASSERT_TRUE(group.wait_exit("inject", 30s).has_value()) << "inject peer did not end";
  const nlohmann::json inject = peer_result(group.info("inject"));
  ASSERT_TRUE(inject.is_object()) << "inject peer printed no result: " << group.stderr_tail("inject");
  if (baseline) {
    std::printf("baseline (no security): inject %s, torque change %.3f N*m, sto %d, brake %d\n", inject.dump().c_str(),
                [&] { double m = 0; for (std::size_t i = 0; i < 8; ++i) m = std::max(m, std::abs(during.mean_torque(i) - hold.mean_torque(i))); return m; }(),
                during.any_sto ? 1 : 0, during.any_brake ? 1 : 0);
    GTEST_SKIP() << "CDPR_SECURITY_BASELINE=1: unsecured diagnostics run, no security assertions";
  }
  EXPECT_EQ(inject["drive_state_samples"], 0) << inject.dump();
  EXPECT_EQ(inject["drive_command_samples"], 0) << inject.dump();
  EXPECT_EQ(inject["sim_truth_samples"], 0) << inject.dump();
  EXPECT_EQ(inject["drive_command_matched_readers"], 0) << inject.dump();
  EXPECT_GT(inject["commands_written"].get<int>(), 100) << inject.dump();
  EXPECT_GT(during.cycles, 100U) << "the cell did not run while the outsider injected";
  EXPECT_FALSE(during.any_sto) << "STO while an unauthenticated participant wrote DriveCommand";
  EXPECT_FALSE(during.any_brake) << "brake while an unauthenticated participant wrote DriveCommand";
  EXPECT_TRUE(during.always_enabled);
  double torque_change = 0.0;
  for (std::size_t i = 0; i < 8; ++i) torque_change = std::max(torque_change, std::abs(during.mean_torque(i) - hold.mean_torque(i)));
  summary["inject"] = inject;
  summary["inject_cycles"] = during.cycles;
  summary["inject_torque_change_Nm"] = torque_change;

  // 5. The intruder identity: authenticated (reads DriveState) but no writer of DriveCommand / SafetyState.
  group.start(peer("intruder", "intruder", uri("intruder"), {"--seconds", "60"}));
  const Window intruding = observer.observe(1U << 30, 120s, [&](const Window&) { return group.running("intruder"); });
  ASSERT_TRUE(group.wait_exit("intruder", 30s).has_value()) << "intruder peer did not end";
  const nlohmann::json intruder = peer_result(group.info("intruder"));
  ASSERT_TRUE(intruder.is_object()) << "intruder peer printed no result: " << group.stderr_tail("intruder");
  EXPECT_EQ(intruder["drive_state_received"], true) << "the intruder identity should authenticate and read: " << intruder.dump();
  EXPECT_EQ(intruder["drive_command_writer"].get<std::string>().rfind("refused", 0), 0U) << intruder.dump();
  EXPECT_EQ(intruder["safety_state_writer"].get<std::string>().rfind("refused", 0), 0U) << intruder.dump();
  EXPECT_FALSE(intruding.any_sto);
  EXPECT_FALSE(intruding.any_brake);
  summary["intruder"] = intruder;

  // 6. Still held, both services alive.
  const Window after = observer.observe(500, 60s);
  EXPECT_GE(after.cycles, 500U);
  EXPECT_FALSE(after.any_sto);
  EXPECT_FALSE(after.any_brake);
  EXPECT_TRUE(group.running("sim"));
  EXPECT_TRUE(group.running("control"));
  summary["during_excursion_m"] = during.max_excursion;
  summary["intruder_excursion_m"] = intruding.max_excursion;
  summary["after_excursion_m"] = after.max_excursion;

  // 7. Physics: the platform held within 5 mm of its start through every window, and the motors
  //    kept the torques of the hold while the outsider injected (torque 0 / enable false would
  //    have changed them by 100 % or braked). A drift fails: the secured cell must hold like the
  //    plain one (ControlLoop.*).
  const double worst = std::max({hold.max_excursion, during.max_excursion, intruding.max_excursion, after.max_excursion});
  summary["hold_verified"] = worst < 0.005;
  ASSERT_LT(worst, 0.005) << "[m] the secured cell did not hold the platform (hold " << hold.max_excursion
                          << ", inject " << during.max_excursion << ", intruder " << intruding.max_excursion << ", after "
                          << after.max_excursion << " m; start " << observer.start().transpose() << ")";
  double largest = 0.0;
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_GT(std::abs(hold.mean_torque(i)), 0.05) << "motor " << i << ": holding torque expected";
    largest = std::max(largest, std::abs(hold.mean_torque(i)));
  }
  EXPECT_LT(torque_change, 0.1 * largest + 0.1) << "[N*m] mean motor torque changed while an outsider injected";
}

}  // namespace
}  // namespace cdpr::integration
