#include "fault_scenario.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration::faults {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string default_program(const std::string& cell) {
  return cell == "rowc" ? "rowc-test-line" : "romp-test-trajectory";
}

fs::path rows_dir() { return results_dir() / "faults"; }

}  // namespace

struct FaultScenario::Topics {
  explicit Topics(DdsProbe& probe)
      : safety(probe.reader<cdpr_SafetyState>()),
        motion(probe.reader<cdpr_MotionStatus>()),
        services(probe.reader<cdpr_ServiceStatus>(64)),
        motion_requests(probe.writer<cdpr_MotionRequest>()),
        safety_requests(probe.writer<cdpr_SafetyRequest>()),
        sim_commands(probe.writer<cdpr_SimCommand>()),
        teleop(probe.writer<cdpr_TeleopCommand>()) {}

  // Takes the newest SafetyState / MotionStatus; remembers every cause code seen.
  void poll() {
    if (safety.take_latest(safety_sample).count > 0) {
      safety_state = static_cast<int>(safety_sample->state);
      have_safety = true;
      current_causes.clear();
      for (std::uint32_t i = 0; i < safety_sample->causes._length; ++i) {
        const cdpr_SafetyCause& cause = safety_sample->causes._buffer[i];
        if (!current_causes.empty()) current_causes += "; ";
        current_causes += dds::view(cause.text);
        if (!collecting) continue;
        if (codes.insert(static_cast<int>(cause.code)).second) texts.emplace_back(dds::view(cause.text));
      }
      if (collecting && safety_state == cdpr_SAFETY_STOPPED && !stopped_cycle) stopped_cycle = safety_sample->cycle;
    }
    if (motion.take_latest(motion_sample).count > 0) {
      motion_state = static_cast<int>(motion_sample->state);
      last_request_id = motion_sample->last_request_id;
      last_accepted = motion_sample->last_request_accepted;
      last_reason = std::string(dds::view(motion_sample->last_request_reason));
      have_motion = true;
    }
    std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> batch;
    const auto taken = services.take_all(std::span(batch));
    for (std::size_t i = 0; i < taken.count; ++i) {
      service_state[std::string(dds::view(batch[i]->name))] = {static_cast<int>(batch[i]->state), batch[i]->pid};
    }
  }

  dds::Reader<cdpr_SafetyState> safety;
  dds::Reader<cdpr_MotionStatus> motion;
  dds::Reader<cdpr_ServiceStatus> services;
  dds::Writer<cdpr_MotionRequest> motion_requests;
  dds::Writer<cdpr_SafetyRequest> safety_requests;
  dds::Writer<cdpr_SimCommand> sim_commands;
  dds::Writer<cdpr_TeleopCommand> teleop;
  dds::OwnedSample<cdpr_SafetyState> safety_sample;
  dds::OwnedSample<cdpr_MotionStatus> motion_sample;
  int safety_state{-1};
  bool have_safety{false};
  std::string current_causes;  // texts of the newest SafetyState's causes
  int motion_state{-1};
  bool have_motion{false};
  std::uint64_t last_request_id{0};
  bool last_accepted{false};
  std::string last_reason;
  bool collecting{false};
  std::set<int> codes;
  std::vector<std::string> texts;
  std::optional<std::uint64_t> stopped_cycle;
  std::map<std::string, std::pair<int, int>> service_state;  // name -> (LifecycleState, pid)
};

FaultScenario::FaultScenario(ScenarioOptions options)
    : options_(std::move(options)), env_(options_.cell), cell_(&test::cell(options_.cell)) {
  if (options_.program.empty()) options_.program = default_program(options_.cell);
}

FaultScenario::~FaultScenario() = default;

