#include "cdpr/launcher/run_recorder.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <array>
#include <atomic>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <numbers>
#include <span>
#include <thread>
#include <unordered_map>

#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/waitset.hpp"

namespace cdpr::launcher {
namespace dds = runtime::dds;

namespace {

constexpr std::int32_t kRecorderDepth = 512;  // reader history of the periodic topics
constexpr std::size_t kBatch = 64;
// The per-cycle logs keep the newest kLogSeconds of drive time: an interactive run of hours keeps a
// bounded memory, and its report covers the last kLogSeconds (window_cycles says which).
constexpr double kLogSeconds = 180.0;

// Newest ServiceStatus figures of one service.
struct ServiceFigures {
  int pid{0};
  int state{0};                        // cdpr_LifecycleState
  std::uint64_t cycles{0};
  std::uint64_t missed_deadlines{0};
  std::int64_t compute_p50_ns{0};
  std::int64_t compute_p99_ns{0};
  std::int64_t compute_max_ns{0};
  std::uint64_t starts{0};             // distinct pids seen
  double realtime_factor{0.0};         // the simulated drives' pacing (0 from other services)
  std::int64_t longest_stall_ns{0};    // [ns]
  std::uint64_t stalls{0};
};

struct TruthSample {
  std::uint64_t cycle;
  std::array<double, 3> position;      // [m] F_b
  std::array<double, 8> tension;       // [N]
  bool any_slack;
  double payload_mass;                 // [kg]
  std::array<double, 3> payload_com;   // [m] F_p
};

struct ControlSample {
  std::uint64_t cycle;
  std::array<double, 8> e_q;           // [rad] motor side
  std::int64_t compute_ns;
};

struct PayloadSample {
  std::uint64_t cycle;
  double mass;                         // [kg] total
  std::array<double, 3> com;           // [m] F_p
  bool valid;
};

const char* safety_name(int state) {
  switch (state) {
    case cdpr_SAFETY_NORMAL: return "NORMAL";
    case cdpr_SAFETY_STOPPING: return "STOPPING";
    case cdpr_SAFETY_STOPPED: return "STOPPED";
    case cdpr_SAFETY_FAULT: return "FAULT";
    default: return "UNKNOWN";
  }
}

const char* motion_name(int state) {
  switch (state) {
    case cdpr_MOTION_STATE_IDLE: return "IDLE";
    case cdpr_MOTION_STATE_LOADED: return "LOADED";
    case cdpr_MOTION_STATE_RUNNING: return "RUNNING";
    case cdpr_MOTION_STATE_PAUSED: return "PAUSED";
    case cdpr_MOTION_STATE_MOVING: return "MOVING";
    case cdpr_MOTION_STATE_TELEOP: return "TELEOP";
    case cdpr_MOTION_STATE_STOPPING: return "STOPPING";
    case cdpr_MOTION_STATE_ERROR: return "ERROR";
    default: return "UNKNOWN";
  }
}

const char* part_name(int kind) {
  switch (kind) {
    case cdpr_PART_EVENT_PICKED: return "picked";
    case cdpr_PART_EVENT_PLACED: return "placed";
    case cdpr_PART_EVENT_DROPPED: return "dropped";
    default: return "unknown";
  }
}

template <dds::TopicType T>
dds::Qos recorder_qos(double rate_hz) {
  dds::Qos qos = dds::qos_for(dds::TopicTraits<T>::kind, rate_hz);
  qos.keep_last(kRecorderDepth);
  return qos;
}

// p-quantile (0..1) of `values` (copied), nearest rank.
double quantile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(values.size()))) - (p > 0.0 ? 1 : 0);
  const std::size_t index = std::min(values.size() - 1, rank);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index), values.end());
  return values[index];
}

}  // namespace

