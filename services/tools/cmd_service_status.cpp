// cdpr service-status NAME: the health probe of a service (compose health checks, scripts).
//   cdpr service-status NAME [--cell NAME|FILE] [--domain N] [--partition P] [--timeout S] [--json]
// (--cell, --partition, --domain: live_cell.hpp)
// Waits (bounded) for the ServiceStatus of NAME in the domain and partition (transient-local: the
// last one is delivered at once) and prints its state. Exit codes: 0 READY or ACTIVE, 1 another
// state or none within the timeout (the state seen, or "no ServiceStatus", is printed), 2 bad usage.

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cli_support.hpp"
#include "live_cell.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

namespace dds = runtime::dds;

struct StatusOptions {
  std::string name;
  std::string cell;
  std::optional<std::uint32_t> domain;
  std::string partition;
  double timeout_s = 3.0;
  bool json = false;
};

const char* state_name(int state) {
  switch (state) {
    case cdpr_LIFECYCLE_CONFIGURING: return "CONFIGURING";
    case cdpr_LIFECYCLE_READY: return "READY";
    case cdpr_LIFECYCLE_ACTIVE: return "ACTIVE";
    case cdpr_LIFECYCLE_STOPPING: return "STOPPING";
    case cdpr_LIFECYCLE_FINISHED: return "FINISHED";
    case cdpr_LIFECYCLE_FAULT: return "FAULT";
    default: return "UNKNOWN";
  }
}

void run(const StatusOptions& options) {
  std::string partition = options.partition;
  if (partition.empty()) partition = load_cell_argument(resolve_live_cell(options.cell, partition, options.domain).cell).name;
  const dds::DomainConfig domain = dds::resolve_domain_config(options.domain);
  dds::Participant participant(domain, "service-status");
  dds::Subscriber subscriber(participant, partition);
  dds::Reader<cdpr_ServiceStatus> reader(subscriber, dds::qos_for(dds::TopicKind::service_status, 500.0));
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(options.timeout_s));
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> batch;
  std::optional<int> state;
  std::string message;
  int pid = 0;
  std::uint64_t last_cycle = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    (void)reader.wait_for_data(std::chrono::milliseconds(100));
    const auto taken = reader.take_all(std::span(batch));
    for (std::size_t i = 0; i < taken.count; ++i) {
      if (dds::view(batch[i]->name) != options.name) continue;
      state = static_cast<int>(batch[i]->state);
      message = std::string(dds::view(batch[i]->message));
      pid = batch[i]->pid;
      last_cycle = batch[i]->last_cycle;
    }
    if (state && (*state == cdpr_LIFECYCLE_READY || *state == cdpr_LIFECYCLE_ACTIVE)) break;
  }
  const bool healthy = state && (*state == cdpr_LIFECYCLE_READY || *state == cdpr_LIFECYCLE_ACTIVE);
  if (options.json) {
    print_json({{"name", options.name},
                {"state", state ? state_name(*state) : "NONE"},
                {"healthy", healthy},
                {"pid", pid},
                {"last_cycle", last_cycle},
                {"message", message}});
  } else if (state) {
    std::printf("%s: %s (pid %d, cycle %llu)%s%s\n", options.name.c_str(), state_name(*state), pid,
                static_cast<unsigned long long>(last_cycle), message.empty() ? "" : ": ", message.c_str());
  } else {
    std::printf("%s: no ServiceStatus within %.1f s (domain %u, partition '%s')\n", options.name.c_str(),
                options.timeout_s, domain.domain_id, partition.c_str());
  }
  if (!healthy) throw CommandFailure(options.name + " is not healthy", 1);
}

void setup(CLI::App& cmd) {
  auto options = std::make_shared<StatusOptions>();
  cmd.add_option("name", options->name, "service name (sim, control, trajectory, estimation, safety, gateway)")->required();
  cmd.add_option("--domain", options->domain, "DDS domain id (default: $CDPR_DOMAIN, else 0)");
  cmd.add_option("--cell", options->cell, kLiveCellHelp);
  cmd.add_option("--partition", options->partition, "DDS partition (default: the cell name)");
  cmd.add_option("--timeout", options->timeout_s, "[s] longest wait")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_flag("--json", options->json, "one JSON object");
  cmd.callback([options] { run(*options); });
}

const CommandRegistration registration{"service-status", "Health probe: the ServiceStatus of a running service", &setup};

}  // namespace
}  // namespace cdpr::tools
