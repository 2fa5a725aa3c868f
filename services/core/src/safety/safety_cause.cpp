#include "cdpr/safety/safety_cause.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace cdpr {

void OperatorName::assign(std::string_view name) {
  text.fill('\0');
  const std::size_t n = std::min(name.size(), text.size() - 1);
  std::copy_n(name.data(), n, text.data());
}

std::string_view OperatorName::view() const {
  const auto end = std::find(text.begin(), text.end(), '\0');
  return {text.data(), static_cast<std::size_t>(end - text.begin())};
}

const char* to_string(SafetyStateKind state) {
  switch (state) {
    case SafetyStateKind::kNormal: return "NORMAL";
    case SafetyStateKind::kStopping: return "STOPPING";
    case SafetyStateKind::kStopped: return "STOPPED";
    case SafetyStateKind::kFault: return "FAULT";
  }
  return "?";
}

const char* to_string(SafetyStopCategory category) {
  switch (category) {
    case SafetyStopCategory::kNone: return "NONE";
    case SafetyStopCategory::kSto: return "STO";
    case SafetyStopCategory::kSs1: return "SS1";
  }
  return "?";
}

const char* to_string(DriveAction action) {
  switch (action) {
    case DriveAction::kRun: return "run";
    case DriveAction::kSs1Decelerate: return "ss1-decelerate";
    case DriveAction::kStoBrake: return "sto-brake";
  }
  return "?";
}

const char* to_string(SafetyCauseCode code) {
  switch (code) {
    case SafetyCauseCode::kEmergencyStop: return "EMERGENCY_STOP";
    case SafetyCauseCode::kServiceLost: return "SERVICE_LOST";
    case SafetyCauseCode::kDeadlineMissed: return "DEADLINE_MISSED";
    case SafetyCauseCode::kTensionLow: return "TENSION_LOW";
    case SafetyCauseCode::kTensionHigh: return "TENSION_HIGH";
    case SafetyCauseCode::kSpeed: return "SPEED";
    case SafetyCauseCode::kWorkspace: return "WORKSPACE";
    case SafetyCauseCode::kPayload: return "PAYLOAD";
    case SafetyCauseCode::kCableFailure: return "CABLE_FAILURE";
    case SafetyCauseCode::kTdaInfeasible: return "TDA_INFEASIBLE";
    case SafetyCauseCode::kDriveFault: return "DRIVE_FAULT";
    case SafetyCauseCode::kSensorFault: return "SENSOR_FAULT";
    case SafetyCauseCode::kPoseEstimate: return "POSE_ESTIMATE";
    case SafetyCauseCode::kOther: return "OTHER";
  }
  return "?";
}

const char* to_string(SafetyTopic topic) {
  switch (topic) {
    case SafetyTopic::kDriveState: return "DriveState";
    case SafetyTopic::kDriveCommand: return "DriveCommand";
    case SafetyTopic::kPlatformSetpoint: return "PlatformSetpoint";
    case SafetyTopic::kCableTension: return "CableTension";
    case SafetyTopic::kPayloadEstimate: return "PayloadEstimate";
    case SafetyTopic::kTeleopCommand: return "TeleopCommand";
    case SafetyTopic::kPoseEstimate: return "PoseEstimate";
    case SafetyTopic::kControlStatus: return "ControlStatus";
  }
  return "?";
}

const char* to_string(SafetyService service) {
  switch (service) {
    case SafetyService::kDrives: return "drives";
    case SafetyService::kControl: return "control";
    case SafetyService::kTrajectory: return "trajectory";
    case SafetyService::kEstimation: return "estimation";
    case SafetyService::kGateway: return "gateway";
  }
  return "?";
}

const char* cell_cause_code(SafetyCauseCode code) {
  switch (code) {
    case SafetyCauseCode::kEmergencyStop: return "emergency_stop";
    case SafetyCauseCode::kServiceLost: return "service_lost";
    case SafetyCauseCode::kDeadlineMissed: return "deadline_missed";
    case SafetyCauseCode::kTensionLow: return "slack_cable";
    case SafetyCauseCode::kTensionHigh: return "over_tension";
    case SafetyCauseCode::kSpeed: return "speed_limit";
    case SafetyCauseCode::kWorkspace: return "workspace_limit";
    case SafetyCauseCode::kPayload: return "payload_limit";
    case SafetyCauseCode::kCableFailure: return "cable_failure";
    case SafetyCauseCode::kTdaInfeasible: return "tda_infeasible";
    case SafetyCauseCode::kDriveFault: return "drive_fault";
    case SafetyCauseCode::kSensorFault: return "sensor_fault";
    case SafetyCauseCode::kPoseEstimate: return "pose_estimate";
    case SafetyCauseCode::kOther: return "internal";
  }
  return "?";
}

