#pragma once
// ReaderCallbacks: listener callbacks of a Reader. Empty functions are not installed (the status
// then stays readable through the Reader's status getters).
//
// Callbacks run on a Cyclone DDS thread, possibly concurrently with the owner's thread: keep them
// short, thread-safe and non-blocking (set an atomic, trigger a guard condition, log). They are
// never called after the Reader is destroyed.

#include <functional>

#include "cdpr/runtime/dds/status.hpp"

namespace cdpr::runtime::dds {

struct ReaderCallbacks {
  std::function<void()> on_data_available;
  std::function<void(const DeadlineMissedStatus&)> on_deadline_missed;
  std::function<void(const LivelinessChangedStatus&)> on_liveliness_changed;
  std::function<void(const MatchedStatus&)> on_subscription_matched;
  std::function<void(const IncompatibleQosStatus&)> on_incompatible_qos;
};

}  // namespace cdpr::runtime::dds
