#include "cdpr/gateway/gateway_server.hpp"

#include <spdlog/spdlog.h>

#include <thread>
#include <vector>

#include "beast.hpp"
#include "cell_fanout.hpp"
#include "http_session.hpp"
#include "listener.hpp"
#include "server_context.hpp"
#include "websocket_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

namespace {

GatewayOptions validated(GatewayOptions options) {
  validate(options);
  return options;
}

} // namespace

class GatewayServer::Impl {
public:
  Impl(GatewayOptions options, TokenStore tokens, CellBridge& bridge)
      : bridge_(bridge), context_(validated(std::move(options)), std::move(tokens), bridge),
        io_(static_cast<int>(context_.options.io_threads)) {}

  ~Impl() { stop(); }

  void start() {
    if (started_) {
      return;
    }
    beast::error_code error;
    const auto address = asio::ip::make_address(context_.options.bind_address, error);
    if (error) {
      throw std::runtime_error("gateway: bind address '" + context_.options.bind_address +
                               "' is not an IP address: " + error.message());
    }
    listener_ = std::make_shared<Listener>(io_, tcp::endpoint(address, context_.options.port), context_);
    fanout_ = std::make_shared<CellFanout>(io_, context_);
    work_.emplace(asio::make_work_guard(io_));
    for (std::size_t i = 0; i < context_.options.io_threads; ++i) {
      threads_.emplace_back([this] { run_io(); });
    }
    started_ = true; // from here on stop() has threads to join
    bridge_.start(context_.hub);
    bridge_started_ = true;
    fanout_->start();
    listener_->run();
    const bool tls = context_.tls != nullptr;
    spdlog::info("gateway listening on {}://{}:{} (WebSocket: {} / {}), {} tokens, anonymous viewers {}",
                 tls ? "https" : "http", context_.options.bind_address, listener_->port(), "foxglove.websocket.v1",
                 "foxglove.sdk.v1", context_.tokens()->size(),
                 context_.options.allow_anonymous_viewers ? "allowed" : "refused");
    if (tls) {
      spdlog::info("gateway: TLS 1.2+ with {}{}", context_.options.tls->certificate.string(),
                   context_.options.tls->client_ca
                       ? ", client certificates required (CA " + context_.options.tls->client_ca->string() + ")"
                       : std::string());
    } else if (address.is_loopback()) {
      spdlog::info("gateway: plain HTTP/WebSocket, accepted on the loopback address {} only",
                   context_.options.bind_address);
    } else {
      spdlog::warn("gateway: PLAIN HTTP/WebSocket on {} (--allow-plaintext): tokens and commands travel unencrypted",
                   context_.options.bind_address);
    }
    if (context_.audit) {
      spdlog::info("gateway: audit trail in {}", context_.audit->file().string());
    }
  }

  void stop() {
    if (!started_ || stopped_) {
      return;
    }
    stopped_ = true;
    listener_->stop();
    fanout_->stop();
    for (const auto& session : context_.sessions.sessions()) {
      session->shut_down();
    }
    for (const auto& connection : context_.http_connections.connections()) {
      connection->shut_down();
    }
    // Give clients a bounded time to answer the close frames, then drop the connections of those
    // that did not (so their TCP connection ends too), then stop the threads.
    wait_for_sessions_to_end(std::chrono::seconds(2));
    for (const auto& session : context_.sessions.sessions()) {
      session->abort();
    }
    wait_for_sessions_to_end(std::chrono::milliseconds(500));
    work_.reset();
    io_.stop();
    for (auto& thread : threads_) {
      thread.join();
    }
    threads_.clear();
    // Last, so the leases released by the closing sessions still reached the cell as stops.
    if (bridge_started_) {
      bridge_.stop();
    }
    spdlog::info("gateway stopped");
  }

  void reload_tokens(TokenStore tokens) {
    const std::size_t count = tokens.size();
    context_.set_tokens(std::move(tokens));
    const auto current = context_.tokens();
    const std::size_t ended = context_.logins.revoke_unless([&](const std::string& token, const Identity& identity) {
      const auto grants = current->authenticate(token);
      return grants && grants->name == identity.name && grants->role == identity.role;
    });
    for (const auto& session : context_.sessions.sessions()) {
      session->revalidate();
    }
    spdlog::info("gateway: tokens reloaded ({} entries); {} login sessions ended", count, ended);
    context_.audit_event("tokens.reload", true, std::to_string(count) + " entries, " + std::to_string(ended) +
                                                    " login sessions ended",
                         nullptr, "local");
  }

  [[nodiscard]] std::uint16_t port() const { return listener_ ? listener_->port() : 0; }
  [[nodiscard]] std::size_t client_count() const { return context_.sessions.size(); }

private:
  void wait_for_sessions_to_end(std::chrono::steady_clock::duration timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while ((context_.sessions.size() > 0 || context_.http_connections.size() > 0) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  void run_io() {
    for (;;) {
      try {
        io_.run();
        return;
      } catch (const std::exception& error) {
        // A handler threw: log and keep serving the other clients.
        spdlog::error("gateway: unexpected exception in a network handler: {}", error.what());
      }
    }
  }

  CellBridge& bridge_;
  ServerContext context_;      // declared before io_: outlives every handler io_ destroys
  asio::io_context io_;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work_;
  std::shared_ptr<Listener> listener_;
  std::shared_ptr<CellFanout> fanout_;
  std::vector<std::thread> threads_;
  bool started_ = false;
  bool stopped_ = false;
  bool bridge_started_ = false;
};

GatewayServer::GatewayServer(GatewayOptions options, TokenStore tokens, CellBridge& bridge)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(tokens), bridge)) {}

GatewayServer::~GatewayServer() = default;

void GatewayServer::start() { impl_->start(); }

void GatewayServer::stop() { impl_->stop(); }

std::uint16_t GatewayServer::port() const { return impl_->port(); }

void GatewayServer::reload_tokens(TokenStore tokens) { impl_->reload_tokens(std::move(tokens)); }

std::size_t GatewayServer::client_count() const { return impl_->client_count(); }

} // namespace cdpr::gateway