struct RunRecorder::Impl {
  Impl(runtime::ServiceHost& host_, const CellModel& cell_)
      : host(host_),
        cell(cell_),
        truths(host.subscriber(), recorder_qos<cdpr_SimTruth>(cell.control.rate)),
        setpoints(host.subscriber(), recorder_qos<cdpr_PlatformSetpoint>(cell.control.rate)),
        controls(host.subscriber(), recorder_qos<cdpr_ControlStatus>(cell.control.rate)),
        payloads(host.subscriber(), recorder_qos<cdpr_PayloadEstimate>(cell.control.rate)),
        drives(host.make_reader<cdpr_DriveState>()),
        safety_states(host.make_reader<cdpr_SafetyState>()),
        motion_states(host.make_reader<cdpr_MotionStatus>()),
        part_events(host.make_reader<cdpr_PartEvent>()),
        service_statuses(host.subscriber(), recorder_qos<cdpr_ServiceStatus>(cell.control.rate)),
        motion_requests(host.make_writer<cdpr_MotionRequest>()),
        safety_requests(host.make_writer<cdpr_SafetyRequest>()),
        waitset(host.participant()) {
    waitset.attach(truths, 1);
    waitset.attach(setpoints, 2);
    waitset.attach(controls, 3);
    waitset.attach(payloads, 4);
    waitset.attach(drives, 5);
    waitset.attach(safety_states, 6);
    waitset.attach(motion_states, 7);
    waitset.attach(part_events, 8);
    waitset.attach(service_statuses, 10);
    waitset.attach(stop_guard, 9);
    thread = std::thread([this] { loop(); });
  }

  void loop() {
    std::array<dds::WaitSet::Token, 16> fired{};
    std::array<cdpr_SimTruth, kBatch> truth_batch{};
    std::array<cdpr_PlatformSetpoint, kBatch> setpoint_batch{};
    std::array<cdpr_ControlStatus, kBatch> control_batch{};
    std::array<cdpr_PayloadEstimate, kBatch> payload_batch{};
    cdpr_DriveState drive{};
    dds::OwnedSample<cdpr_SafetyState> safety_sample;
    dds::OwnedSample<cdpr_MotionStatus> motion_sample;
    std::array<dds::OwnedSample<cdpr_PartEvent>, 8> part_batch;
    std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> status_batch;
    const auto log_cycles = static_cast<std::uint64_t>(kLogSeconds * cell.control.rate);
    while (!stopping.load()) {
      (void)waitset.wait(std::chrono::milliseconds(50), fired);
      std::lock_guard lock(mutex);
      for (;;) {
        const auto taken = truths.take_all(truth_batch);
        for (std::size_t i = 0; i < taken.count; ++i) {
          const cdpr_SimTruth& t = truth_batch[i];
          TruthSample s{t.cycle, {t.position[0], t.position[1], t.position[2]}, {}, false, t.payload_mass,
                        {t.payload_center_of_mass[0], t.payload_center_of_mass[1], t.payload_center_of_mass[2]}};
          for (int c = 0; c < 8; ++c) {
            s.tension[c] = t.tension[c];
            s.any_slack = s.any_slack || t.slack[c];
          }
          truth_log.push_back(s);
        }
        if (taken.count < kBatch) break;
      }
      for (;;) {
        const auto taken = setpoints.take_all(setpoint_batch);
        for (std::size_t i = 0; i < taken.count; ++i) {
          const cdpr_PlatformSetpoint& p = setpoint_batch[i];
          setpoint_log[p.cycle] = {p.position[0], p.position[1], p.position[2]};
        }
        if (taken.count < kBatch) break;
      }
      for (;;) {
        const auto taken = controls.take_all(control_batch);
        for (std::size_t i = 0; i < taken.count; ++i) {
          const cdpr_ControlStatus& c = control_batch[i];
          ControlSample s{c.cycle, {}, c.compute_time_ns};
          for (int m = 0; m < 8; ++m) s.e_q[m] = c.e_q[m];
          control_log.push_back(s);
        }
        if (taken.count < kBatch) break;
      }
      for (;;) {
        const auto taken = payloads.take_all(payload_batch);
        for (std::size_t i = 0; i < taken.count; ++i) {
          const cdpr_PayloadEstimate& p = payload_batch[i];
          payload_log.push_back({p.cycle, p.mass, {p.center_of_mass[0], p.center_of_mass[1], p.center_of_mass[2]}, p.valid});
        }
        if (taken.count < kBatch) break;
      }
      if (drives.take_latest(drive).count > 0) {
        last_cycle = drive.cycle;
        drive_seen = true;
      }
      if (safety_states.take_latest(safety_sample).count > 0) on_safety(*safety_sample);
      if (motion_states.take_latest(motion_sample).count > 0) on_motion(*motion_sample);
      const auto parts = part_events.take_all(std::span(part_batch));
      for (std::size_t i = 0; i < parts.count; ++i) {
        const cdpr_PartEvent& e = *part_batch[i];
        events.push_back({e.cycle, "part",
                          std::string(part_name(e.kind)) + " " + std::string(dds::view(e.plate_id)) + " (" +
                              std::string(dds::view(e.category)) + "), " + std::to_string(e.mass) + " kg, line " +
                              std::to_string(e.program_line)});
      }
      const auto statuses = service_statuses.take_all(std::span(status_batch));
      for (std::size_t i = 0; i < statuses.count; ++i) {
        const cdpr_ServiceStatus& st = *status_batch[i];
        ServiceFigures& f = services[std::string(dds::view(st.name))];
        if (st.pid != f.pid) ++f.starts;
        f.pid = st.pid;
        f.state = static_cast<int>(st.state);
        f.cycles = st.cycles;
        f.missed_deadlines = st.missed_deadlines;
        f.compute_p50_ns = st.compute_p50_ns;
        f.compute_p99_ns = st.compute_p99_ns;
        f.compute_max_ns = st.compute_max_ns;
        f.realtime_factor = st.realtime_factor;
        f.longest_stall_ns = st.longest_stall_ns;
        f.stalls = st.stalls;
      }
      // Bounded logs: drop what is older than kLogSeconds of drive time.
      if (last_cycle > log_cycles) {
        const std::uint64_t cutoff = last_cycle - log_cycles;
        while (!truth_log.empty() && truth_log.front().cycle < cutoff) truth_log.pop_front();
        while (!control_log.empty() && control_log.front().cycle < cutoff) control_log.pop_front();
        while (!payload_log.empty() && payload_log.front().cycle < cutoff) payload_log.pop_front();
        setpoint_log.erase(setpoint_log.begin(), setpoint_log.lower_bound(cutoff));
        trimmed_before = std::max(trimmed_before, cutoff);
      }
    }
  }

