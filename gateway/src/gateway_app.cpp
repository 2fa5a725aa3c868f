#include "cdpr/gateway/gateway_app.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>

#include "cdpr/gateway/gateway_server.hpp"

namespace cdpr::gateway {
namespace {

std::atomic<bool> stop_requested{false};

extern "C" void request_stop(int /*signal*/) { stop_requested.store(true); }

constexpr const char* tokens_environment_variable = "CDPR_GATEWAY_TOKENS";

} // namespace

int run_gateway_app(int argc, char** argv, const CellBridgeFactory& make_bridge) {
  return run_gateway_app(argc, argv,
                         GatewayAppHooks{{}, [&make_bridge](const GatewayOptions& /*options*/) { return make_bridge(); }});
}

int run_gateway_app(int argc, char** argv, const GatewayAppHooks& hooks) {
  CLI::App app{"cdpr-gateway: HMI files over HTTP and the Foxglove WebSocket protocol on one port"};
  GatewayOptions options;
  std::string hmi_dir;
  std::string tokens_file;
  std::string log_level = "info";
  unsigned lease_timeout_ms = static_cast<unsigned>(options.teleop_lease_timeout.count());
  app.add_option("--bind", options.bind_address, "IP address to listen on")->capture_default_str();
  app.add_option("--port", options.port, "TCP port for HTTP and WebSocket (0: any free port)")
      ->capture_default_str();
  app.add_option("--hmi-dir", hmi_dir, "directory of the built HMI, served over HTTP")->check(CLI::ExistingDirectory);
  app.add_option("--tokens", tokens_file,
                 std::string("token file, lines 'role name token' (also read: $") + tokens_environment_variable + ")")
      ->check(CLI::ExistingFile);
  app.add_flag("--allow-anonymous-viewers", options.allow_anonymous_viewers,
               "let clients without a token connect as viewers");
  app.add_option("--snapshot-rate", options.snapshot_rate, "/cell/snapshot rate [Hz]")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--teleop-lease-timeout-ms", lease_timeout_ms, "stale teleop input releases the lease after [ms]")
      ->check(CLI::Range(50U, 5000U))
      ->capture_default_str();
  app.add_option("--io-threads", options.io_threads, "network threads")->check(CLI::Range(1, 16))->capture_default_str();
  app.add_option("--max-clients", options.limits.max_clients, "WebSocket clients at most")->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  if (hooks.add_options) {
    hooks.add_options(app);
  }
  CLI11_PARSE(app, argc, argv);

  spdlog::set_level(spdlog::level::from_str(log_level));
  options.teleop_lease_timeout = std::chrono::milliseconds(lease_timeout_ms);
  if (!hmi_dir.empty()) {
    options.hmi_dir = hmi_dir;
  }

  try {
    TokenStore tokens;
    if (!tokens_file.empty()) {
      tokens.merge(TokenStore::load_file(tokens_file));
    }
    if (const char* environment = std::getenv(tokens_environment_variable)) {
      tokens.merge(TokenStore::parse(environment, std::string("$") + tokens_environment_variable));
    }
    validate(options);
    require_tokens_off_loopback(options, !tokens.empty());
    if (tokens.empty() && !options.allow_anonymous_viewers) {
      spdlog::warn("no tokens and anonymous viewers refused: every WebSocket client will be refused");
    }

    auto bridge = hooks.make_bridge(options);
    GatewayServer server(options, std::move(tokens), *bridge);
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    server.start();
    while (!stop_requested.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    spdlog::info("gateway: stop requested");
    server.stop();
    return EXIT_SUCCESS;
  } catch (const std::exception& error) {
    spdlog::critical("{}", error.what());
    return EXIT_FAILURE;
  }
}

} // namespace cdpr::gateway