void FaultScenario::start() {
  group_ = std::make_unique<launch::ProcessGroup>(env_.group_options());
  std::vector<std::string> arguments{"--lockstep", "--headless", "--restart-services", "--run-dir",
                                     (env_.log_directory() / "run").string()};
  if (!options_.load.empty()) arguments.insert(arguments.end(), {"--load", options_.load});
  arguments.insert(arguments.end(), options_.launcher_arguments.begin(), options_.launcher_arguments.end());
  group_->start(launcher_process(env_, arguments));
  const auto ready = group_->wait_ready({"launcher"}, 180s);
  ASSERT_TRUE(ready) << ready.message << "\n" << group_->stderr_tail("launcher", 40);

  probe_ = std::make_unique<DdsProbe>(env_, cell_->control.rate);
  loop_ = std::make_unique<DriveLoop>(*probe_);
  topics_ = std::make_unique<Topics>(*probe_);
  ASSERT_TRUE(loop_->wait_for_sim(kDiscoveryTimeout, cell_->force_sensors.present));
  ASSERT_TRUE(wait_safety(cdpr_SAFETY_NORMAL, 60s)) << "the cell did not reach NORMAL after start";
  ASSERT_TRUE(topics_->motion_requests.wait_for_readers(1, kDiscoveryTimeout)) << "no cdpr-trajectory";

  const std::uint64_t load = request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, options_.program, options_.program_text);
  ASSERT_NE(load, 0u);
  ASSERT_TRUE(topics_->last_accepted) << "program " << options_.program << " refused: " << topics_->last_reason;
  const std::uint64_t start = request(cdpr_MOTION_REQUEST_START);
  ASSERT_NE(start, 0u);
  ASSERT_TRUE(topics_->last_accepted) << "start refused: " << topics_->last_reason;

  std::mt19937 rng(options_.seed);
  std::uniform_real_distribution<double> after(options_.fault_after_min, options_.fault_after_max);
  const auto cycles = static_cast<std::uint64_t>(after(rng) * cell_->control.rate);
  const auto run = loop_->observe(options_.fault_when_y_below ? 1000000 : cycles, 300s, [this](const cdpr_DriveState&) {
    topics_->poll();
    return options_.fault_when_y_below && topics_->motion_state == cdpr_MOTION_STATE_RUNNING &&
           loop_->last_truth().position[1] < *options_.fault_when_y_below;
  });
  ASSERT_TRUE(run.reached) << "the cell stopped before the fault (cycle " << run.last_cycle
                           << "; safety causes: " << topics_->current_causes << ")";
  ASSERT_EQ(topics_->safety_state, cdpr_SAFETY_NORMAL) << "safety stop before the fault: " << topics_->current_causes;
  ASSERT_EQ(topics_->motion_state, cdpr_MOTION_STATE_RUNNING) << "the program is not running at the fault time";
}

int FaultScenario::service_pid(const std::string& name) const {
  return find_process("cdpr-" + name, env_.partition());
}

void FaultScenario::mark_fault() {
  topics_->poll();
  topics_->collecting = true;
  topics_->codes.clear();
  topics_->texts.clear();
  topics_->stopped_cycle.reset();
  fault_cycle_ = loop_->last_state().cycle;
  const cdpr_SimTruth& truth = loop_->last_truth();
  fault_position_ = Vec3(truth.position[0], truth.position[1], truth.position[2]);
  loop_->reset_truth_stats();
}

void FaultScenario::kill_service(const std::string& name, int signal) {
  const int pid = service_pid(name);
  ASSERT_GT(pid, 0) << "cdpr-" << name << " is not running";
  mark_fault();
  ASSERT_EQ(::kill(pid, signal), 0);
}

void FaultScenario::continue_service(const std::string& name) {
  const int pid = service_pid(name);
  if (pid > 0) ::kill(pid, SIGCONT);
}

void FaultScenario::sim_fault(int kind, int index, const std::array<double, 6>& wrench, double ramp_rate) {
  mark_fault();
  cdpr_SimCommand command{};
  command.request_id = ++request_id_;
  command.fault = static_cast<cdpr_SimFaultKind>(kind);
  command.index = index;
  for (int i = 0; i < 6; ++i) command.wrench[i] = wrench[static_cast<std::size_t>(i)];
  command.ramp_rate = ramp_rate;
  ASSERT_EQ(topics_->sim_commands.write(command), dds::WriteResult::ok);
}

void FaultScenario::emergency_stop(int category) {
  mark_fault();
  dds::OwnedSample<cdpr_SafetyRequest> estop;
  estop->request_id = ++request_id_;
  estop->kind = cdpr_SAFETY_REQUEST_EMERGENCY_STOP;
  estop->category = static_cast<cdpr_StopCategory>(category);
  dds::assign_string(estop->operator_id, "fault-suite");
  dds::assign_string(estop->reason, "fault suite e-stop");
  ASSERT_EQ(topics_->safety_requests.write(*estop), dds::WriteResult::ok);
}