  void on_safety(const cdpr_SafetyState& s) {
    SafetyView next;
    next.seen = true;
    next.state = static_cast<int>(s.state);
    next.reset_allowed = s.reset_allowed;
    for (std::uint32_t i = 0; i < s.causes._length; ++i) next.cause_texts.emplace_back(dds::view(s.causes._buffer[i].text));
    if (!safety_view.seen || next.state != safety_view.state || next.cause_texts != safety_view.cause_texts) {
      std::string text = safety_name(next.state);
      for (const std::string& cause : next.cause_texts) text += "; " + cause;
      events.push_back({s.cycle, "safety", text});
      spdlog::info("safety: {}", text);
    }
    safety_view = std::move(next);
  }

  void on_motion(const cdpr_MotionStatus& s) {
    MotionView next;
    next.seen = true;
    next.state = static_cast<int>(s.state);
    next.program_name = dds::view(s.program_name);
    next.line = s.line;
    next.progress = s.progress;
    next.error_text = dds::view(s.error_text);
    next.error_line = s.error_line;
    next.error_column = s.error_column;
    next.last_request_id = s.last_request_id;
    next.last_request_accepted = s.last_request_accepted;
    next.last_request_reason = dds::view(s.last_request_reason);
    if (!motion_view.seen || next.state != motion_view.state) {
      std::string text = std::string(motion_name(next.state)) + (next.program_name.empty() ? "" : " " + next.program_name);
      if (!next.error_text.empty()) text += ": " + next.error_text;
      events.push_back({s.cycle, "motion", text});
    }
    motion_view = std::move(next);
  }

  std::uint64_t write_motion(cdpr_MotionRequestKind kind, const std::string& name, const std::string& text) {
    dds::OwnedSample<cdpr_MotionRequest> request;
    request->request_id = ++request_counter;
    request->kind = kind;
    dds::assign_string(request->program_name, name);
    dds::assign_string(request->program_text, text);
    dds::assign_string(request->operator_id, "deploy/run");
    request->speed_fraction = 1.0;
    if (motion_requests.write(*request) != dds::WriteResult::ok) return 0;
    return request->request_id;
  }

