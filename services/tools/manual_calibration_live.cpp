#include "manual_calibration_live.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <thread>

#include "cdpr/runtime/calibration/manual_calibration_client.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "calibration_json.hpp"
#include "cli_support.hpp"

namespace cdpr::tools {
namespace {

namespace dds = runtime::dds;
namespace cal = cdpr::calibration;
using calibration_json::cat;
using Clock = std::chrono::steady_clock;

constexpr auto kPeriod = std::chrono::milliseconds(20);  // 50 Hz, well within the 200 ms timeout

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

// SIGINT / SIGTERM abort the procedure (the torque is withdrawn) instead of killing the tool.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted.store(false);
    previous_int_ = std::signal(SIGINT, on_interrupt);
    previous_term_ = std::signal(SIGTERM, on_interrupt);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  void (*previous_int_)(int) = SIG_DFL;
  void (*previous_term_)(int) = SIG_DFL;
};

class CellLink {
 public:
  CellLink(const LiveCalibrationOptions& o, const std::string& partition, double rate)
      : participant_(dds::resolve_domain_config(o.domain), "cdpr-calibrate"),
        publisher_(participant_, partition),
        subscriber_(participant_, partition),
        drive_states_(subscriber_, dds::qos_for(dds::TopicKind::drive_state, rate)),
        tensions_(subscriber_, dds::qos_for(dds::TopicKind::cable_tension, rate)),
        statuses_(subscriber_, dds::qos_for(dds::TopicKind::control_status, rate)),
        requests_(publisher_, dds::qos_for(dds::TopicKind::calibration_torque, rate)) {}

  void poll() {
    cdpr_DriveState d{};
    if (drive_states_.take_latest(d).count > 0) {
      drive = d;
      have_drive = true;
    }
    cdpr_CableTension t{};
    if (tensions_.take_latest(t).count > 0) {
      tension = t;
      have_tension = true;
    }
    cdpr_ControlStatus c{};
    if (statuses_.take_latest(c).count > 0) {
      status = c;
      have_status = true;
    }
  }

  void send(const cdpr_CalibrationTorque& request) { (void)requests_.write(request); }

  cdpr_DriveState drive{};
  cdpr_CableTension tension{};
  cdpr_ControlStatus status{};
  bool have_drive = false, have_tension = false, have_status = false;

 private:
  dds::Participant participant_;
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
  dds::Reader<cdpr_DriveState> drive_states_;
  dds::Reader<cdpr_CableTension> tensions_;
  dds::Reader<cdpr_ControlStatus> statuses_;
  dds::Writer<cdpr_CalibrationTorque> requests_;
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

cal::CalibrationRecord run_manual_calibration_live(const CellModel& cell, const LiveCalibrationOptions& o) {
  const std::string partition = o.partition.empty() ? cell.name : o.partition;
  std::optional<runtime::ManualCalibrationClient> client;
  try {
    client.emplace(cell, o.torque, runtime::ManualCalibrationClient::new_session());
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(e.what(), 2);
  }
  CellLink link(o, partition, cell.control.rate);
  InterruptGuard interrupt_guard;

  // A running cell: drive states from the drives, status from cdpr-control.
  const auto connect_start = Clock::now();
  while (!(link.have_drive && link.have_status && (link.have_tension || !cell.force_sensors.present))) {
    if (seconds_since(connect_start) > o.connect_timeout) {
      throw CommandFailure(cat("calibrate manual: no ", link.have_drive ? "" : "DriveState ",
                               link.have_status ? "" : "ControlStatus (cdpr-control) ",
                               link.have_tension || !cell.force_sensors.present ? "" : "CableTension ",
                               "within ", num(o.connect_timeout), " s in partition \"", partition, "\""),
                           3);
    }
    if (g_interrupted.load()) throw CommandFailure("calibrate manual: interrupted", 1);
    std::this_thread::sleep_for(kPeriod);
    link.poll();
  }
  if (link.drive.sto) {
    throw CommandFailure("calibrate manual: the drives are in safe torque off: reset the safety stop first", 1);
  }

  const auto start = Clock::now();
  auto next = start;
  const char* last_instruction = "";
  for (;;) {
    link.poll();
    const double now = seconds_since(start);
    const cdpr_CalibrationTorque& request =
        client->update(now, link.drive, cell.force_sensors.present ? &link.tension : nullptr, link.status,
                       g_interrupted.load());
    link.send(request);
    const auto& out = client->output();
    if (o.print_steps && out.instruction != last_instruction) {
      std::printf("[%5.2f s] %-9s %s\n", now, cal::to_string(out.step), out.instruction);
      std::fflush(stdout);
      last_instruction = out.instruction;
    }
    if (client->finished()) break;
    if (now > o.timeout) break;
    next += kPeriod;
    std::this_thread::sleep_until(next);
  }
  // Hand the motors back to position control (control also does so 200 ms after the last request).
  for (int k = 0; k < 3; ++k) {
    link.send(client->release());
    std::this_thread::sleep_for(kPeriod);
  }
  if (!client->finished()) throw CommandFailure(cat("calibrate manual: the procedure did not finish within ", num(o.timeout), " s"), 1);
  if (!client->failure().empty()) throw CommandFailure("calibrate manual: " + client->failure(), 1);
  const auto record = client->record();
  if (!record) throw CommandFailure("calibrate manual: no record", 1);
  return *record;
}

}  // namespace cdpr::tools