void FaultScenario::teleop_on_and_move(double vy) {
  (void)request(cdpr_MOTION_REQUEST_ABORT);
  (void)loop_->observe(static_cast<std::uint64_t>(cell_->control.rate), 60s);  // abort: soft stop to rest
  const std::uint64_t on = request(cdpr_MOTION_REQUEST_TELEOP_ON, "", "");
  ASSERT_NE(on, 0u);
  ASSERT_TRUE(topics_->last_accepted) << "teleop refused: " << topics_->last_reason;
  // 1 s of the dead-man held with a +-y twist at the HMI rate (every 10 drive cycles).
  cdpr_TeleopCommand command{};
  std::snprintf(command.operator_id, sizeof command.operator_id, "%s", "fault-suite");
  for (std::uint64_t i = 0; i < 50; ++i) {
    command.seq = i + 1;
    command.twist[1] = vy;
    command.dead_man = true;
    (void)topics_->teleop.write(command);
    (void)loop_->observe(10, 30s);
  }
  topics_->poll();
  EXPECT_EQ(topics_->motion_state, cdpr_MOTION_STATE_TELEOP);
  // The e-stop comes while the dead-man is still held (the writer keeps sending in observe()).
  emergency_stop(cdpr_STOP_CATEGORY_NONE);
  for (std::uint64_t i = 0; i < 20; ++i) {
    command.seq = 100 + i;
    (void)topics_->teleop.write(command);
    (void)loop_->observe(10, 30s);
  }
}

Reaction FaultScenario::observe(double seconds, int excluded_cable) {
  Reaction reaction;
  const auto total = static_cast<std::uint64_t>(seconds * cell_->control.rate);
  const std::size_t history_start = loop_->history().size();
  const auto result = loop_->observe(total, 600s, [this](const cdpr_DriveState&) {
    topics_->poll();
    return false;
  });
  (void)result;
  topics_->poll();
  const auto& history = loop_->history();
  for (std::size_t i = history_start; i < history.size(); ++i) {
    if (history[i].cycle >= fault_cycle_ && history[i].all_brakes) {
      reaction.brake_cycles = history[i].cycle - fault_cycle_;
      break;
    }
  }
  if (topics_->stopped_cycle && *topics_->stopped_cycle >= fault_cycle_) reaction.stop_cycles = *topics_->stopped_cycle - fault_cycle_;
  const TruthStats& stats = loop_->truth_stats();
  reaction.travel = stats.max_excursion(fault_position_);
  double t_min = 1e300, t_max = -1e300;
  for (int c = 0; c < kCableCount; ++c) {
    if (c == excluded_cable) continue;
    t_min = std::min(t_min, stats.tension_min(c));
    t_max = std::max(t_max, stats.tension_max(c));
    reaction.slack = reaction.slack || stats.ever_slack[static_cast<std::size_t>(c)];
  }
  reaction.tension_min = t_min;
  reaction.tension_max = t_max;
  reaction.cause_codes = topics_->codes;
  reaction.cause_texts = topics_->texts;
  for (const char* name : {"sim", "control", "trajectory", "estimation", "safety"}) {
    if (service_pid(name) < 0) reaction.services_down.emplace_back(name);
  }
  return reaction;
}

void FaultScenario::recover(Reaction& reaction, const std::string& victim) {
  // The victim runs again (the launcher restarts dead services; a hung one was continued).
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline && !victim.empty() && service_pid(victim) < 0) {
    std::this_thread::sleep_for(100ms);
  }
  if (!victim.empty() && service_pid(victim) < 0) {
    reaction.recovery_note = "cdpr-" + victim + " did not come back";
    return;
  }
  // RESET as a maintainer until accepted (the causes must clear first), then start again.
  const auto reset_deadline = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < reset_deadline) {
    dds::OwnedSample<cdpr_SafetyRequest> reset;
    reset->request_id = ++request_id_;
    reset->kind = cdpr_SAFETY_REQUEST_RESET;
    dds::assign_string(reset->operator_id, "fault-suite");
    dds::assign_string(reset->reason, "recovery after the fault");
    (void)topics_->safety_requests.write(*reset);
    if (wait_safety(cdpr_SAFETY_NORMAL, 3s)) break;
  }
  if (topics_->safety_state != cdpr_SAFETY_NORMAL) {
    reaction.recovery_note = "RESET not accepted within 90 s";
    return;
  }
  const std::uint64_t load = request(cdpr_MOTION_REQUEST_LOAD_PROGRAM, options_.program, options_.program_text);
  const std::uint64_t start = load != 0 ? request(cdpr_MOTION_REQUEST_START) : 0;
  if (start == 0 || !topics_->last_accepted) {
    reaction.recovery_note = "start after reset refused: " + topics_->last_reason;
    return;
  }
  const cdpr_SimTruth before = loop_->last_truth();
  loop_->reset_truth_stats();
  (void)loop_->observe(static_cast<std::uint64_t>(3.0 * cell_->control.rate), 300s, [this](const cdpr_DriveState&) {
    topics_->poll();
    return false;
  });
  const Vec3 from(before.position[0], before.position[1], before.position[2]);
  const double moved = loop_->truth_stats().max_excursion(from);
  reaction.recovered = topics_->motion_state == cdpr_MOTION_STATE_RUNNING && moved > 0.002 &&
                       topics_->safety_state == cdpr_SAFETY_NORMAL;
  std::ostringstream note;
  note << "restarted program moved " << std::fixed << std::setprecision(1) << moved * 1000.0 << " mm in 3 s";
  reaction.recovery_note = note.str();
}