  runtime::ServiceHost& host;
  const CellModel& cell;
  dds::Reader<cdpr_SimTruth> truths;
  dds::Reader<cdpr_PlatformSetpoint> setpoints;
  dds::Reader<cdpr_ControlStatus> controls;
  dds::Reader<cdpr_PayloadEstimate> payloads;
  dds::Reader<cdpr_DriveState> drives;
  dds::Reader<cdpr_SafetyState> safety_states;
  dds::Reader<cdpr_MotionStatus> motion_states;
  dds::Reader<cdpr_PartEvent> part_events;
  dds::Reader<cdpr_ServiceStatus> service_statuses;
  dds::Writer<cdpr_MotionRequest> motion_requests;
  dds::Writer<cdpr_SafetyRequest> safety_requests;
  dds::GuardCondition stop_guard{host.participant()};
  dds::WaitSet waitset;

  mutable std::mutex mutex;  // guards everything below
  std::deque<TruthSample> truth_log;
  std::map<std::uint64_t, std::array<double, 3>> setpoint_log;
  std::deque<ControlSample> control_log;
  std::deque<PayloadSample> payload_log;
  std::uint64_t trimmed_before{0};  // the logs hold no cycle before this one
  std::map<std::string, ServiceFigures> services;
  std::vector<RecordedEvent> events;
  SafetyView safety_view;
  MotionView motion_view;
  std::uint64_t last_cycle{0};
  bool drive_seen{false};
  std::uint64_t window_start{0};
  std::optional<std::uint64_t> window_end;  // mark_window_end(); none: the last recorded cycle

  std::atomic<std::uint64_t> request_counter{static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count())};
  std::atomic<bool> stopping{false};
  std::thread thread;
};

RunRecorder::RunRecorder(runtime::ServiceHost& host, const CellModel& cell) : impl_(std::make_unique<Impl>(host, cell)) {}

RunRecorder::~RunRecorder() { stop(); }

void RunRecorder::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->stopping.store(true);
  impl_->stop_guard.trigger();
  impl_->thread.join();
}

MotionView RunRecorder::motion() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->motion_view;
}

SafetyView RunRecorder::safety() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->safety_view;
}

std::uint64_t RunRecorder::last_cycle() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_cycle;
}

bool RunRecorder::drive_seen() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->drive_seen;
}

std::uint64_t RunRecorder::load_program(const std::string& name, const std::string& text) {
  return impl_->write_motion(cdpr_MOTION_REQUEST_LOAD_PROGRAM, name, text);
}

std::uint64_t RunRecorder::start_program() { return impl_->write_motion(cdpr_MOTION_REQUEST_START, "", ""); }

std::uint64_t RunRecorder::abort_motion() { return impl_->write_motion(cdpr_MOTION_REQUEST_ABORT, "", ""); }

std::uint64_t RunRecorder::reset_safety(const std::string& operator_id) {
  dds::OwnedSample<cdpr_SafetyRequest> request;
  request->request_id = ++impl_->request_counter;
  request->kind = cdpr_SAFETY_REQUEST_RESET;
  request->category = cdpr_STOP_CATEGORY_NONE;
  dds::assign_string(request->operator_id, operator_id);
  dds::assign_string(request->reason, "deploy/run start");
  if (impl_->safety_requests.write(*request) != dds::WriteResult::ok) return 0;
  return request->request_id;
}

void RunRecorder::note_event(const std::string& kind, const std::string& text) {
  std::lock_guard lock(impl_->mutex);
  impl_->events.push_back({impl_->last_cycle, kind, text});
}

void RunRecorder::mark_window_start() {
  std::lock_guard lock(impl_->mutex);
  impl_->window_start = impl_->last_cycle;
  impl_->window_end.reset();
}

void RunRecorder::mark_window_end() {
  std::lock_guard lock(impl_->mutex);
  impl_->window_end = impl_->last_cycle;
}

