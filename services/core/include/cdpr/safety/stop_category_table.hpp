#pragma once
// Stop category of every safety cause, resolved once from the cell's stop settings
// (cell file section `stops`: operator_stop, default_category, rules {cause, category}).
//
// Lookup of a cause's category (first match wins):
//   1. "<code>.<subject>" for deadlines and services, e.g. "deadline_missed.teleop_command",
//      "service_lost.gateway" (subjects: cell_topic_code / cell_service_code of safety_cause.hpp);
//   2. "<code>" (cell_cause_code: over_tension, slack_cable, cable_failure, ...);
//   3. for "deadline_missed": the rules of "service_lost" (a silent topic is a lost writer);
//   4. default_category.
// The operator e-stop uses stops.operator_stop unless the request names a category.
// Floors that the cell cannot lower (an SS1 needs a working control chain and healthy drives):
// drive faults, the loss of the drives, control or trajectory services, and the deadlines of
// DriveState, DriveCommand and PlatformSetpoint are always STO; kOther causes (startup
// interlock, stop timeout, internal fault) are always STO.
// Construction is configuration code: an unknown cause code in the rules throws
// std::invalid_argument naming the cell, the field and the accepted codes.

#include <array>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/safety/safety_cause.hpp"

namespace cdpr {

class StopCategoryTable {
 public:
  explicit StopCategoryTable(const CellModel& cell);

  [[nodiscard]] SafetyStopCategory category(SafetyCauseCode code) const {
    return by_code_[static_cast<std::size_t>(code)];
  }
  [[nodiscard]] SafetyStopCategory deadline(SafetyTopic topic) const {
    return by_topic_[static_cast<std::size_t>(topic)];
  }
  [[nodiscard]] SafetyStopCategory service_lost(SafetyService service) const {
    return by_service_[static_cast<std::size_t>(service)];
  }
  [[nodiscard]] SafetyStopCategory operator_stop() const { return operator_stop_; }
  // The category of `cause` from its code and subject (the operator stop: its requested category
  // if any, else operator_stop()).
  [[nodiscard]] SafetyStopCategory resolve(const SafetyCause& cause) const;

 private:
  std::array<SafetyStopCategory, kSafetyCauseCodeCount> by_code_{};
  std::array<SafetyStopCategory, kSafetyTopicCount> by_topic_{};
  std::array<SafetyStopCategory, kSafetyServiceCount> by_service_{};
  SafetyStopCategory operator_stop_ = SafetyStopCategory::kSs1;
};

}  // namespace cdpr
