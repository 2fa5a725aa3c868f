#pragma once
// spdlog set-up shared by the services: colored console on stderr plus an optional rotating file.
// Logging is for events, never for the per-cycle hot path.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

namespace cdpr::runtime {

struct LoggingOptions {
  std::string service_name;                   // logger name, shown in every line
  std::string level{"info"};                  // trace, debug, info, warn, error, critical, off
  std::string file;                           // rotating log file; empty = console only
  std::size_t max_file_bytes{10U << 20U};     // [byte] size at which the file rotates
  std::size_t max_files{5};                   // rotated files kept
};

// Parses a --log-level value. Throws std::invalid_argument naming the value and the choices.
[[nodiscard]] spdlog::level::level_enum parse_log_level(std::string_view level);

// Creates the logger, makes it spdlog's default and returns it. Throws on a bad level or an
// unwritable file (spdlog::spdlog_ex).
std::shared_ptr<spdlog::logger> setup_logging(const LoggingOptions& options);

}  // namespace cdpr::runtime
