#include "cdpr/sim/sim_options.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace cdpr::sim {

std::string_view to_string(SimMode mode) noexcept {
  switch (mode) {
    case SimMode::kRealtime: return "realtime";
    case SimMode::kLockstep: return "lockstep";
    case SimMode::kPaced: return "paced";
  }
  return "unknown";
}

std::string_view to_string(LockstepFollower follower) noexcept {
  switch (follower) {
    case LockstepFollower::kSetpoint: return "setpoint";
    case LockstepFollower::kSafety: return "safety";
    case LockstepFollower::kPayload: return "payload";
  }
  return "unknown";
}

std::vector<LockstepFollower> parse_lockstep_followers(std::string_view text) {
  std::vector<LockstepFollower> followers;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t comma = text.find(',', begin);
    const std::string_view item = text.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
    bool known = false;
    for (const LockstepFollower f : {LockstepFollower::kSetpoint, LockstepFollower::kSafety, LockstepFollower::kPayload}) {
      if (item == to_string(f)) {
        if (std::find(followers.begin(), followers.end(), f) == followers.end()) followers.push_back(f);
        known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument("--lockstep-follow: unknown follower \"" + std::string(item) +
                                  "\" (expected a comma-separated subset of setpoint,safety,payload)");
    }
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  return followers;
}

Vec6 parse_start_pose(std::string_view text) {
  const auto fail = [&] {
    return std::invalid_argument("--start-pose = \"" + std::string(text) +
                                 "\": expected x,y,z,roll,pitch,yaw in m and degrees (6 finite numbers)");
  };
  std::vector<double> values;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = text.find(',', begin);
    const std::string_view item = text.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
    std::string trimmed(item);
    while (!trimmed.empty() && trimmed.front() == ' ') trimmed.erase(trimmed.begin());
    while (!trimmed.empty() && trimmed.back() == ' ') trimmed.pop_back();
    double value = 0.0;
    const auto [end, error] = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), value);
    if (trimmed.empty() || error != std::errc() || end != trimmed.data() + trimmed.size() || !std::isfinite(value)) {
      throw fail();
    }
    values.push_back(value);
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
  if (values.size() != 6) throw fail();
  constexpr double kDeg = std::numbers::pi / 180.0;
  Vec6 pose;
  pose << values[0], values[1], values[2], values[3] * kDeg, values[4] * kDeg, values[5] * kDeg;
  return pose;
}

void add_sim_options(CLI::App& app, SimOptions& options) {
  runtime::add_service_options(app, options.service, true);
  app.add_option_function<std::string>(
         "--mode",
         [&options](const std::string& value) {
           options.mode = value == "lockstep" ? SimMode::kLockstep
                          : value == "paced"  ? SimMode::kPaced
                                              : SimMode::kRealtime;
         },
         "Cycle pacing: realtime (CLOCK_MONOTONIC, strict), lockstep (advance on each DriveCommand, as fast as "
         "the services go) or paced (lockstep's order, no cycle before its wall-clock time; stalls shift the "
         "schedule)")
      ->check(CLI::IsMember({"realtime", "lockstep", "paced"}))
      ->default_str("realtime");
  app.add_option_function<long>(
         "--lockstep-timeout-ms",
         [&options](long value) { options.lockstep_timeout = std::chrono::milliseconds(value); },
         "Lockstep: longest wait for the DriveCommand answering a cycle [ms] (a timeout is a missed command)")
      ->check(CLI::Range(1L, 600000L))
      ->default_str("100");
  app.add_option_function<long>(
         "--lockstep-start-timeout-ms",
         [&options](long value) { options.lockstep_start_timeout = std::chrono::milliseconds(value); },
         "Lockstep: longest wait at cycle 0 for the first DriveCommand [ms]")
      ->check(CLI::Range(0L, 3600000L))
      ->default_str("30000");
  app.add_option_function<std::string>(
      "--lockstep-follow",
      [&options](const std::string& value) { options.lockstep_followers = parse_lockstep_followers(value); },
      "Lockstep and paced: also wait for these services' output of each cycle: setpoint,safety,payload (default none)");
  app.add_option_function<long>(
         "--lockstep-follow-timeout-ms",
         [&options](long value) { options.lockstep_follow_timeout = std::chrono::milliseconds(value); },
         "Lockstep: longest wait for one follower per cycle [ms]")
      ->check(CLI::Range(1L, 600000L))
      ->default_str("50");
  app.add_option_function<long>(
         "--paced-bound-ms",
         [&options](long value) { options.paced_bound = std::chrono::milliseconds(value); },
         "Paced: longest wait for the DriveCommand answering a cycle and for each follower [ms]; a longer "
         "silence is a missed command (the drives' watchdog counts it)")
      ->check(CLI::Range(1L, 10000L))
      ->default_str("200");
  app.add_option("--load", options.load,
                 "Load attached at start: M0 (nothing), a plate id (M1, M2) or a named load of the cell (MPNC, MPM2...)");
  app.add_option("--calibration", options.calibration_file, "Calibration file applied over the cell file")
      ->check(CLI::ExistingFile);
  app.add_option_function<std::string>(
      "--start-pose", [&options](const std::string& value) { options.start_pose = parse_start_pose(value); },
      "Start pose x,y,z,roll,pitch,yaw [m, deg] (default: the cell's home), static equilibrium, brakes on");
  app.add_option_function<std::string>(
         "--start-motors",
         [&options](const std::string& value) {
           options.start_motors = value == "rigid" ? StartMotors::kRigid : StartMotors::kElastic;
         },
         "Motors at the start pose: elastic (the platform at rest exactly there) or rigid (at the rigid-cable "
         "angles a controller without elastic compensation holds; the platform sags by the cables' stretch)")
      ->check(CLI::IsMember({"elastic", "rigid"}))
      ->default_str("elastic");
  app.add_flag("--empty-stands", options.empty_stands,
               "No plate on the stands: only the --load plate exists (position-control experiments without parts)");
  app.add_option("--seed", options.seed, "Noise seed (default: the cell's simulation seed)");
  app.add_flag("--home-stops", options.home_stops,
               "Model the home stops: the platform rests on seats at the cell's home pose (manual calibration)");
  app.add_option("--command-latency-out", options.command_latency_file,
                 "Write each cycle's DriveState-written -> DriveCommand-arrived latency to FILE at exit "
                 "(the first 10 minutes; tests/latency/drive_latency)");
  app.add_flag("--require-safety", options.require_safety,
               "Drives enable only once a SafetyState allows it (deploy/run and compose set it)");
}

}  // namespace cdpr::sim
