#pragma once
// One fault scenario: the whole cell started by the launcher behind deploy/run (cdpr-launch,
// lockstep, headless, services restarted when they die as compose would), the test program
// started over DDS, a fault injected at a drive cycle chosen from a fixed seed, and the reaction
// measured from the simulator's ground truth and the drives' state:
//   - the safety causes reported (codes and operator texts),
//   - the drive cycles from the fault to the brakes engaged on every drive,
//   - the platform travel after the fault (SimTruth),
//   - the tension extremes from the fault until the brakes hold (and after),
//   - whether the other services kept running,
//   - recovery: the killed service restarted (or a hung one continued), RESET accepted, the program
//     started again from the measured pose.
// Each scenario writes its row to results/faults/<name>.json; the faults_table test prints them.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"

namespace cdpr::integration::faults {

struct ScenarioOptions {
  std::string cell{"romp"};
  std::string program;                  // built-in program (default: the cell's test trajectory)
  std::string program_text;             // G-code text instead of a built-in (program = its name)
  std::string load;                     // sim load (launcher --load)
  std::vector<std::string> launcher_arguments;  // extra launcher options
  unsigned seed{1};                     // fault time: uniform in [fault_after_min, fault_after_max] s
  double fault_after_min{3.0};          // [s] of program time
  double fault_after_max{8.0};          // [s]
  // Fault when this holds for the newest SimTruth while the program runs (instead of the time):
  // e.g. the platform passing y = 0 at speed. fault_when_text describes it for the messages.
  std::function<bool(const cdpr_SimTruth&)> fault_when;
  std::string fault_when_text;
  bool trace{false};                    // also write the per-cycle trace (log dir, trace.csv);
                                        // environment CDPR_FAULT_TRACE=1: for every scenario
};

// One drive cycle as the test saw it: the DriveState and the newest SimTruth.
struct TraceSample {
  std::uint64_t cycle{0};               // DriveState cycle
  std::uint64_t truth_cycle{0};         // SimTruth cycle (the newest one taken)
  std::array<double, 3> position{};     // [m] true
  std::array<double, 6> twist{};        // [m/s, rad/s] true
  std::array<double, kCableCount> tension{};  // [N] true
  std::array<double, kCableCount> torque{};   // [N·m] measured drive torque
  std::array<double, kCableCount> qdot{};     // [rad/s]
  bool sto{false};
  bool all_brakes{false};
  int safety_state{-1};
  int motion_state{-1};
};

struct Reaction {
  std::set<int> cause_codes;            // cdpr_SafetyCauseCode of every cause seen after the fault
  std::vector<std::string> cause_texts;
  std::optional<std::uint64_t> brake_cycles;  // fault -> every brake engaged [cycles]
  std::optional<std::uint64_t> stop_cycles;   // fault -> SafetyState STOPPED [cycles]
  double travel{0.0};                   // [m] max |P - P(fault)| after the fault
  double tension_min{0.0};              // [N] from the fault to 1 s after the brakes
  double tension_max{0.0};              // [N]
  double pre_fault_tension_min{0.0};    // [N] over the 0.5 s before the fault
  double pre_fault_tension_max{0.0};    // [N]
  bool slack{false};                    // a cable (other than an excluded one) went slack
  double fault_speed{0.0};              // [m/s] |v| (true) at the fault
  std::array<double, 6> fault_twist{};  // [m/s, rad/s] true twist at the fault
  double rest_distance{0.0};            // [m] |P(end of observe) - P(fault)|
  double end_speed{0.0};                // [m/s] |v| (true) at the end of observe()
  double peak_acceleration{0.0};        // [m/s^2] max |dv/dt| (true, linear) after the fault
  std::string causes_now;               // texts of the newest SafetyState's causes (messages)
  std::vector<std::string> services_down;   // services not running at the end of observe()
  bool recovered{false};                // RESET accepted and the program running again
  std::string recovery_note;
};

class FaultScenario {
 public:
  explicit FaultScenario(ScenarioOptions options);
  ~FaultScenario();
  FaultScenario(const FaultScenario&) = delete;
  FaultScenario& operator=(const FaultScenario&) = delete;

  // Starts the cell, waits for NORMAL, loads and starts the program, runs to the fault cycle.
  // Failures are reported with gtest (ASSERT-style: check HasFatalFailure() after it).
  void start();

