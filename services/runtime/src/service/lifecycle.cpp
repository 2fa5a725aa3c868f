#include "cdpr/runtime/service/lifecycle.hpp"

namespace cdpr::runtime {

std::string_view to_string(LifecycleState state) noexcept {
  switch (state) {
    case LifecycleState::configuring: return "CONFIGURING";
    case LifecycleState::ready: return "READY";
    case LifecycleState::active: return "ACTIVE";
    case LifecycleState::stopping: return "STOPPING";
    case LifecycleState::finished: return "FINISHED";
    case LifecycleState::fault: return "FAULT";
  }
  return "UNKNOWN";
}

bool is_allowed_transition(LifecycleState from, LifecycleState to) noexcept {
  using S = LifecycleState;
  if (from == to) return true;
  if (from == S::finished) return false;
  if (to == S::fault || to == S::stopping) return from != S::fault || to == S::stopping;
  switch (from) {
    case S::configuring: return to == S::ready;
    case S::ready: return to == S::active;
    case S::active: return to == S::ready;
    case S::stopping: return to == S::finished;
    case S::fault: return false;
    case S::finished: return false;
  }
  return false;
}

}  // namespace cdpr::runtime