const char* cell_topic_code(SafetyTopic topic) {
  switch (topic) {
    case SafetyTopic::kDriveState: return "drive_state";
    case SafetyTopic::kDriveCommand: return "drive_command";
    case SafetyTopic::kPlatformSetpoint: return "platform_setpoint";
    case SafetyTopic::kCableTension: return "cable_tension";
    case SafetyTopic::kPayloadEstimate: return "payload_estimate";
    case SafetyTopic::kTeleopCommand: return "teleop_command";
    case SafetyTopic::kPoseEstimate: return "pose_estimate";
    case SafetyTopic::kControlStatus: return "control_status";
  }
  return "?";
}

const char* cell_service_code(SafetyService service) { return to_string(service); }

namespace {

// Who writes a topic, as the operator knows it.
const char* writer_of(SafetyTopic topic) {
  switch (topic) {
    case SafetyTopic::kDriveState: return "The drives";
    case SafetyTopic::kDriveCommand: return "The control service";
    case SafetyTopic::kPlatformSetpoint: return "The trajectory service";
    case SafetyTopic::kCableTension: return "The force sensors";
    case SafetyTopic::kPayloadEstimate: return "The estimation service";
    case SafetyTopic::kTeleopCommand: return "The teleoperation joystick";
    case SafetyTopic::kPoseEstimate: return "The estimation service";
    case SafetyTopic::kControlStatus: return "The control service";
  }
  return "A service";
}

const char* service_phrase(SafetyService service) {
  switch (service) {
    case SafetyService::kDrives: return "The drive bridge";
    case SafetyService::kControl: return "The control service";
    case SafetyService::kTrajectory: return "The trajectory service";
    case SafetyService::kEstimation: return "The estimation service";
    case SafetyService::kGateway: return "The operator gateway (HMI)";
  }
  return "A service";
}

const char* source_phrase(MotionSource source) {
  return source == MotionSource::kSetpoint ? "setpoint" : "measured";
}

const char* field_phrase(InputField field) {
  switch (field) {
    case InputField::kMotorSpeed: return "motor speed";
    case InputField::kTension: return "tension";
    case InputField::kPoseEstimate: return "pose estimate";
    case InputField::kSetpoint: return "setpoint";
    case InputField::kPayload: return "payload estimate";
  }
  return "input";
}

// Appends the names of DRIVE_FAULT_* bits (idl/dds/drive.idl).
int fault_names(std::uint32_t bits, char* out, std::size_t size) {
  static constexpr const char* kNames[] = {"overcurrent",        "overspeed",
                                           "encoder",            "command watchdog",
                                           "safety watchdog",    "overtemperature",
                                           "motor/power stage",  "brake feedback"};
  int written = 0;
  bool first = true;
  for (std::uint32_t b = 0; b < 8; ++b) {
    if ((bits & (1u << b)) != 0u && static_cast<std::size_t>(written) < size) {
      written += std::snprintf(out + written, size - static_cast<std::size_t>(written), "%s%s",
                               first ? "" : ", ", kNames[b]);
      first = false;
    }
  }
  if (first && size > 0) {
    written = std::snprintf(out, size, "unknown fault");
  }
  return written;
}

}  // namespace

