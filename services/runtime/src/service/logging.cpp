#include "cdpr/runtime/service/logging.hpp"

#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace cdpr::runtime {

spdlog::level::level_enum parse_log_level(std::string_view level) {
  static constexpr std::pair<std::string_view, spdlog::level::level_enum> kLevels[] = {
      {"trace", spdlog::level::trace}, {"debug", spdlog::level::debug}, {"info", spdlog::level::info},
      {"warn", spdlog::level::warn},   {"error", spdlog::level::err},   {"critical", spdlog::level::critical},
      {"off", spdlog::level::off}};
  for (const auto& [name, value] : kLevels) {
    if (name == level) return value;
  }
  throw std::invalid_argument("--log-level = \"" + std::string(level) +
                              "\": expected one of trace, debug, info, warn, error, critical, off");
}

std::shared_ptr<spdlog::logger> setup_logging(const LoggingOptions& options) {
  const spdlog::level::level_enum level = parse_log_level(options.level);
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!options.file.empty()) {
    sinks.push_back(std::make_shared<spdlog::sinks::rotating_file_sink_mt>(options.file, options.max_file_bytes,
                                                                           options.max_files));
  }
  auto logger = std::make_shared<spdlog::logger>(options.service_name.empty() ? "cdpr" : options.service_name,
                                                 sinks.begin(), sinks.end());
  logger->set_level(level);
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%n] [%^%l%$] %v");
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
  return logger;
}

}  // namespace cdpr::runtime
