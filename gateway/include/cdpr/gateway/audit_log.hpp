#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>

#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/operator_command.hpp"

namespace cdpr::gateway {

// One line of the audit trail.
struct AuditRecord {
  std::string command;      // "safety.estop", "program.start", "teleop.lease_taken", "login", ... (audit_command_name)
  std::string answer;       // "accepted" or "refused"
  std::string reason;       // why refused (empty when accepted); or what ended a lease
  std::string detail;       // what the command asked for ("magnet 2 on", "program romp-pick-place")
  std::string role;         // "viewer" | "operator" | "maintainer" | "" (not authenticated)
  std::string name;         // from the token file; "anonymous"; "" when unknown
  std::string address;      // client IP address and port
  std::uint64_t session_id = 0; // WebSocket connection id (0: an HTTP request)
};

// The append-only audit trail: one JSON object per line (keys in alphabetical order),
//   {"address":"10.0.0.7:53122","answer":"refused","command":"safety.reset","detail":"","name":"olga",
//    "reason":"...","role":"operator","session":4,"time":"2026-01-31T12:00:00.123Z"}
// Written with O_APPEND (mode 0600) and flushed per line. When a line would take the file past
// `max_file_bytes` it is rotated first: file -> file.1 -> ... -> file.<max_files> (the oldest is
// deleted), so the trail takes at most (max_files + 1) * max_file_bytes. Thread-safe. A write
// error is logged once and the gateway keeps running (the command itself is not held up).
class AuditLog {
public:
  // Throws std::runtime_error naming the file when it cannot be opened.
  explicit AuditLog(AuditOptions options);
  ~AuditLog();
  AuditLog(const AuditLog&) = delete;
  AuditLog& operator=(const AuditLog&) = delete;

  void record(const AuditRecord& record);

  [[nodiscard]] const std::filesystem::path& file() const { return options_.file; }

private:
  void open();
  void rotate();

  const AuditOptions options_;
  std::mutex mutex_;
  int fd_ = -1;
  std::size_t size_ = 0; // [B] of the current file
  bool write_error_logged_ = false;
};

// The audit name of a command: "safety.estop", "safety.reset", "program.load_text",
// "program.load_builtin", "program.start", "program.pause", "program.resume", "program.abort",
// "program.home", "program.move_to", "teleop", "magnets", "io.water_jet", "io.tool_axis",
// "calibration.start", "calibration.abort".
[[nodiscard]] std::string audit_command_name(const OperatorCommandPayload& payload);
// What it asked for, short ("magnet 2 on", "builtin romp-pick-place", "x 0.1 y 0 z 1.2").
[[nodiscard]] std::string audit_command_detail(const OperatorCommandPayload& payload);

// "2026-01-31T12:00:00.123Z" of the system clock now.
[[nodiscard]] std::string utc_timestamp_now();

} // namespace cdpr::gateway
