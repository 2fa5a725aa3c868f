#pragma once
// SetpointPlayer: a stand-in for cdpr-trajectory in integration tests. It plays a planned motion
// program as PlatformSetpoint, synchronised to the drive cycles: a thread of the test process with
// its own DriveState reader and PlatformSetpoint / IoCommand writers (DdsProbe), which answers
// every DriveState k with the setpoint for cycle k + lead_cycles (cdpr-control moves a setpoint
// for another cycle along its twist, so neither the lead nor a late sample shifts the motion).
//
// The program is planned by the product itself: plan_program() runs `cdpr gcode plan PROGRAM
// --samples` (services/tools/cmd_gcode.cpp: load_builtin_program / load_gcode_program, the
// workspace check, TrajectoryCursor at the cell rate) and reads the samples back. (The harness
// library does not link cdpr::core_trajectory; the tool is the product's planner.)
//
//   SetpointProgram program = plan_program({.program = "romp-test-trajectory", .cell = "romp",
//                                           .start = "-0.3,-1.4,1.0,0,0,0"});
//   SetpointPlayer player(probe, program, {.hold_cycles = 250, .play_duration = 12.0});
//   player.start();                        // holds sample 0, then plays from motion_start_cycle()
//   player.wait_finished(120s);            // bounded
//   const SetpointSample& d = player.desired_for_cycle(truth.cycle);
//
// Options: the water jet follows the program's M7/M8/M9 (IoCommand, apply_mask water jet), and
// an "oracle" PayloadEstimate (true mass and centre of mass from SimTruth, valid) can be published
// every cycle for PC3 until cdpr-estimation exists.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/pose.hpp"

namespace cdpr::integration {

struct SetpointSample {
  double time = 0.0;                   // [s] from the start of the program
  Pose pose;                           // desired pose in F_b
  Twist twist = Twist::Zero();         // [m/s, rad/s]
  Twist acceleration = Twist::Zero();  // [m/s^2, rad/s^2] (angular part: 0, not in the samples)
  int line = 0;                        // program line
  bool jet = false;                    // water jet on
};

struct SetpointProgram {
  std::string name;
  double rate = 500.0;                  // [Hz] sample k is at t = k / rate
  std::vector<SetpointSample> samples;  // at least one
  [[nodiscard]] double duration() const { return samples.empty() ? 0.0 : samples.back().time; }
  // Sample `index`, clamped to the last one.
  [[nodiscard]] const SetpointSample& at(std::uint64_t index) const;
};

struct PlanRequest {
  std::string program;             // built-in name (romp-test-trajectory, rowc-test-line, ...) or file
  std::string cell;                // "romp" / "rowc" (or a cell file)
  std::string start{};             // "x,y,z,roll,pitch,yaw" [m, deg]; empty = the cell's home
  std::optional<double> mass{};    // [kg] total mass for the workspace check
};

// Plans `request` with the cdpr tool (binary_dir()/services/tools/cdpr, or $CDPR_TOOL_EXECUTABLE)
// at the cell rate. Throws std::runtime_error with the tool's message when it rejects the program.
[[nodiscard]] SetpointProgram plan_program(const PlanRequest& request);

struct SetpointPlayerOptions {
  std::uint64_t hold_cycles = 250;       // cycles of sample 0 (at rest) before the motion starts
  // Setpoints are published this many cycles ahead (for cycle k + lead on DriveState k): the
  // lockstep sim waits for cdpr-control, not for the player, so on a loaded machine the player
  // may lag; cdpr-control moves a setpoint for another cycle along its twist and acceleration
  // (error j dt^3 / 6: 5 um for 16 cycles) and holds only when the newest is 5 cycles old.
  std::uint64_t lead_cycles = 16;
  std::optional<double> play_duration{}; // [s] the stretch to play: finished() after it (the
                                         // program goes on until stop(), so it ends smoothly)
  bool drive_jet = true;                 // IoCommand water jet on/off as the program says
  // Publish PayloadEstimate{mass, centre of mass} = the truth of SimTruth on top of `platform`.
  std::optional<MassProperties> oracle_payload_platform{};
};

class SetpointPlayer {
 public:
  SetpointPlayer(const DdsProbe& probe, const SetpointProgram& program, SetpointPlayerOptions options = {});
  ~SetpointPlayer();  // stops the thread
  SetpointPlayer(const SetpointPlayer&) = delete;
  SetpointPlayer& operator=(const SetpointPlayer&) = delete;

  void start();
  void stop();
  // True once every sample of the played stretch was published (bounded wait).
  [[nodiscard]] bool wait_finished(std::chrono::nanoseconds timeout) const;
  [[nodiscard]] bool finished() const noexcept { return finished_.load(); }
  // The drive cycle whose setpoint is the first sample of the motion (nullopt before the first
  // DriveState).
  [[nodiscard]] std::optional<std::uint64_t> motion_start_cycle() const noexcept;
  // The drive cycle of the last sample of the played stretch (nullopt before the first DriveState).
  [[nodiscard]] std::optional<std::uint64_t> motion_end_cycle() const noexcept;
  // What the player publishes for `cycle`: sample 0 (at rest) before the motion, then the
  // program (its last sample, at rest, after its end).
  [[nodiscard]] SetpointSample desired_for_cycle(std::uint64_t cycle) const;
  [[nodiscard]] std::uint64_t published() const noexcept { return published_.load(); }
  [[nodiscard]] std::uint64_t jet_commands() const noexcept { return jet_commands_.load(); }
  [[nodiscard]] std::uint64_t samples_to_play() const noexcept { return last_index_ + 1; }
  // The player thread got SCHED_FIFO (see run()).
  [[nodiscard]] bool realtime() const noexcept { return realtime_.load(); }
  // DriveStates that arrived while the newest published setpoint was more than 5 cycles old:
  // cdpr-control then held (stale setpoint) and the run does not show the trajectory. Non-zero
  // only on an overloaded machine (the lockstep sim does not wait for the player).
  [[nodiscard]] std::uint64_t late_cycles() const noexcept { return late_cycles_.load(); }

 private:
  void run();

  const SetpointProgram& program_;
  SetpointPlayerOptions options_;
  std::uint64_t last_index_ = 0;  // last sample played
  dds::Reader<cdpr_DriveState> states_;
  dds::Reader<cdpr_SimTruth> truths_;
  dds::Writer<cdpr_PlatformSetpoint> setpoints_;
  dds::Writer<cdpr_IoCommand> io_;
  dds::Writer<cdpr_PayloadEstimate> payload_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> realtime_{false};
  std::atomic<std::uint64_t> late_cycles_{0};
  std::atomic<bool> finished_{false};
  std::atomic<bool> have_start_{false};
  std::atomic<std::uint64_t> start_cycle_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> jet_commands_{0};
  std::thread thread_;
};

}  // namespace cdpr::integration
