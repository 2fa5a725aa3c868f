#pragma once

#include <cstdint>
#include <string>

namespace cdpr::gateway {

// One record of the audit trail: a line of the JSON-lines file (audit_log.hpp) and, through the
// cell bridge, one AuditRecord sample on DDS (idl/dds/audit.idl) that cdpr-recorder records.
struct AuditRecord {
  std::string command;      // "safety.estop", "program.start", "teleop.lease_taken", "login", ... (audit_command_name)
  std::string answer;       // "accepted" or "refused"
  std::string reason;       // why refused (empty when accepted); or what ended a lease or a session
  std::string detail;       // what the command asked for ("magnet 2 on", "program romp-pick-place")
  std::string role;         // "viewer" | "operator" | "maintainer" | "" (not authenticated)
  std::string name;         // from the token file; "anonymous"; "" when unknown
  std::string address;      // client IP address and port
  std::uint64_t session_id = 0; // WebSocket connection id (0: an HTTP request)
  // Set by AuditLog::record when the record is written:
  std::string time;         // "2026-01-31T12:00:00.123Z" (UTC, milliseconds)
  std::int64_t stamp_ns = 0; // [ns] the same instant, wall clock since the Unix epoch
};

} // namespace cdpr::gateway
