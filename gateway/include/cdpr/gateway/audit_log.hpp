#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "cdpr/gateway/audit_record.hpp"
#include "cdpr/gateway/gateway_options.hpp"
#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/operator_command.hpp"

namespace cdpr::gateway {

// The append-only audit trail: one JSON object per line (keys in alphabetical order),
//   {"address":"10.0.0.7:53122","answer":"refused","command":"safety.reset","detail":"","name":"olga",
//    "reason":"...","role":"operator","session":4,"time":"2026-01-31T12:00:00.123Z"}
// Written with O_APPEND (mode 0600) and flushed per line. When a line would take the file past
// `max_file_bytes` it is rotated first: file -> file.1 -> ... -> file.<max_files> (the oldest is
// deleted), so the trail takes at most (max_files + 1) * max_file_bytes. Thread-safe. A write
// error is logged once and the gateway keeps running (the command itself is not held up).
//
// Every record is also handed to `forward` (the cell bridge publishes it on DDS as an AuditRecord,
// so recordings carry the trail), stamped with the same time as its line, in the order of the
// file, whether or not the line could be written.
class AuditLog {
public:
  using Forward = std::function<void(const AuditRecord&)>;

  // Throws std::runtime_error naming the file when it cannot be opened.
  explicit AuditLog(AuditOptions options, Forward forward = {});
  ~AuditLog();
  AuditLog(const AuditLog&) = delete;
  AuditLog& operator=(const AuditLog&) = delete;

  void record(const AuditRecord& record);

  [[nodiscard]] const std::filesystem::path& file() const { return options_.file; }

private:
  void open();
  void rotate();

  const AuditOptions options_;
  const Forward forward_;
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

// "2026-01-31T12:00:00.123Z" of the system clock now, or of `time`.
[[nodiscard]] std::string utc_timestamp_now();
[[nodiscard]] std::string utc_timestamp(std::chrono::system_clock::time_point time);

} // namespace cdpr::gateway
