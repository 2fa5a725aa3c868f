#include "fault_scenario.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
  const auto run = watch(options_.fault_when ? 1000000 : cycles, 300s, [this] {
    return options_.fault_when && topics_->motion_state == cdpr_MOTION_STATE_RUNNING &&
           options_.fault_when(loop_->last_truth());
  });
  ASSERT_TRUE(run.reached) << "the cell stopped before the fault" << (options_.fault_when ? " condition (" : "")
                           << options_.fault_when_text << (options_.fault_when ? ")" : "") << " (cycle "
                           << run.last_cycle << "; motion state " << topics_->motion_state
                           << "; safety causes: " << topics_->current_causes << ")";
  ASSERT_EQ(topics_->safety_state, cdpr_SAFETY_NORMAL) << "safety stop before the fault: " << topics_->current_causes;
  ASSERT_EQ(topics_->motion_state, cdpr_MOTION_STATE_RUNNING) << "the program is not running at the fault time";
}

void FaultScenario::on_cycle(const cdpr_DriveState& state) {
  topics_->poll();
  if (teleop_streaming_ && (teleop_seq_ == 0 || state.cycle >= teleop_sent_cycle_ + 10)) {
    // The HMI's rate: one TeleopCommand every 10 drive cycles (20 ms at 500 Hz).
    cdpr_TeleopCommand command{};
    std::snprintf(command.operator_id, sizeof command.operator_id, "%s", "fault-suite");
    command.seq = ++teleop_seq_;
    command.twist[1] = teleop_vy_;
    command.dead_man = true;
    (void)topics_->teleop.write(command);
    teleop_sent_cycle_ = state.cycle;
  }
  const cdpr_SimTruth& truth = loop_->last_truth();
  TraceSample sample;
  sample.cycle = state.cycle;
  sample.truth_cycle = truth.cycle;
  for (int a = 0; a < 3; ++a) sample.position[static_cast<std::size_t>(a)] = truth.position[a];
  for (int a = 0; a < 6; ++a) sample.twist[static_cast<std::size_t>(a)] = truth.twist[a];
  bool brakes = true;
  for (int i = 0; i < kCableCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sample.tension[k] = truth.tension[i];
    sample.torque[k] = state.torque_measured[i];
    sample.qdot[k] = state.qdot[i];
    brakes = brakes && state.brake_engaged[i];
  }
  sample.sto = state.sto;
  sample.all_brakes = brakes;
  sample.safety_state = topics_->safety_state;
  sample.motion_state = topics_->motion_state;
  trace_.push_back(sample);
}

LoopResult FaultScenario::watch(std::uint64_t cycles, std::chrono::nanoseconds timeout,
                                const std::function<bool()>& until) {
  return loop_->observe(cycles, timeout, [this, &until](const cdpr_DriveState& state) {
    on_cycle(state);
    return until && until();
  });
}

void FaultScenario::write_trace() const {
  std::ofstream out(env_.log_directory() / "trace.csv");
  out << "cycle,truth_cycle,x,y,z,vx,vy,vz,wx,wy,wz";
  for (int i = 1; i <= kCableCount; ++i) out << ",t" << i;
  for (int i = 1; i <= kCableCount; ++i) out << ",tau" << i;
  for (int i = 1; i <= kCableCount; ++i) out << ",qd" << i;
  out << ",sto,brakes,safety,motion\n";
  out << std::setprecision(9);
  for (const TraceSample& s : trace_) {
    out << s.cycle << "," << s.truth_cycle;
    for (const double v : s.position) out << "," << v;
    for (const double v : s.twist) out << "," << v;
    for (const double v : s.tension) out << "," << v;
    for (const double v : s.torque) out << "," << v;
    for (const double v : s.qdot) out << "," << v;
    out << "," << s.sto << "," << s.all_brakes << "," << s.safety_state << "," << s.motion_state << "\n";
  }
}

std::string causes_text(const Reaction& reaction) {
  std::string text;
  for (const std::string& cause : reaction.cause_texts) {
    if (!text.empty()) text += "; ";
    text += cause;
  }
  if (text.empty()) text = "(none)";
  if (!reaction.causes_now.empty()) text += " [now: " + reaction.causes_now + "]";
  return text;
}

int FaultScenario::motion_state() const { return topics_ ? topics_->motion_state : -1; }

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
  fault_trace_index_ = trace_.size();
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

