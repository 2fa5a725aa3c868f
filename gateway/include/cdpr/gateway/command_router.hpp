#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "cdpr/gateway/audit_log.hpp"
#include "cdpr/gateway/cell_bridge.hpp"
#include "cdpr/gateway/command_policy.hpp"
#include "cdpr/gateway/teleop_lease.hpp"

namespace cdpr::gateway {

// Turns decoded operator input into bridge commands: authorization, validation, the teleop lease,
// then CellBridge::submit. Thread-safe; one instance per gateway. A refusal changes nothing.
// With an audit log every command and refusal is recorded there (teleop input only when it takes
// or releases the lease, or is refused), and so is every lease release by disconnect or timeout.
class CommandRouter {
public:
  using Clock = std::chrono::steady_clock;

  struct Outcome {
    bool forwarded = false;     // the bridge accepted it
    std::string refusal;        // why not, when !forwarded (for the client's status message)
    bool lease_changed = false; // the teleop lease was taken or released
  };

  struct LeaseView {
    bool held = false;
    std::uint64_t holder_session_id = 0;
    std::string holder_name;
  };

  CommandRouter(CellBridge& bridge, std::chrono::milliseconds lease_timeout, CommandLimits limits,
                AuditLog* audit = nullptr);

  [[nodiscard]] Outcome route(const CommandIssuer& issuer, OperatorCommandPayload payload, Clock::time_point now);

  // The session disconnected: releases its lease (forwarding a stop). True if the lease changed.
  bool on_session_closed(const CommandIssuer& issuer);
  // Releases a lease whose holder sent nothing for longer than the timeout (forwarding a stop).
  // True if the lease changed.
  bool expire_stale_lease(Clock::time_point now);

  [[nodiscard]] LeaseView lease() const;

private:
  Outcome route_teleop(const CommandIssuer& issuer, hmi::TeleopInput input, Clock::time_point now);
  Outcome route_unaudited(const CommandIssuer& issuer, OperatorCommandPayload payload, Clock::time_point now);
  [[nodiscard]] bool lease_held_by(std::uint64_t session_id) const;
  void audit(const CommandIssuer& issuer, std::string command, const Outcome& outcome, std::string detail) const;
  // Sends a zero twist with the dead-man released on behalf of the former lease holder.
  void forward_stop(std::uint64_t session_id, const std::string& name);

  CellBridge& bridge_;
  const CommandLimits limits_;
  AuditLog* const audit_;
  mutable std::mutex mutex_;
  TeleopLease lease_;
  std::uint64_t last_teleop_seq_ = 0; // of the current lease holder
  std::optional<CommandIssuer> lease_issuer_; // who took the lease last (audit of a timeout)
};

} // namespace cdpr::gateway
