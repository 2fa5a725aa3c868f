// Helper process of tests/runtime (a real separate DDS process).
//
//   runtime_test_peer status-writer --domain N --partition P --config FILE --name NAME
//       writes ServiceStatus {name: NAME, ACTIVE} every 50 ms until killed.
//   runtime_test_peer host --domain N --partition P --config FILE --name NAME
//       a ServiceHost (with SIGINT/SIGTERM handling) that goes READY -> ACTIVE and runs a 100 Hz
//       loop until stopped; exits with ServiceHost::finish()'s code.

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/runtime/service/periodic_timer.hpp"
#include "cdpr/runtime/service/service_host.hpp"

namespace {

using namespace cdpr::runtime;

int run_status_writer(const dds::DomainConfig& domain, const std::string& partition, const std::string& name) {
  dds::Participant participant(domain, name);
  dds::Publisher publisher(participant, partition);
  dds::Writer<cdpr_ServiceStatus> writer(publisher, dds::qos_for(dds::TopicKind::service_status, 500.0));
  cdpr_ServiceStatus status{};
  status.name = const_cast<char*>(name.c_str());
  status.state = cdpr_LIFECYCLE_ACTIVE;
  status.message = const_cast<char*>("");
  status.version = const_cast<char*>("test");
  for (std::uint64_t cycle = 0;; ++cycle) {
    status.last_cycle = cycle;
    (void)writer.write(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

int run_host(const dds::DomainConfig& domain, const std::string& partition, const std::string& name) {
  ServiceHostSettings settings;
  settings.name = name;
  settings.options.partition = partition;
  settings.rate_hz = 100.0;
  settings.domain = domain;
  ServiceHost host(std::move(settings));
  host.set_state(LifecycleState::ready);
  host.set_state(LifecycleState::active);
  PeriodicTimer timer(std::chrono::milliseconds(10));
  std::uint64_t cycle = 0;
  while (!host.stop_requested()) {
    (void)timer.wait_next();
    const std::int64_t begin = monotonic_now_ns();
    host.set_last_cycle(++cycle);
    host.statistics().record_against(std::chrono::nanoseconds(monotonic_now_ns() - begin),
                                     std::chrono::milliseconds(10));
  }
  return host.finish();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tests/runtime helper process"};
  std::string mode;
  std::uint32_t domain_id = 0;
  std::string partition;
  std::string config;
  std::string name = "peer";
  app.add_option("mode", mode)->required()->check(CLI::IsMember({"status-writer", "host"}));
  app.add_option("--domain", domain_id)->required();
  app.add_option("--partition", partition)->required();
  app.add_option("--config", config)->required()->check(CLI::ExistingFile);
  app.add_option("--name", name);
  CLI11_PARSE(app, argc, argv);

  const dds::DomainConfig domain = dds::domain_config_from_file(domain_id, config);
  if (mode == "status-writer") return run_status_writer(domain, partition, name);
  return run_host(domain, partition, name);
}