void FaultScenario::start_teleop(double vy, double seconds) {
  (void)request(cdpr_MOTION_REQUEST_ABORT);
  (void)watch(static_cast<std::uint64_t>(cell_->control.rate), 60s);  // abort: soft stop to rest
  ASSERT_NE(topics_->motion_state, cdpr_MOTION_STATE_RUNNING) << "the program did not stop after ABORT";
  // The dead-man is held (the stream runs) before the lease is requested: TELEOP_ON is accepted
  // only with a TeleopCommand younger than 200 ms of drive time with the dead-man held.
  teleop_vy_ = vy;
  teleop_streaming_ = true;
  (void)watch(30, 30s);
  const std::uint64_t on = request(cdpr_MOTION_REQUEST_TELEOP_ON);
  ASSERT_NE(on, 0u);
  ASSERT_TRUE(topics_->last_accepted) << "teleop refused: " << topics_->last_reason;
  (void)watch(static_cast<std::uint64_t>(seconds * cell_->control.rate), 60s);
  ASSERT_EQ(topics_->motion_state, cdpr_MOTION_STATE_TELEOP)
      << "teleop not active after " << seconds << " s (safety causes: " << topics_->current_causes << ")";
  ASSERT_EQ(topics_->safety_state, cdpr_SAFETY_NORMAL) << "safety stop during teleop: " << topics_->current_causes;
}

void FaultScenario::stop_teleop() { teleop_streaming_ = false; }

std::optional<std::uint64_t> FaultScenario::wait_for_sto(double seconds) {
  std::optional<std::uint64_t> sto_cycle;
  const auto cycles = static_cast<std::uint64_t>(seconds * cell_->control.rate);
  (void)loop_->observe(cycles, 600s, [this, &sto_cycle](const cdpr_DriveState& state) {
    on_cycle(state);
    if (state.sto) sto_cycle = state.cycle;
    return sto_cycle.has_value();
  });
  return sto_cycle;
}

Reaction FaultScenario::observe(double seconds, int excluded_cable) {
  Reaction reaction;
  const auto total = static_cast<std::uint64_t>(seconds * cell_->control.rate);
  const std::size_t history_start = loop_->history().size();
  (void)watch(total, 600s);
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
  reaction.causes_now = topics_->current_causes;
  // From the trace: pre-fault tensions (0.5 s), the state at the fault, the end, the peak
  // acceleration (finite difference of the true twist between successive SimTruth samples).
  const double dt = 1.0 / cell_->control.rate;
  const auto pre = static_cast<std::uint64_t>(0.5 * cell_->control.rate);
  double pre_min = 1e300, pre_max = -1e300;
  for (std::size_t i = 0; i < fault_trace_index_ && i < trace_.size(); ++i) {
    const TraceSample& s = trace_[i];
    if (s.cycle + pre < fault_cycle_ || s.cycle >= fault_cycle_) continue;
    for (int c = 0; c < kCableCount; ++c) {
      if (c == excluded_cable) continue;
      pre_min = std::min(pre_min, s.tension[static_cast<std::size_t>(c)]);
      pre_max = std::max(pre_max, s.tension[static_cast<std::size_t>(c)]);
    }
  }
  if (pre_min <= pre_max) {
    reaction.pre_fault_tension_min = pre_min;
    reaction.pre_fault_tension_max = pre_max;
  }
  const auto speed = [](const TraceSample& s) { return Vec3(s.twist[0], s.twist[1], s.twist[2]).norm(); };
  if (fault_trace_index_ > 0 && fault_trace_index_ <= trace_.size()) {
    const TraceSample& at = trace_[fault_trace_index_ - 1];
    reaction.fault_speed = speed(at);
    reaction.fault_twist = at.twist;
  }
  if (!trace_.empty() && fault_trace_index_ < trace_.size()) {
    const TraceSample& end = trace_.back();
    reaction.end_speed = speed(end);
    reaction.rest_distance = (Vec3(end.position[0], end.position[1], end.position[2]) - fault_position_).norm();
    const TraceSample* previous = fault_trace_index_ > 0 ? &trace_[fault_trace_index_ - 1] : nullptr;
    for (std::size_t i = fault_trace_index_; i < trace_.size(); ++i) {
      const TraceSample& s = trace_[i];
      if (previous != nullptr && s.truth_cycle > previous->truth_cycle) {
        const double span = static_cast<double>(s.truth_cycle - previous->truth_cycle) * dt;
        const Vec3 dv(s.twist[0] - previous->twist[0], s.twist[1] - previous->twist[1], s.twist[2] - previous->twist[2]);
        reaction.peak_acceleration = std::max(reaction.peak_acceleration, dv.norm() / span);
      }
      if (previous == nullptr || s.truth_cycle > previous->truth_cycle) previous = &s;
    }
  }
  if (options_.trace || std::getenv("CDPR_FAULT_TRACE") != nullptr) write_trace();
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
    topics_->poll();
    reaction.recovery_note = "start after reset refused: " + topics_->last_reason + " (safety causes now: " +
                             topics_->current_causes + ")";
    if (options_.trace || std::getenv("CDPR_FAULT_TRACE") != nullptr) write_trace();
    return;
  }
  const cdpr_SimTruth before = loop_->last_truth();
  loop_->reset_truth_stats();
  (void)watch(static_cast<std::uint64_t>(3.0 * cell_->control.rate), 300s);
  const Vec3 from(before.position[0], before.position[1], before.position[2]);
  const double moved = loop_->truth_stats().max_excursion(from);
  reaction.recovered = topics_->motion_state == cdpr_MOTION_STATE_RUNNING && moved > 0.002 &&
                       topics_->safety_state == cdpr_SAFETY_NORMAL;
  std::ostringstream note;
  note << "restarted program moved " << std::fixed << std::setprecision(1) << moved * 1000.0 << " mm in 3 s";
  reaction.recovery_note = note.str();
  if (options_.trace || std::getenv("CDPR_FAULT_TRACE") != nullptr) write_trace();  // with the recovery
}

