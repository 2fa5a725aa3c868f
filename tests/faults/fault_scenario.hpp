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

#include <cstdint>
#include <filesystem>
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
  std::optional<double> fault_when_y_below;  // [m] fault when SimTruth y drops below (instead of time)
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
  // pid of the running service `name` (cdpr-<name> with this test's partition), -1 if none.
  [[nodiscard]] int service_pid(const std::string& name) const;

  // Faults. Each marks the fault cycle (the last DriveState seen) first.
  void kill_service(const std::string& name, int signal);
  void continue_service(const std::string& name);   // SIGCONT after SIGSTOP
  void sim_fault(int kind, int index, const std::array<double, 6>& wrench = {}, double ramp_rate = 0.0);
  void emergency_stop(int category);
  void teleop_on_and_move(double vy);              // take the lease and push +-y with the dead-man held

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
};

// The table of every row in results/faults (the faults_table test).
[[nodiscard]] std::string fault_table(const std::filesystem::path& directory);

}  // namespace cdpr::integration::faults