  [[nodiscard]] const CellModel& cell() const noexcept { return *cell_; }
  [[nodiscard]] const TestEnvironment& environment() const noexcept { return env_; }
  [[nodiscard]] DdsProbe& probe() noexcept { return *probe_; }
  [[nodiscard]] std::uint64_t fault_cycle() const noexcept { return fault_cycle_; }
  [[nodiscard]] int motion_state() const;   // newest MotionStatus state (-1 before the first)
  [[nodiscard]] const std::vector<TraceSample>& trace() const noexcept { return trace_; }
  // pid of the running service `name` (cdpr-<name> with this test's partition), -1 if none.
  [[nodiscard]] int service_pid(const std::string& name) const;

  // Faults. Each marks the fault cycle (the last DriveState seen) first.
  void kill_service(const std::string& name, int signal);
  void continue_service(const std::string& name);   // SIGCONT after SIGSTOP
  void sim_fault(int kind, int index, const std::array<double, 6>& wrench = {}, double ramp_rate = 0.0);
  void emergency_stop(int category);
  // Teleoperation: aborts the program, streams TeleopCommand (dead-man held, normalized twist
  // vy along y, every 10 drive cycles as an HMI would) and only then requests TELEOP_ON (the
  // trajectory service takes the lease only with a recent command and the dead-man held), then
  // moves for `seconds`. The stream keeps running (also through observe()) until stop_teleop().
  void start_teleop(double vy, double seconds);
  void stop_teleop();

  // Watches at most `seconds` of drive time until a DriveState reports STO; its cycle, if one did.
  std::optional<std::uint64_t> wait_for_sto(double seconds);

  // Observes `seconds` of drive time after the fault and measures the reaction. Cable
  // `excluded_cable` (0-based, e.g. a broken one) is left out of the slack check.
  Reaction observe(double seconds, int excluded_cable = -1);

  // Recovery: waits for the victim to run again (restarted by the launcher), resets until NORMAL,
  // starts the program again and checks that the platform moves along it.
  void recover(Reaction& reaction, const std::string& victim);

  // Writes results/faults/<name>.json with the figures of `reaction`.
  void write_row(const std::string& name, const Reaction& reaction, nlohmann::json extra = {}) const;

 private:
  void mark_fault();
  // Per DriveState: poll the topics, feed the teleop stream, record the trace.
  void on_cycle(const cdpr_DriveState& state);
  LoopResult watch(std::uint64_t cycles, std::chrono::nanoseconds timeout, const std::function<bool()>& until = {});
  void write_trace() const;
  [[nodiscard]] bool wait_safety(int state, std::chrono::seconds timeout);
  std::uint64_t request(int kind, const std::string& name = {}, const std::string& text = {});

  ScenarioOptions options_;
  TestEnvironment env_;
  const CellModel* cell_;
  std::unique_ptr<launch::ProcessGroup> group_;
  std::unique_ptr<DdsProbe> probe_;
  std::unique_ptr<DriveLoop> loop_;
  struct Topics;
  std::unique_ptr<Topics> topics_;
  std::uint64_t fault_cycle_{0};
  Vec3 fault_position_{Vec3::Zero()};
  std::uint64_t request_id_{1000};
  std::vector<TraceSample> trace_;
  std::size_t fault_trace_index_{0};
  bool teleop_streaming_{false};
  double teleop_vy_{0.0};
  std::uint64_t teleop_seq_{0};
  std::uint64_t teleop_sent_cycle_{0};
};

// "cause; cause; ..." of every cause seen after the fault (for failure messages).
[[nodiscard]] std::string causes_text(const Reaction& reaction);

// The table of every row in results/faults (the faults_table test) and whether it is complete:
// at least one row, and every row written by a case without a failed check up to its row.
struct FaultTable {
  std::string text;
  std::size_t rows = 0;
  std::size_t failed = 0;  // rows of cases that had failed a check when they wrote them
  [[nodiscard]] bool ok() const { return rows > 0 && failed == 0; }
};
[[nodiscard]] FaultTable fault_table(const std::filesystem::path& directory);
// Removes the rows of earlier runs (the faults_table_reset test, before the suite).
void reset_fault_table(const std::filesystem::path& directory);

}  // namespace cdpr::integration::faults
