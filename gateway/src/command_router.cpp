#include "cdpr/gateway/command_router.hpp"

#include <spdlog/spdlog.h>

namespace cdpr::gateway {
namespace {

std::string refusal_text(const CommandResult& result) {
  switch (result.status) {
  case CommandStatus::accepted:
    return {};
  case CommandStatus::unavailable:
    return "cell unavailable: " + result.message;
  case CommandStatus::rejected:
    return "rejected by the cell bridge: " + result.message;
  }
  return result.message;
}

} // namespace

CommandRouter::CommandRouter(CellBridge& bridge, std::chrono::milliseconds lease_timeout, CommandLimits limits,
                             AuditLog* audit)
    : bridge_(bridge), limits_(limits), audit_(audit), lease_(lease_timeout) {}

void CommandRouter::audit(const CommandIssuer& issuer, std::string command, const Outcome& outcome,
                          std::string detail) const {
  if (audit_ == nullptr) {
    return;
  }
  AuditRecord record;
  record.command = std::move(command);
  record.answer = outcome.forwarded ? "accepted" : "refused";
  record.reason = outcome.refusal;
  record.detail = std::move(detail);
  record.role = issuer.identity.authenticated ? std::string(to_string(issuer.identity.role)) : std::string();
  record.name = issuer.identity.name;
  record.address = issuer.address;
  record.session_id = issuer.session_id;
  audit_->record(record);
}

CommandRouter::Outcome CommandRouter::route(const CommandIssuer& issuer, OperatorCommandPayload payload,
                                            Clock::time_point now) {
  std::string name = audit_command_name(payload);
  std::string detail = audit_command_detail(payload);
  const bool teleop = std::holds_alternative<hmi::TeleopInput>(payload);
  const bool dead_man = teleop && std::get<hmi::TeleopInput>(payload).dead_man();
  Outcome outcome = route_unaudited(issuer, std::move(payload), now);
  if (teleop && !outcome.forwarded && !dead_man && !lease_held_by(issuer.session_id)) {
    return outcome; // a released stick without the lease: nothing was asked of the cell
  }
  if (teleop && outcome.forwarded) {
    if (!outcome.lease_changed) {
      return outcome; // the stream of a held lease: only its start and end are audited
    }
    name = dead_man ? "teleop.lease_taken" : "teleop.lease_released";
  }
  audit(issuer, std::move(name), outcome, std::move(detail));
  return outcome;
}

CommandRouter::Outcome CommandRouter::route_unaudited(const CommandIssuer& issuer, OperatorCommandPayload payload,
                                                      Clock::time_point now) {
  if (auto refusal = authorization_refusal(issuer.identity, payload)) {
    return {false, std::move(*refusal), false};
  }
  if (auto refusal = validation_refusal(payload, limits_)) {
    return {false, std::move(*refusal), false};
  }
  if (auto* teleop = std::get_if<hmi::TeleopInput>(&payload)) {
    return route_teleop(issuer, std::move(*teleop), now);
  }
  if (auto* safety = std::get_if<hmi::SafetyCommand>(&payload)) {
    // The operator name is the authenticated one, whatever the client wrote.
    safety->set_operator_name(issuer.identity.name);
  }
  const CommandResult result = bridge_.submit(OperatorCommand{issuer, std::move(payload)});
  if (result.status != CommandStatus::accepted) {
    return {false, refusal_text(result), false};
  }
  return {true, {}, false};
}

CommandRouter::Outcome CommandRouter::route_teleop(const CommandIssuer& issuer, hmi::TeleopInput input,
                                                   Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  const auto decision = lease_.on_input(issuer.session_id, issuer.identity.name, input.dead_man(), now);
  switch (decision) {
  case TeleopLease::Decision::refused:
    return {false, "teleop lease is held by '" + lease_.holder()->name + "'", false};
  case TeleopLease::Decision::ignored:
    // Dead-man released without holding the lease: there is no motion of ours to stop.
    return {false, "teleop input ignored: dead-man released and the lease is not held", false};
  case TeleopLease::Decision::acquired:
  case TeleopLease::Decision::renewed:
  case TeleopLease::Decision::released:
    break;
  }
  const bool lease_changed = decision != TeleopLease::Decision::renewed;
  if (decision == TeleopLease::Decision::acquired) {
    lease_issuer_ = issuer;
  }
  last_teleop_seq_ = input.seq();
  const CommandResult result = bridge_.submit(OperatorCommand{issuer, std::move(input)});
  if (result.status != CommandStatus::accepted) {
    if (decision == TeleopLease::Decision::acquired) {
      // Nothing reached the cell: do not keep a lease for motion that never started.
      lease_.release(issuer.session_id);
      return {false, refusal_text(result), false};
    }
    return {false, refusal_text(result), lease_changed};
  }
  if (lease_changed) {
    spdlog::info("teleop lease {} by '{}' (session {})",
                 decision == TeleopLease::Decision::acquired ? "taken" : "released", issuer.identity.name,
                 issuer.session_id);
  }
  return {true, {}, lease_changed};
}

void CommandRouter::forward_stop(std::uint64_t session_id, const std::string& name) {
  hmi::TeleopInput stop;
  for (int i = 0; i < 6; ++i) {
    stop.add_twist(0.0);
  }
  stop.set_dead_man(false);
  stop.set_seq(last_teleop_seq_ + 1);
  const CommandIssuer issuer{session_id, Identity{Role::operator_, name, true}};
  const CommandResult result = bridge_.submit(OperatorCommand{issuer, std::move(stop)});
  if (result.status != CommandStatus::accepted) {
    spdlog::warn("teleop stop for '{}' not forwarded: {}", name, refusal_text(result));
  }
}

bool CommandRouter::on_session_closed(const CommandIssuer& issuer) {
  const std::lock_guard lock(mutex_);
  if (!lease_.release(issuer.session_id)) {
    return false;
  }
  spdlog::info("teleop lease released: '{}' disconnected (session {})", issuer.identity.name, issuer.session_id);
  forward_stop(issuer.session_id, issuer.identity.name);
  audit(issuer, "teleop.lease_released", Outcome{true, {}, true}, "disconnected");
  return true;
}

bool CommandRouter::expire_stale_lease(Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  const auto former = lease_.expire_stale(now);
  if (!former) {
    return false;
  }
  spdlog::warn("teleop lease released: no input from '{}' for more than {} ms", former->name,
               lease_.timeout().count());
  forward_stop(former->session_id, former->name);
  audit(lease_issuer_.value_or(CommandIssuer{former->session_id, Identity{Role::operator_, former->name, true}, {}}),
        "teleop.lease_released", Outcome{true, {}, true},
        "no input for more than " + std::to_string(lease_.timeout().count()) + " ms");
  return true;
}

bool CommandRouter::lease_held_by(std::uint64_t session_id) const {
  const std::lock_guard lock(mutex_);
  return lease_.holder() && lease_.holder()->session_id == session_id;
}

CommandRouter::LeaseView CommandRouter::lease() const {
  const std::lock_guard lock(mutex_);
  const auto& holder = lease_.holder();
  if (!holder) {
    return {};
  }
  return {true, holder->session_id, holder->name};
}

} // namespace cdpr::gateway
