#include "cdpr/runtime/service/service_options.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>

#include "cdpr/runtime/dds/domain_config.hpp"

namespace cdpr::runtime {

void add_service_options(CLI::App& app, ServiceOptions& options, bool cell_required) {
  auto* cell = app.add_option("--cell", options.cell_file, "Cell file (Protobuf text format)");
  if (cell_required) cell->required()->check(CLI::ExistingFile);
  app.add_option("--domain", options.domain_id, "DDS domain id (default: env CDPR_DOMAIN, else 0)")
      ->check(CLI::Range(0U, dds::kMaxDomainId));
  app.add_option("--partition", options.partition, "DDS partition (default: the cell name)");
  app.add_option("--log-level", options.log_level, "Log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--log-file", options.log_file, "Also log to this rotating file");
  app.add_option("--rt-priority", options.rt_priority,
                 "Run under SCHED_FIFO at this priority with locked memory (1-99, needs CAP_SYS_NICE; 0: off)")
      ->check(CLI::Range(0, 99));
}

std::string resolve_partition(const ServiceOptions& options, std::string_view cell_name) {
  if (!options.partition.empty()) return options.partition;
  if (!cell_name.empty()) return std::string(cell_name);
  if (!options.cell_file.empty()) return std::filesystem::path(options.cell_file).stem().string();
  return {};
}

LoggingOptions logging_options(std::string_view service_name, const ServiceOptions& options) {
  LoggingOptions result;
  result.service_name = std::string(service_name);
  result.level = options.log_level;
  result.file = options.log_file;
  return result;
}

}  // namespace cdpr::runtime
