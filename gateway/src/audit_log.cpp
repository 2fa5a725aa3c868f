#include "cdpr/gateway/audit_log.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <type_traits>

namespace cdpr::gateway {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

} // namespace

std::string utc_timestamp_now() { return utc_timestamp(std::chrono::system_clock::now()); }

std::string utc_timestamp(std::chrono::system_clock::time_point now) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[96]; // room for any int the format could see
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900, utc.tm_mon + 1,
                utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec, static_cast<int>(ms));
  return text;
}

AuditLog::AuditLog(AuditOptions options, Forward forward)
    : options_(std::move(options)), forward_(std::move(forward)) {
  const std::lock_guard lock(mutex_);
  open();
}

AuditLog::~AuditLog() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

void AuditLog::open() {
  fd_ = ::open(options_.file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, S_IRUSR | S_IWUSR);
  if (fd_ < 0) {
    throw std::runtime_error("audit log " + options_.file.string() + ": cannot be opened: " + std::strerror(errno));
  }
  struct stat status {};
  size_ = ::fstat(fd_, &status) == 0 ? static_cast<std::size_t>(status.st_size) : 0;
}

void AuditLog::rotate() {
  ::close(fd_);
  fd_ = -1;
  const auto numbered = [&](std::size_t n) { return options_.file.string() + "." + std::to_string(n); };
  std::error_code ignored;
  std::filesystem::remove(numbered(options_.max_files), ignored);
  for (std::size_t n = options_.max_files; n > 1; --n) {
    std::filesystem::rename(numbered(n - 1), numbered(n), ignored);
  }
  std::filesystem::rename(options_.file, numbered(1), ignored);
  open();
}

void AuditLog::record(const AuditRecord& unstamped) {
  AuditRecord record = unstamped;
  const auto now = std::chrono::system_clock::now();
  record.time = utc_timestamp(now);
  record.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
  nlohmann::json line{{"time", record.time},  {"command", record.command}, {"answer", record.answer},
                      {"reason", record.reason},      {"detail", record.detail},   {"role", record.role},
                      {"name", record.name},          {"address", record.address}, {"session", record.session_id}};
  const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  const std::lock_guard lock(mutex_);
  if (forward_) {
    forward_(record);
  }
  try {
    if (size_ > 0 && size_ + text.size() > options_.max_file_bytes) {
      rotate();
    }
  } catch (const std::exception& error) {
    if (!write_error_logged_) {
      spdlog::error("{}", error.what());
      write_error_logged_ = true;
    }
    return;
  }
  const ssize_t written = ::write(fd_, text.data(), text.size());
  if (written != static_cast<ssize_t>(text.size())) {
    if (!write_error_logged_) {
      spdlog::error("audit log {}: write failed: {}", options_.file.string(), std::strerror(errno));
      write_error_logged_ = true;
    }
    return;
  }
  size_ += text.size();
}

std::string audit_command_name(const OperatorCommandPayload& payload) {
  return std::visit(
      [](const auto& command) -> std::string {
        using T = std::decay_t<decltype(command)>;
        if constexpr (std::is_same_v<T, hmi::SafetyCommand>) {
          switch (command.action()) {
          case hmi::SAFETY_ACTION_ESTOP:
            return "safety.estop";
          case hmi::SAFETY_ACTION_RESET:
            return "safety.reset";
          default:
            return "safety.invalid";
          }
        } else if constexpr (std::is_same_v<T, hmi::TeleopInput>) {
          return "teleop";
        } else if constexpr (std::is_same_v<T, hmi::MagnetCommand>) {
          return "magnets";
        } else if constexpr (std::is_same_v<T, hmi::ProgramCommand>) {
          switch (command.action()) {
          case hmi::PROGRAM_ACTION_LOAD_TEXT:
            return "program.load_text";
          case hmi::PROGRAM_ACTION_LOAD_BUILTIN:
            return "program.load_builtin";
          case hmi::PROGRAM_ACTION_START:
            return "program.start";
          case hmi::PROGRAM_ACTION_PAUSE:
            return "program.pause";
          case hmi::PROGRAM_ACTION_RESUME:
            return "program.resume";
          case hmi::PROGRAM_ACTION_ABORT:
            return "program.abort";
          case hmi::PROGRAM_ACTION_HOME:
            return "program.home";
          case hmi::PROGRAM_ACTION_MOVE_TO:
            return "program.move_to";
          default:
            return "program.invalid";
          }
        } else if constexpr (std::is_same_v<T, hmi::CalibrationCommand>) {
          switch (command.action()) {
          case hmi::CALIBRATION_ACTION_START:
            return "calibration.start";
          case hmi::CALIBRATION_ACTION_ABORT:
            return "calibration.abort";
          default:
            return "calibration.invalid";
          }
        } else {
          static_assert(std::is_same_v<T, hmi::IoCommand>);
          switch (command.action()) {
          case hmi::IO_ACTION_WATER_JET:
            return "io.water_jet";
          case hmi::IO_ACTION_TOOL_AXIS:
            return "io.tool_axis";
          default:
            return "io.invalid";
          }
        }
      },
      payload);
}

std::string audit_command_detail(const OperatorCommandPayload& payload) {
  return std::visit(
      [](const auto& command) -> std::string {
        using T = std::decay_t<decltype(command)>;
        if constexpr (std::is_same_v<T, hmi::MagnetCommand>) {
          return "magnet " + std::to_string(command.index()) + (command.on() ? " on" : " off");
        } else if constexpr (std::is_same_v<T, hmi::ProgramCommand>) {
          if (command.action() == hmi::PROGRAM_ACTION_LOAD_BUILTIN) {
            return "builtin " + command.program_name().substr(0, 128);
          }
          if (command.action() == hmi::PROGRAM_ACTION_LOAD_TEXT) {
            return std::to_string(command.program_text().size()) + " bytes" +
                   (command.program_name().empty() ? "" : " named " + command.program_name().substr(0, 128));
          }
          if (command.action() == hmi::PROGRAM_ACTION_MOVE_TO && command.has_target()) {
            const auto& p = command.target().position();
            return "x " + number(p.x()) + " y " + number(p.y()) + " z " + number(p.z()) + " m";
          }
          return {};
        } else if constexpr (std::is_same_v<T, hmi::CalibrationCommand>) {
          return command.action() == hmi::CALIBRATION_ACTION_START ? "torque " + number(command.torque()) + " N*m"
                                                                  : std::string{};
        } else if constexpr (std::is_same_v<T, hmi::IoCommand>) {
          return command.on() ? "on" : "off";
        } else if constexpr (std::is_same_v<T, hmi::TeleopInput>) {
          return command.dead_man() ? "dead-man held" : "dead-man released";
        } else {
          return {};
        }
      },
      payload);
}

} // namespace cdpr::gateway