nlohmann::json RunRecorder::make_report(bool completed, double wall_seconds) const {
  std::lock_guard lock(impl_->mutex);
  const Impl& d = *impl_;
  const double rate = d.cell.control.rate;
  constexpr double kDeg = 180.0 / std::numbers::pi;

  // The window: [window_start, window_end or the last truth cycle]; the error statistics use its
  // second half. Statistics over what the bounded logs still hold; drive time over the whole run.
  const std::uint64_t stats_start = std::max(d.window_start, d.trimmed_before);
  std::uint64_t end_cycle = stats_start;
  for (const TruthSample& s : d.truth_log) end_cycle = std::max(end_cycle, s.cycle);
  if (d.window_end) end_cycle = std::clamp(*d.window_end, stats_start, end_cycle);
  const auto in_window = [&](std::uint64_t cycle) { return cycle >= stats_start && cycle <= end_cycle; };
  const std::uint64_t half = stats_start + (end_cycle - stats_start) / 2;

  nlohmann::json report;
  report["cell"] = d.cell.name;
  report["window_cycles"] = {stats_start, end_cycle};
  const double drive_seconds = static_cast<double>(end_cycle - d.window_start) / rate;
  report["drive_time_s"] = drive_seconds;
  report["wall_time_s"] = wall_seconds;
  report["realtime_factor"] = wall_seconds > 0.0 ? drive_seconds / wall_seconds : 0.0;
  report["completed"] = completed;

  // Joint errors [deg], motor side, second half.
  std::array<double, 8> sum_sq{}, max_abs{};
  std::size_t joint_count = 0;
  std::vector<double> compute_us;
  for (const ControlSample& s : d.control_log) {
    if (!in_window(s.cycle)) continue;
    compute_us.push_back(static_cast<double>(s.compute_ns) * 1e-3);
    if (s.cycle < half) continue;
    ++joint_count;
    for (int m = 0; m < 8; ++m) {
      const double e = s.e_q[m] * kDeg;
      sum_sq[m] += e * e;
      max_abs[m] = std::max(max_abs[m], std::abs(e));
    }
  }
  nlohmann::json joint_rms = nlohmann::json::array(), joint_max = nlohmann::json::array();
  for (int m = 0; m < 8; ++m) {
    joint_rms.push_back(joint_count > 0 ? std::sqrt(sum_sq[m] / static_cast<double>(joint_count)) : 0.0);
    joint_max.push_back(max_abs[m]);
  }
  report["joint_error_deg"] = {{"rms", joint_rms}, {"max", joint_max}, {"samples", joint_count}};

  // Cartesian error (truth - setpoint, same cycle) [m], second half; tensions over the window.
  std::array<double, 3> c_sum{}, c_sq{}, c_max{};
  std::size_t c_count = 0;
  std::array<double, 8> t_min, t_max;
  t_min.fill(std::numeric_limits<double>::infinity());
  t_max.fill(-std::numeric_limits<double>::infinity());
  bool any_slack = false;
  double truth_mass_sum = 0.0;
  std::size_t truth_mass_count = 0;
  for (const TruthSample& s : d.truth_log) {
    if (!in_window(s.cycle)) continue;
    for (int c = 0; c < 8; ++c) {
      t_min[c] = std::min(t_min[c], s.tension[c]);
      t_max[c] = std::max(t_max[c], s.tension[c]);
    }
    any_slack = any_slack || s.any_slack;
    if (s.cycle < half) continue;
    truth_mass_sum += d.cell.platform.mass + s.payload_mass;
    ++truth_mass_count;
    const auto setpoint = d.setpoint_log.find(s.cycle);
    if (setpoint == d.setpoint_log.end()) continue;
    ++c_count;
    for (int a = 0; a < 3; ++a) {
      const double e = s.position[a] - setpoint->second[a];
      c_sum[a] += e;
      c_sq[a] += e * e;
      c_max[a] = std::max(c_max[a], std::abs(e));
    }
  }
  nlohmann::json c_mean = nlohmann::json::array(), c_rms = nlohmann::json::array(), c_maxj = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) {
    const double n = static_cast<double>(std::max<std::size_t>(c_count, 1));
    c_mean.push_back(c_count > 0 ? c_sum[a] / n : 0.0);
    c_rms.push_back(c_count > 0 ? std::sqrt(c_sq[a] / n) : 0.0);
    c_maxj.push_back(c_max[a]);
  }
  report["cartesian_error_m"] = {{"mean", c_mean}, {"rms", c_rms}, {"max", c_maxj}, {"samples", c_count}};
  nlohmann::json tmin = nlohmann::json::array(), tmax = nlohmann::json::array();
  for (int c = 0; c < 8; ++c) {
    tmin.push_back(std::isfinite(t_min[c]) ? t_min[c] : 0.0);
    tmax.push_back(std::isfinite(t_max[c]) ? t_max[c] : 0.0);
  }
  report["tension_n"] = {{"min", tmin}, {"max", tmax}, {"any_slack", any_slack},
                         {"planning_min", d.cell.tension.min}, {"planning_max", d.cell.tension.max}};

  // Payload estimate (total moving mass) over the second half, valid samples only.
  double m_sum = 0.0, m_sq = 0.0;
  std::array<double, 3> com_sum{};
  std::size_t m_count = 0;
  for (const PayloadSample& s : d.payload_log) {
    if (s.cycle < half || s.cycle > end_cycle || !s.valid) continue;
    ++m_count;
    m_sum += s.mass;
    m_sq += s.mass * s.mass;
    for (int a = 0; a < 3; ++a) com_sum[a] += s.com[a];
  }
  nlohmann::json payload;
  payload["truth_kg"] = truth_mass_count > 0 ? truth_mass_sum / static_cast<double>(truth_mass_count) : d.cell.platform.mass;
  payload["samples"] = m_count;
  if (m_count > 0) {
    const double n = static_cast<double>(m_count);
    const double mean = m_sum / n;
    payload["mean_kg"] = mean;
    payload["std_kg"] = std::sqrt(std::max(0.0, m_sq / n - mean * mean));
    payload["center_of_mass_mean"] = {com_sum[0] / n, com_sum[1] / n, com_sum[2] / n};
  } else {
    payload["mean_kg"] = nullptr;
    payload["std_kg"] = nullptr;
    payload["center_of_mass_mean"] = nullptr;
  }
  report["payload"] = payload;

  nlohmann::json safety_events = nlohmann::json::array(), all_events = nlohmann::json::array();
  for (const RecordedEvent& e : d.events) {
    const nlohmann::json entry{{"cycle", e.cycle}, {"time_s", static_cast<double>(e.cycle) / rate}, {"kind", e.kind}, {"text", e.text}};
    all_events.push_back(entry);
    if (e.kind == "safety") safety_events.push_back(entry);
  }
  report["safety_events"] = safety_events;
  report["events"] = all_events;
  report["compute_time_us"] = {{"p50", quantile(compute_us, 0.5)},
                               {"p99", quantile(compute_us, 0.99)},
                               {"max", compute_us.empty() ? 0.0 : *std::max_element(compute_us.begin(), compute_us.end())},
                               {"samples", compute_us.size()}};
  // Every service's own figures from its newest ServiceStatus (compute time per cycle, missed
  // deadlines = cycles whose compute time exceeded the period, starts = processes seen).
  nlohmann::json services = nlohmann::json::object();
  for (const auto& [name, f] : d.services) {
    services[name] = {{"pid", f.pid},
                      {"state", f.state},
                      {"cycles", f.cycles},
                      {"missed_deadlines", f.missed_deadlines},
                      {"compute_p50_us", static_cast<double>(f.compute_p50_ns) * 1e-3},
                      {"compute_p99_us", static_cast<double>(f.compute_p99_ns) * 1e-3},
                      {"compute_max_us", static_cast<double>(f.compute_max_ns) * 1e-3},
                      {"starts", f.starts}};
  }
  report["services"] = services;
  // Pacing of the drive clock (cdpr-sim paced mode): how often and how long the cell waited out a
  // stall of the machine or of a service.
  if (const auto sim = d.services.find("sim"); sim != d.services.end()) {
    report["pacing"] = {{"recent_realtime_factor", sim->second.realtime_factor},
                        {"longest_stall_ms", static_cast<double>(sim->second.longest_stall_ns) * 1e-6},
                        {"stalls", sim->second.stalls}};
  }
  return report;
}

}  // namespace cdpr::launcher