std::size_t describe(const SafetyCause& c, std::span<char> buffer) {
  if (buffer.empty()) {
    return 0;
  }
  char* out = buffer.data();
  const std::size_t size = buffer.size();
  const int cable = c.cable + 1;
  constexpr double kDeg = 180.0 / std::numbers::pi;
  static constexpr char kAxis[] = {'x', 'y', 'z'};
  int n = 0;
  switch (c.code) {
    case SafetyCauseCode::kEmergencyStop: {
      const std::string_view who = c.operator_name.view();
      n = std::snprintf(out, size, "Operator e-stop pressed by %.*s",
                        who.empty() ? 7 : static_cast<int>(who.size()),
                        who.empty() ? "unknown" : who.data());
      break;
    }
    case SafetyCauseCode::kServiceLost:
      n = std::snprintf(out, size, "%s %s", service_phrase(c.service),
                        c.value > 0.5 ? "reports a fault" : "stopped responding (liveliness lost)");
      break;
    case SafetyCauseCode::kDeadlineMissed:
      if (c.value < 0.0) {
        n = std::snprintf(out, size, "%s stopped responding (%s missed its %.0f ms deadline)",
                          writer_of(c.topic), to_string(c.topic), c.limit * 1e3);
      } else {
        n = std::snprintf(out, size, "%s stopped responding (no %s for %.0f ms)", writer_of(c.topic),
                          to_string(c.topic), c.value * 1e3);
      }
      break;
    case SafetyCauseCode::kTensionLow:
      n = std::snprintf(out, size, "Cable %d tension %.0f N is below the slack limit %.0f N", cable,
                        c.value, c.limit);
      break;
    case SafetyCauseCode::kTensionHigh:
      n = std::snprintf(out, size, "Cable %d tension %.0f N is above the trip limit %.0f N", cable,
                        c.value, c.limit);
      break;
    case SafetyCauseCode::kCableFailure:
      n = std::snprintf(out, size,
                        "Cable %d lost its tension suddenly (%.0f N to %.0f N within %.0f ms): "
                        "possible cable failure",
                        cable, c.reference, c.value, c.limit * 1e3);
      break;
    case SafetyCauseCode::kSensorFault:
      n = std::snprintf(out, size, "Force sensor of cable %d reports a fault", cable);
      break;
    case SafetyCauseCode::kDriveFault: {
      char names[128];
      fault_names(c.bits, names, sizeof(names));
      n = std::snprintf(out, size, "Drive %d reports a fault: %s", cable, names);
      break;
    }
    case SafetyCauseCode::kSpeed:
      if (c.axis == 0) {
        n = std::snprintf(out, size,
                          "Platform speed %.2f m/s (%s) is above the safely limited speed %.2f m/s",
                          c.value, source_phrase(c.source), c.limit);
      } else {
        n = std::snprintf(out, size,
                          "Platform rotation speed %.0f deg/s (%s) is above the limit %.0f deg/s",
                          c.value * kDeg, source_phrase(c.source), c.limit * kDeg);
      }
      break;
    case SafetyCauseCode::kWorkspace: {
      const int axis = std::clamp(c.axis, 0, 2);
      const bool above = c.value > c.limit;
      n = std::snprintf(out, size,
                        "Platform %c = %.3f m (%s) is outside the workspace: %s the %s %.3f m",
                        kAxis[axis], c.value, source_phrase(c.source), above ? "above" : "below",
                        above ? "maximum" : "minimum", c.limit);
      break;
    }
    case SafetyCauseCode::kPayload:
      if (c.payload_check == PayloadCheck::kPayloadLimit) {
        n = std::snprintf(out, size, "Payload %.0f kg is above the payload limit %.0f kg", c.value,
                          c.limit);
      } else {
        n = std::snprintf(out, size,
                          "Carried load %.0f kg is above the holding capacity %.0f kg of the %u "
                          "energized magnet%s",
                          c.value, c.limit, c.bits, c.bits == 1 ? "" : "s");
      }
      break;
    case SafetyCauseCode::kTdaInfeasible:
      n = std::snprintf(out, size,
                        "The cables cannot hold the platform within their tension limits (tension "
                        "distribution infeasible)");
      break;
    case SafetyCauseCode::kPoseEstimate:
      n = std::snprintf(out, size,
                        "The platform pose estimate has been invalid for %.0f ms (limit %.0f ms)",
                        c.value * 1e3, c.limit * 1e3);
      break;
    case SafetyCauseCode::kOther:
      switch (c.other) {
        case OtherReason::kStartup:
          n = std::snprintf(out, size, "Safety supervision started: a reset is required before motion");
          break;
        case OtherReason::kStopTimeout:
          n = std::snprintf(out, size,
                            "The controlled stop did not reach rest within %.0f ms: torque off and "
                            "brakes applied",
                            c.limit * 1e3);
          break;
        case OtherReason::kNonFiniteInput:
          if (c.cable >= 0) {
            n = std::snprintf(out, size, "Safety input invalid: %s of cable %d is not a number",
                              field_phrase(c.field), cable);
          } else {
            n = std::snprintf(out, size, "Safety input invalid: %s is not a number",
                              field_phrase(c.field));
          }
          break;
        case OtherReason::kClockBackwards:
          n = std::snprintf(out, size,
                            "Drive clock went backwards (stamp %.6f s after %.6f s)", c.value,
                            c.reference);
          break;
        case OtherReason::kCauseListFull:
          n = std::snprintf(out, size, "Too many safety causes at once: further causes are not listed");
          break;
      }
      break;
  }
  if (n < 0) {
    out[0] = '\0';
    return 0;
  }
  return std::min(static_cast<std::size_t>(n), size - 1);
}

std::string describe(const SafetyCause& cause) {
  std::array<char, 256> buffer{};
  const std::size_t n = describe(cause, buffer);
  return {buffer.data(), n};
}

}  // namespace cdpr
