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
std::atomic<bool> reload_requested{false};

extern "C" void request_stop(int /*signal*/) { stop_requested.store(true); }
extern "C" void request_reload(int /*signal*/) { reload_requested.store(true); }

constexpr const char* tokens_environment_variable = "CDPR_GATEWAY_TOKENS";

// The token file and $CDPR_GATEWAY_TOKENS, merged; throws naming the source of a problem.
TokenStore load_tokens(const std::string& tokens_file) {
  TokenStore tokens;
  if (!tokens_file.empty()) {
    tokens.merge(TokenStore::load_file(tokens_file));
  }
  if (const char* environment = std::getenv(tokens_environment_variable)) {
    tokens.merge(TokenStore::parse(environment, std::string("$") + tokens_environment_variable));
  }
  return tokens;
}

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
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  unsigned session_minutes = static_cast<unsigned>(options.session_lifetime.count() / 60);
  std::string audit_log;
  double audit_max_mb = 16.0;
  std::size_t audit_files = 8;
  app.add_option("--bind", options.bind_address, "IP address to listen on")
      ->envname("CDPR_GATEWAY_BIND")
      ->capture_default_str();
  app.add_option("--tls-cert", tls_cert, "TLS certificate chain (PEM): serve HTTPS and WSS")
      ->envname("CDPR_GATEWAY_TLS_CERT")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", tls_key, "TLS private key (PEM) of --tls-cert")
      ->envname("CDPR_GATEWAY_TLS_KEY")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", tls_client_ca, "require client certificates signed by this CA (PEM)")
      ->envname("CDPR_GATEWAY_TLS_CLIENT_CA")
      ->check(CLI::ExistingFile);
  app.add_flag("--allow-plaintext", options.allow_plaintext,
               "serve plain HTTP/WebSocket on an address other than loopback (a trusted network only)");
  app.add_option("--allowed-origin", options.allowed_origins,
                 "a further browser origin (scheme://host[:port]) allowed to log in and open the WebSocket")
      ->envname("CDPR_GATEWAY_ALLOWED_ORIGINS")
      ->delimiter(',');
  app.add_option("--session-lifetime-min", session_minutes, "login session (cookie) lifetime [min]")
      ->check(CLI::Range(1U, 7U * 24U * 60U))
      ->capture_default_str();
  app.add_option("--audit-log", audit_log, "append-only JSON-lines audit trail of commands and refusals")
      ->envname("CDPR_GATEWAY_AUDIT_LOG");
  app.add_option("--audit-log-max-mb", audit_max_mb, "rotate the audit trail past this size [MiB]")
      ->check(CLI::Range(0.01, 1024.0))
      ->capture_default_str();
  app.add_option("--audit-log-files", audit_files, "rotated audit files kept")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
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
  if (!tls_cert.empty() || !tls_key.empty() || !tls_client_ca.empty()) {
    options.tls = TlsOptions{tls_cert, tls_key, std::nullopt};
    if (!tls_client_ca.empty()) {
      options.tls->client_ca = tls_client_ca;
    }
  }
  options.session_lifetime = std::chrono::seconds(60LL * session_minutes);
  if (!audit_log.empty()) {
    options.audit = AuditOptions{audit_log, static_cast<std::size_t>(audit_max_mb * 1024.0 * 1024.0), audit_files};
  }

  try {
    TokenStore tokens = load_tokens(tokens_file);
    validate(options);
    require_tokens_off_loopback(options, !tokens.empty());
    if (tokens.empty() && !options.allow_anonymous_viewers) {
      spdlog::warn("no tokens and anonymous viewers refused: every WebSocket client will be refused");
    }

    auto bridge = hooks.make_bridge(options);
    GatewayServer server(options, std::move(tokens), *bridge);
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    std::signal(SIGHUP, request_reload);
    server.start();
    while (!stop_requested.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (reload_requested.exchange(false)) {
        try {
          server.reload_tokens(load_tokens(tokens_file));
        } catch (const std::exception& error) {
          spdlog::error("gateway: token reload refused, the previous tokens stay: {}", error.what());
        }
      }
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
