#include "cdpr/runtime/dds/guard_condition.hpp"

#include <dds/dds.h>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/participant.hpp"

namespace cdpr::runtime::dds {

GuardCondition::GuardCondition(const Participant& participant)
    : entity_(check(dds_create_guardcondition(participant.handle()), "create guard condition")) {}

void GuardCondition::trigger() noexcept { (void)dds_set_guardcondition(entity_.handle(), true); }
void GuardCondition::reset() noexcept { (void)dds_set_guardcondition(entity_.handle(), false); }
bool GuardCondition::triggered() const noexcept {
  bool value = false;
  return dds_read_guardcondition(entity_.handle(), &value) == DDS_RETCODE_OK && value;
}

}  // namespace cdpr::runtime::dds
