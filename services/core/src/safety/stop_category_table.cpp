#include "cdpr/safety/stop_category_table.hpp"

#include <optional>
#include <stdexcept>
#include <string>

namespace cdpr {
namespace {

std::optional<SafetyStopCategory> rule(const StopSettings& stop, const std::string& code) {
  for (const auto& [cause, category] : stop.categories) {
    if (cause == code) {
      return to_safety_category(category);
    }
  }
  return std::nullopt;
}

bool is_known_code(const std::string& code) {
  for (std::size_t i = 0; i < kSafetyCauseCodeCount; ++i) {
    const auto c = static_cast<SafetyCauseCode>(i);
    const std::string base = cell_cause_code(c);
    if (code == base) {
      return c != SafetyCauseCode::kOther;
    }
  }
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    if (code == std::string("deadline_missed.") + cell_topic_code(static_cast<SafetyTopic>(i))) {
      return true;
    }
  }
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (code == std::string("service_lost.") + cell_service_code(static_cast<SafetyService>(i))) {
      return true;
    }
  }
  return false;
}

std::string known_codes() {
  std::string list;
  for (std::size_t i = 0; i < kSafetyCauseCodeCount; ++i) {
    const auto c = static_cast<SafetyCauseCode>(i);
    if (c == SafetyCauseCode::kOther) {
      continue;
    }
    list += list.empty() ? "" : ", ";
    list += cell_cause_code(c);
  }
  return list + ", deadline_missed.<topic> (drive_state, drive_command, platform_setpoint, "
                "cable_tension, payload_estimate, teleop_command, pose_estimate, control_status), "
                "service_lost.<service> (drives, control, trajectory, estimation, gateway)";
}

}  // namespace

StopCategoryTable::StopCategoryTable(const CellModel& cell) {
  const StopSettings& stop = cell.stop;
  for (const auto& entry : stop.categories) {
    if (!is_known_code(entry.first)) {
      throw std::invalid_argument("cell " + cell.name + ": stops.rules: cause = \"" + entry.first +
                                  "\" is not a safety cause code, expected one of " +
                                  known_codes());
    }
  }
  const SafetyStopCategory fallback = to_safety_category(stop.default_category);
  operator_stop_ = to_safety_category(stop.operator_stop);
  for (std::size_t i = 0; i < kSafetyCauseCodeCount; ++i) {
    const auto code = static_cast<SafetyCauseCode>(i);
    by_code_[i] = rule(stop, cell_cause_code(code)).value_or(fallback);
  }
  by_code_[static_cast<std::size_t>(SafetyCauseCode::kEmergencyStop)] = operator_stop_;
  by_code_[static_cast<std::size_t>(SafetyCauseCode::kOther)] = SafetyStopCategory::kSto;
  by_code_[static_cast<std::size_t>(SafetyCauseCode::kDriveFault)] = SafetyStopCategory::kSto;

  const std::optional<SafetyStopCategory> deadline_rule = rule(stop, "deadline_missed");
  const std::optional<SafetyStopCategory> service_rule = rule(stop, "service_lost");
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    const auto topic = static_cast<SafetyTopic>(i);
    SafetyStopCategory c = rule(stop, std::string("deadline_missed.") + cell_topic_code(topic))
                               .value_or(deadline_rule.value_or(service_rule.value_or(fallback)));
    if (topic == SafetyTopic::kDriveState || topic == SafetyTopic::kDriveCommand ||
        topic == SafetyTopic::kPlatformSetpoint) {
      c = SafetyStopCategory::kSto;  // floor: no SS1 without drives, control and setpoints
    }
    by_topic_[i] = c;
  }
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    const auto service = static_cast<SafetyService>(i);
    SafetyStopCategory c = rule(stop, std::string("service_lost.") + cell_service_code(service))
                               .value_or(service_rule.value_or(fallback));
    if (service == SafetyService::kDrives || service == SafetyService::kControl ||
        service == SafetyService::kTrajectory) {
      c = SafetyStopCategory::kSto;  // floor: the SS1 chain is broken
    }
    by_service_[i] = c;
  }
}

SafetyStopCategory StopCategoryTable::resolve(const SafetyCause& cause) const {
  switch (cause.code) {
    case SafetyCauseCode::kEmergencyStop:
      return cause.category == SafetyStopCategory::kNone ? operator_stop_ : cause.category;
    case SafetyCauseCode::kDeadlineMissed:
      return deadline(cause.topic);
    case SafetyCauseCode::kServiceLost:
      return service_lost(cause.service);
    default:
      return category(cause.code);
  }
}

}  // namespace cdpr
