#include "cdpr/runtime/dds/qos_profiles.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdpr::runtime::dds {

std::chrono::nanoseconds cycles_to_duration(std::int64_t cycles, double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    throw std::invalid_argument("cycle rate = " + std::to_string(rate_hz) + " Hz: expected a finite rate > 0");
  }
  return std::chrono::nanoseconds(std::llround(static_cast<double>(cycles) * 1e9 / rate_hz));
}

QosProfile profile_for(TopicKind kind, double rate_hz) {
  const auto cycles = [rate_hz](std::int64_t n) { return cycles_to_duration(n, rate_hz); };
  (void)cycles(1);  // validates the rate for every kind

  QosProfile periodic;  // reliable, volatile, keep-last 1, no deadline
  QosProfile request;
  request.history = History{HistoryKind::keep_last, kRequestQueueDepth};
  QosProfile state;
  state.durability = Durability::transient_local;

  switch (kind) {
    case TopicKind::drive_state:
    case TopicKind::cable_tension:
    case TopicKind::drive_command:
      periodic.deadline = cycles(kDriveDeadlineCycles);
      return periodic;
    case TopicKind::platform_setpoint:
      periodic.deadline = cycles(kSetpointDeadlineCycles);
      return periodic;
    case TopicKind::payload_estimate:
      periodic.deadline = cycles(kPayloadDeadlineCycles);
      return periodic;
    case TopicKind::teleop_command:
      periodic.deadline = kTeleopDeadline;
      return periodic;
    case TopicKind::calibration_torque:
      periodic.deadline = kCalibrationTorqueDeadline;
      return periodic;
    case TopicKind::pose_estimate:
    case TopicKind::control_status:
    case TopicKind::sim_truth:
      return periodic;
    case TopicKind::motion_request:
    case TopicKind::io_command:
    case TopicKind::safety_request:
    case TopicKind::sim_command:
      return request;
    case TopicKind::motion_status:
    case TopicKind::io_state:
    case TopicKind::part_event:
      return state;
    case TopicKind::audit_record:
      request.history = History{HistoryKind::keep_last, kAuditQueueDepth};
      return request;
    case TopicKind::safety_state:
      state.deadline = kSafetyStateDeadline;
      return state;
    case TopicKind::service_status:
      state.deadline = kServiceStatusDeadline;
      state.liveliness = Liveliness{LivelinessKind::automatic, kServiceStatusLease};
      return state;
    case TopicKind::log_line: {
      QosProfile log;
      log.history = History{HistoryKind::keep_last, kLogQueueDepth};
      return log;
    }
  }
  throw std::invalid_argument("profile_for: unknown topic kind " + std::to_string(static_cast<int>(kind)));
}

Qos to_qos(const QosProfile& profile) {
  Qos qos;
  if (profile.reliability == Reliability::reliable) {
    qos.reliable();
  } else {
    qos.best_effort();
  }
  if (profile.durability == Durability::transient_local) {
    qos.transient_local();
  } else {
    qos.volatile_durability();
  }
  if (profile.history.kind == HistoryKind::keep_last) {
    qos.keep_last(profile.history.depth);
  } else {
    qos.keep_all();
  }
  qos.deadline(profile.deadline);
  qos.liveliness(profile.liveliness.kind, profile.liveliness.lease);
  qos.lifespan(profile.lifespan);
  return qos;
}

Qos qos_for(TopicKind kind, double rate_hz) { return to_qos(profile_for(kind, rate_hz)); }

}  // namespace cdpr::runtime::dds