bool FaultScenario::wait_safety(int state, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    topics_->poll();
    if (topics_->have_safety && topics_->safety_state == state) return true;
    (void)watch(5, 2s);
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
  // A restarted cdpr-trajectory may not have matched the request writer yet (volatile topic: the
  // sample is then lost): the same request (same id) is written again every 2 s until answered.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  auto resend = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < deadline) {
    topics_->poll();
    if (topics_->last_request_id == r->request_id) return r->request_id;
    if (std::chrono::steady_clock::now() >= resend) {
      (void)topics_->motion_requests.write(*r);
      resend = std::chrono::steady_clock::now() + 2s;
    }
    (void)watch(2, 1s);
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
  row["pre_fault_tension_n"] = {reaction.pre_fault_tension_min, reaction.pre_fault_tension_max};
  row["fault_speed_m_s"] = reaction.fault_speed;
  row["rest_distance_mm"] = reaction.rest_distance * 1000.0;
  row["peak_acceleration_m_s2"] = reaction.peak_acceleration;
  row["slack"] = reaction.slack;
  row["services_down"] = reaction.services_down;
  row["recovered"] = reaction.recovered;
  row["recovery"] = reaction.recovery_note;
  row["checks_passed"] = !::testing::Test::HasFailure();  // up to this row
  fs::create_directories(rows_dir());
  std::ofstream(rows_dir() / (name + ".json")) << row.dump(2) << "\n";
}

void reset_fault_table(const fs::path& directory) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(directory, error)) {
    if (entry.path().extension() == ".json") fs::remove(entry.path(), error);
  }
}

FaultTable fault_table(const fs::path& directory) {
  std::vector<nlohmann::json> rows;
  FaultTable result;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(directory, error)) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    try {
      rows.push_back(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception& e) {
      ++result.failed;  // a row that does not parse is not a result
      rows.push_back({{"case", entry.path().stem().string() + " (unreadable: " + e.what() + ")"}});
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.value("case", "") < b.value("case", ""); });
  std::ostringstream table;
  table << std::left << std::setw(34) << "case" << std::setw(6) << "cell" << std::right << std::setw(10) << "brake ms"
        << std::setw(11) << "travel mm" << std::setw(10) << "t_min N" << std::setw(10) << "t_max N" << std::setw(7)
        << "slack" << std::setw(11) << "recovered" << std::setw(8) << "checks" << "  cause\n";
  for (const auto& row : rows) {
    const bool passed = row.value("checks_passed", false);
    if (!passed && row.contains("checks_passed")) ++result.failed;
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
          << std::setw(8) << (passed ? "pass" : "FAIL") << "  " << cause << "\n";
  }
  result.rows = rows.size();
  table << result.rows << " rows, " << result.failed << " of cases that failed a check"
        << (result.rows == 0 ? " (no case wrote a row)" : "") << "\n";
  result.text = table.str();
  return result;
}

}  // namespace cdpr::integration::faults
