#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "beast.hpp"
#include "http_session.hpp"
#include "cdpr/gateway/channel_catalog.hpp"
#include "cdpr/gateway/foxglove_protocol.hpp"
#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/token_bucket.hpp"
#include "server_context.hpp"

namespace cdpr::gateway {

// One Foxglove WebSocket client.
//
// Lifecycle: handshaking -> open (serverInfo + advertise sent, reading) -> closing (close frame
// queued after the frame in flight, nothing else sent or handled) -> closed (unregistered, lease
// released). Everything runs on the session's strand; the public methods post onto it and may be
// called from any thread.
//
// A connection opened with a login session (the cookie) is closed with 1008 "session expired"
// when that session's lifetime ends (audited as "session.expired"); one opened with a token
// (Foxglove Studio) stays open until the token is withdrawn (revalidate) or either side closes.
// Over TLS the close handshake ends with the TLS close_notify in both directions; the close
// handshake and the TLS shutdown together take at most close_timeout, then the TCP connection is
// closed whatever the peer does.
class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
public:
  using Stream = std::variant<net_detail::websocket::stream<net_detail::beast::tcp_stream>,
                              net_detail::websocket::stream<net_detail::tls_stream>>;

  // What the client authenticated with, checked again when the tokens are reloaded.
  struct Credential {
    enum class Kind : std::uint8_t { none, token, login_session } kind = Kind::none;
    std::string value; // the token or the login session id
  };

  static constexpr std::chrono::seconds close_timeout{5};

  WebSocketSession(HttpStream&& stream, ServerContext& context, Identity identity, std::string subprotocol,
                   std::string remote, Credential credential);
  ~WebSocketSession();
  WebSocketSession(const WebSocketSession&) = delete;
  WebSocketSession& operator=(const WebSocketSession&) = delete;

  // Completes the upgrade of `request`.
  void run(net_detail::http::request<net_detail::http::string_body> request);

  // Sends `payload` to the client if it subscribed to `channel`.
  void deliver(ServerChannel channel, std::shared_ptr<const std::string> payload, std::uint64_t log_time_ns);
  // Sends this client's /gateway/session state if it subscribed to it.
  void notify_session_state();
  // Closes with 1001 "going away" (the gateway shuts down).
  void shut_down();
  // Drops the TCP connection now (a client that did not answer shut_down in time).
  void abort();
  // Closes with 1008 "access revoked" when the token or login session it connected with no longer
  // grants its identity (after a token reload).
  void revalidate();

  [[nodiscard]] std::uint64_t id() const { return issuer_.session_id; }

private:
  struct OutgoingFrame {
    bool binary = false;
    std::array<std::uint8_t, foxglove::message_data_header_size> header{};
    std::size_t header_size = 0;
    std::shared_ptr<const std::string> body;
    [[nodiscard]] std::size_t size() const { return header_size + body->size(); }
  };

  template <typename Ws>
  void run_on(Ws& ws, net_detail::http::request<net_detail::http::string_body> request);
  void on_accept(net_detail::beast::error_code error);
  // Login-session connections: closes the connection when the session's lifetime ends.
  void watch_session_expiry();
  void on_session_expiry();
  void do_read();
  void on_read(net_detail::beast::error_code error, std::size_t bytes);
  void handle_text(std::string_view text);
  void handle_binary(std::span<const std::uint8_t> frame);
  void handle_subscribe(const foxglove::Subscribe& subscribe);
  void handle_unsubscribe(const foxglove::Unsubscribe& unsubscribe);
  void handle_client_advertise(const foxglove::ClientAdvertise& advertise);
  void handle_client_unadvertise(const foxglove::ClientUnadvertise& unadvertise);
  void handle_client_message(ClientTopic topic, std::span<const std::uint8_t> payload);
  [[nodiscard]] bool within_rate(std::size_t bytes);

  void send_initial_value(ServerChannel channel);
  void send_session_state();
  void send_channel_message(ServerChannel channel, std::shared_ptr<const std::string> payload,
                            std::uint64_t log_time_ns);
  void send_text(std::string text);
  void send_status(foxglove::StatusLevel level, std::string message);
  void enqueue(OutgoingFrame frame);
  void do_write();
  void on_write(net_detail::beast::error_code error, std::size_t bytes);

  // Protocol violation: sends a close frame with `code` and `reason`, handles nothing more.
  void close_with(net_detail::websocket::close_code code, std::string reason);
  // Drops the connection without a close handshake (slow client, write failure).
  void drop(std::string_view reason);
  // Unregisters and releases the lease; runs once.
  void finish();

  Stream ws_;
  net_detail::asio::any_io_executor executor_; // the connection's strand
  ServerContext& context_;
  const CommandIssuer issuer_;
  const std::string subprotocol_;
  const std::string remote_;
  const Credential credential_;
  net_detail::asio::steady_timer session_expiry_; // on executor_; armed for login-session connections
  net_detail::beast::flat_buffer buffer_;

  std::deque<OutgoingFrame> queue_;
  std::size_t queued_bytes_ = 0;
  bool writing_ = false;
  bool open_ = false;
  bool closing_ = false;
  bool finished_ = false;
  std::optional<net_detail::websocket::close_reason> pending_close_;

  std::map<std::uint32_t, ServerChannel> subscriptions_;        // subscription id -> channel
  std::map<ServerChannel, std::uint32_t> subscription_of_;      // channel -> subscription id
  std::map<std::uint32_t, ClientTopic> client_channels_;        // client channel id -> topic

  TokenBucket message_bucket_;
  TokenBucket byte_bucket_;
};

} // namespace cdpr::gateway
