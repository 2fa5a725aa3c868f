#pragma once
// WriterCallbacks: listener callbacks of a Writer; same threading rules as ReaderCallbacks.

#include <functional>

#include "cdpr/runtime/dds/status.hpp"

namespace cdpr::runtime::dds {

struct WriterCallbacks {
  std::function<void(const DeadlineMissedStatus&)> on_deadline_missed;  // offered deadline missed
  std::function<void(const LivelinessLostStatus&)> on_liveliness_lost;
  std::function<void(const MatchedStatus&)> on_publication_matched;
  std::function<void(const IncompatibleQosStatus&)> on_incompatible_qos;
};

}  // namespace cdpr::runtime::dds
