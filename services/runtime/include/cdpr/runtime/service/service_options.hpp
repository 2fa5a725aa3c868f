#pragma once
// Command-line options common to every service:
//   --cell FILE        cell file (textproto); loading it is the caller's job
//   --domain N         DDS domain id (default: env CDPR_DOMAIN, else 0)
//   --partition NAME   DDS partition (default: the cell name)
//   --log-level LEVEL  trace|debug|info|warn|error|critical|off (default info)
//   --log-file FILE    also log to this rotating file

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "cdpr/runtime/service/logging.hpp"

namespace CLI {
class App;
}

namespace cdpr::runtime {

struct ServiceOptions {
  std::string cell_file;
  std::optional<std::uint32_t> domain_id;
  std::string partition;
  std::string log_level{"info"};
  std::string log_file;
  // --rt-priority N (1-99): the process runs under SCHED_FIFO at N with its memory locked, DDS
  // threads included (needs CAP_SYS_NICE; without it the service warns and runs normally). 0: off.
  int rt_priority = 0;
};

// Registers the options above on `app`, writing into `options` (which must outlive parsing).
void add_service_options(CLI::App& app, ServiceOptions& options, bool cell_required = true);

// --partition if given, else `cell_name`, else the stem of the cell file ("romp.textproto" ->
// "romp"), else "" (the default partition).
[[nodiscard]] std::string resolve_partition(const ServiceOptions& options, std::string_view cell_name);

// LoggingOptions of a service from its options.
[[nodiscard]] LoggingOptions logging_options(std::string_view service_name, const ServiceOptions& options);

}  // namespace cdpr::runtime
