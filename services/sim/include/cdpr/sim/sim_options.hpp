#pragma once
// Command line of cdpr-sim: the common service options (service_options.hpp: --cell --domain
// --partition --log-level --log-file) plus
//
//   --mode realtime|lockstep|paced  pacing of the drive cycle (default realtime; tests use lockstep;
//                                deploy/run uses paced: lockstep's order with a wall-clock floor,
//                                paced_schedule.hpp)
//   --paced-bound-ms N           paced: longest wait for the DriveCommand answering a cycle, and for
//                                each follower (default 200); beyond it the service is late for real
//                                and the drives' watchdog counts the cycle as unanswered
//   --lockstep-timeout-ms N      lockstep: longest wait for the DriveCommand answering a cycle once
//                                a controller is commanding (default 100); a timeout is a missed
//                                command
//   --lockstep-start-timeout-ms N  lockstep: longest wait at cycle 0 for the first DriveCommand
//                                (default 30000); afterwards the sim runs on with drives disabled
//   --lockstep-follow LIST       lockstep: services the sim also waits for before stepping a cycle,
//                                comma-separated: setpoint (cdpr-trajectory's PlatformSetpoint),
//                                safety (cdpr-safety's SafetyState; run it with --heartbeat-cycles 1),
//                                payload (cdpr-estimation's PayloadEstimate). Default none.
//   --lockstep-follow-timeout-ms N  lockstep: longest wait for one follower per cycle (default 50)
//   --load NAME                  load attached at start: M0 (= MP, nothing), a plate id of the cell
//                                (M1, M2: plate under the magnets), or a named load of the cell
//                                (MPNC, MP, MPM1, MPM2, ...; see sim_setup.hpp)
//   --calibration FILE           calibration file applied over the cell file
//   --start-pose x,y,z,r,p,y     start pose [m, m, m, deg, deg, deg] (default: the cell's home)
//   --seed N                     noise seed (default: the cell's simulation.seed)
//   --require-safety             drives may only be enabled once a SafetyState allows it (default
//                                off, for tests without cdpr-safety; deploy/run and compose set it)

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/model/types.hpp"
#include "cdpr/runtime/service/service_options.hpp"
#include "cdpr/sim/sim_setup.hpp"

namespace CLI {
class App;
}

namespace cdpr::sim {

enum class SimMode : std::uint8_t {
  kRealtime,  // cycles paced on CLOCK_MONOTONIC with absolute sleeps
  kLockstep,  // a cycle advances when the DriveCommand answering the previous one has arrived
  kPaced,     // lockstep's order, and no cycle starts before its wall-clock due time
};

[[nodiscard]] std::string_view to_string(SimMode mode) noexcept;

// A service whose output for cycle k the lockstep sim waits for before stepping k -> k+1, so that
// every service sees every cycle in order however loaded the machine is (the DriveCommand of
// cdpr-control is always waited for).
enum class LockstepFollower : std::uint8_t {
  kSetpoint,  // PlatformSetpoint.cycle (cdpr-trajectory, one per DriveState)
  kSafety,    // SafetyState.cycle (cdpr-safety with --heartbeat-cycles 1)
  kPayload,   // PayloadEstimate.cycle (cdpr-estimation, one per DriveState)
};
inline constexpr std::size_t kLockstepFollowerCount = 3;

[[nodiscard]] std::string_view to_string(LockstepFollower follower) noexcept;

// "setpoint,safety,payload" (any subset, any order; empty = none). Throws std::invalid_argument
// naming the unknown item.
[[nodiscard]] std::vector<LockstepFollower> parse_lockstep_followers(std::string_view text);

struct SimOptions {
  runtime::ServiceOptions service;
  SimMode mode = SimMode::kRealtime;
  std::chrono::milliseconds lockstep_timeout{100};         // > 0
  std::chrono::milliseconds lockstep_start_timeout{30000}; // >= 0
  std::vector<LockstepFollower> lockstep_followers;        // waited for besides the DriveCommand
  std::chrono::milliseconds lockstep_follow_timeout{50};   // > 0, per follower and cycle
  std::chrono::milliseconds paced_bound{200};              // > 0, paced: command and follower waits
  std::string load;                     // empty = nothing attached (MP)
  std::string calibration_file;         // empty = none
  std::optional<Vec6> start_pose;       // [m, m, m, rad, rad, rad] x y z roll pitch yaw
  StartMotors start_motors = StartMotors::kElastic;  // where the motors stand at the start pose
  bool empty_stands = false;                          // no plate on the stands (only the --load plate exists)
  std::optional<unsigned> seed;
  bool require_safety = false;
  bool home_stops = false;              // the platform rests on stops at the home pose (plant.hpp)
  std::string command_latency_file;     // empty = none (command_latency_log.hpp, written at exit)
};

// Registers the options on `app`, writing into `options` (which must outlive parsing).
void add_sim_options(CLI::App& app, SimOptions& options);

// "x,y,z,roll,pitch,yaw" in [m] and [deg] -> [m] and [rad]. Throws std::invalid_argument naming
// the option, the value and the expected form.
[[nodiscard]] Vec6 parse_start_pose(std::string_view text);

}  // namespace cdpr::sim
