#pragma once
// Lifecycle of every cdpr service process, published on ServiceStatus.
//
//            +--------------------------------------------+
//            |                                            v
//   CONFIGURING --> READY <--> ACTIVE --> STOPPING --> FINISHED
//        |            |          |           ^   |
//        +------------+----------+--> FAULT -+   +--> FAULT
//
//   CONFIGURING  the process reads its cell file and creates its DDS entities. Initial state.
//   READY        configured; waiting for its inputs (e.g. the first DriveState, a matched peer).
//   ACTIVE       doing its job every cycle. Goes back to READY when an input it needs goes stale
//                (it then does what the safety model asks: hold, decelerate, stop the drives).
//   STOPPING     an orderly stop was requested (SIGINT/SIGTERM or a request); the service brings
//                what it owns to a safe state and releases its resources.
//   FINISHED     stopped cleanly. Last status before the process exits. Terminal.
//   FAULT        the service cannot do its job; ServiceStatus.message says why. Only an orderly
//                stop leaves it (FAULT -> STOPPING -> FINISHED); recovery is a restart.
//
// Any state but FINISHED may go to STOPPING or FAULT; CONFIGURING may go to READY; READY and
// ACTIVE go to each other. cdpr-safety treats a service that is not ACTIVE when it should be, a
// FAULT, or a lost ServiceStatus liveliness as a stop cause.

#include <cstdint>
#include <string_view>

namespace cdpr::runtime {

enum class LifecycleState : std::uint8_t { configuring, ready, active, stopping, finished, fault };

[[nodiscard]] std::string_view to_string(LifecycleState state) noexcept;

// True if the diagram above allows `from` -> `to` (a state to itself is allowed: no change).
[[nodiscard]] bool is_allowed_transition(LifecycleState from, LifecycleState to) noexcept;

}  // namespace cdpr::runtime