bool FaultScenario::wait_safety(int state, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    topics_->poll();
    if (topics_->have_safety && topics_->safety_state == state) return true;
    (void)loop_->observe(5, 2s);
  }
  return false;
}

std::uint64_t FaultScenario::request(int kind, const std::string& name, const std::string& text) {
  dds::OwnedSample<cdpr_MotionRequest> r;
  r->request_id = ++request_id_;
  r->kind = static_cast<cdpr_MotionRequestKind>(kind);
  dds::assign_string(r->program_name, name);
  dds::assign_string(r->program_text, text);
  dds::assign_string(r->operator_id, "fault-suite");
  r->speed_fraction = 1.0;
  if (topics_->motion_requests.write(*r) != dds::WriteResult::ok) return 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    topics_->poll();
    if (topics_->last_request_id == r->request_id) return r->request_id;
    (void)loop_->observe(2, 1s);
  }
  ADD_FAILURE() << "no MotionStatus answer to request " << r->request_id << " (kind " << kind << ")";
  return 0;
}

void FaultScenario::write_row(const std::string& name, const Reaction& reaction, nlohmann::json extra) const {
  nlohmann::json row = std::move(extra);
  row["case"] = name;
  row["cell"] = options_.cell;
  row["fault_cycle"] = fault_cycle_;
  row["causes"] = reaction.cause_texts;
  row["cause_codes"] = std::vector<int>(reaction.cause_codes.begin(), reaction.cause_codes.end());
  row["brake_cycles"] = reaction.brake_cycles ? nlohmann::json(*reaction.brake_cycles) : nlohmann::json(nullptr);
  row["brake_ms"] = reaction.brake_cycles ? nlohmann::json(1000.0 * static_cast<double>(*reaction.brake_cycles) / cell_->control.rate)
                                          : nlohmann::json(nullptr);
  row["stop_cycles"] = reaction.stop_cycles ? nlohmann::json(*reaction.stop_cycles) : nlohmann::json(nullptr);
  row["travel_mm"] = reaction.travel * 1000.0;
  row["tension_min_n"] = reaction.tension_min;
  row["tension_max_n"] = reaction.tension_max;
  row["slack"] = reaction.slack;
  row["services_down"] = reaction.services_down;
  row["recovered"] = reaction.recovered;
  row["recovery"] = reaction.recovery_note;
  fs::create_directories(rows_dir());
  std::ofstream(rows_dir() / (name + ".json")) << row.dump(2) << "\n";
}

std::string fault_table(const fs::path& directory) {
  std::vector<nlohmann::json> rows;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(directory, error)) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    try {
      rows.push_back(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception&) {
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.value("case", "") < b.value("case", ""); });
  std::ostringstream table;
  table << std::left << std::setw(34) << "case" << std::setw(6) << "cell" << std::right << std::setw(10) << "brake ms"
        << std::setw(11) << "travel mm" << std::setw(10) << "t_min N" << std::setw(10) << "t_max N" << std::setw(7)
        << "slack" << std::setw(11) << "recovered" << "  cause\n";
  for (const auto& row : rows) {
    std::string cause = row.contains("causes") && !row["causes"].empty() ? row["causes"][0].get<std::string>() : "-";
    if (cause.size() > 70) cause = cause.substr(0, 67) + "...";
    const auto number = [&](const char* key, int precision) {
      std::ostringstream text;
      if (row.contains(key) && row[key].is_number()) {
        text << std::fixed << std::setprecision(precision) << row[key].get<double>();
      } else {
        text << "-";
      }
      return text.str();
    };
    table << std::left << std::setw(34) << row.value("case", "?") << std::setw(6) << row.value("cell", "?") << std::right
          << std::setw(10) << number("brake_ms", 0) << std::setw(11) << number("travel_mm", 1) << std::setw(10)
          << number("tension_min_n", 0) << std::setw(10) << number("tension_max_n", 0) << std::setw(7)
          << (row.value("slack", false) ? "yes" : "no") << std::setw(11) << (row.value("recovered", false) ? "yes" : "no")
          << "  " << cause << "\n";
  }
  return table.str();
}

}  // namespace cdpr::integration::faults
