#pragma once
// TopicKind: the topics of the product (docs/design/architecture.md "Topics and QoS") and their DDS names.

#include <array>
#include <cstdint>
#include <string_view>

namespace cdpr::runtime::dds {

enum class TopicKind : std::uint8_t {
  drive_state,
  cable_tension,
  drive_command,
  platform_setpoint,
  motion_request,
  motion_status,
  teleop_command,
  io_command,
  io_state,
  part_event,
  payload_estimate,
  pose_estimate,
  control_status,
  safety_state,
  safety_request,
  service_status,
  sim_truth,
  sim_command,
  calibration_torque,
  audit_record,
  log_line,
};

inline constexpr std::size_t kTopicKindCount = 21;

inline constexpr std::array<TopicKind, kTopicKindCount> kAllTopicKinds{
    TopicKind::drive_state,      TopicKind::cable_tension,  TopicKind::drive_command,
    TopicKind::platform_setpoint, TopicKind::motion_request, TopicKind::motion_status,
    TopicKind::teleop_command,   TopicKind::io_command,     TopicKind::io_state,
    TopicKind::part_event,       TopicKind::payload_estimate, TopicKind::pose_estimate,
    TopicKind::control_status,   TopicKind::safety_state,   TopicKind::safety_request,
    TopicKind::service_status,   TopicKind::sim_truth,      TopicKind::sim_command,
    TopicKind::calibration_torque, TopicKind::audit_record, TopicKind::log_line};

// DDS topic name, equal to the IDL type name ("DriveState", ...).
[[nodiscard]] constexpr std::string_view topic_name(TopicKind kind) noexcept {
  switch (kind) {
    case TopicKind::drive_state: return "DriveState";
    case TopicKind::cable_tension: return "CableTension";
    case TopicKind::drive_command: return "DriveCommand";
    case TopicKind::platform_setpoint: return "PlatformSetpoint";
    case TopicKind::motion_request: return "MotionRequest";
    case TopicKind::motion_status: return "MotionStatus";
    case TopicKind::teleop_command: return "TeleopCommand";
    case TopicKind::io_command: return "IoCommand";
    case TopicKind::io_state: return "IoState";
    case TopicKind::part_event: return "PartEvent";
    case TopicKind::payload_estimate: return "PayloadEstimate";
    case TopicKind::pose_estimate: return "PoseEstimate";
    case TopicKind::control_status: return "ControlStatus";
    case TopicKind::safety_state: return "SafetyState";
    case TopicKind::safety_request: return "SafetyRequest";
    case TopicKind::service_status: return "ServiceStatus";
    case TopicKind::sim_truth: return "SimTruth";
    case TopicKind::sim_command: return "SimCommand";
    case TopicKind::calibration_torque: return "CalibrationTorque";
    case TopicKind::audit_record: return "AuditRecord";
    case TopicKind::log_line: return "LogLine";
  }
  return "";
}

}  // namespace cdpr::runtime::dds
