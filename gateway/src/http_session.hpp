#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "beast.hpp"
#include "server_context.hpp"

namespace cdpr::gateway {

// The transport of one connection: plain TCP, or TLS over TCP when the gateway has a certificate.
using HttpStream = std::variant<net_detail::beast::tcp_stream, net_detail::tls_stream>;

// One HTTP connection (after the TLS handshake, when TLS is on): serves static files and the
// login-session API (keep-alive) until it turns into a WebSocket session through an upgrade, or
// refuses that upgrade (foreign Origin 403, wrong subprotocol 400, token 401, too many failed
// logins from the address 429, full 503).
//
//   POST   /api/session  Authorization: Bearer <token>  -> 200 {"role","name","lifetime_s"} and
//                        the cookie cdpr_session (HttpOnly, SameSite=Strict, Secure over TLS)
//   GET    /api/session  -> 200 the identity of the cookie's session, or {"session":false}
//   DELETE /api/session  -> 204, the session ends and the cookie is cleared
//
// Ending a connection: after an answer without keep-alive, when the client ends its side, after
// `http_timeout` without a request, and when the gateway stops (shut_down). Over TLS the gateway
// then sends the TLS close_notify and waits at most tls_shutdown_timeout for the client's before
// it closes the TCP connection (a dead client holds nothing longer); plain HTTP shuts down the
// sending side.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
public:
  static constexpr std::chrono::seconds tls_shutdown_timeout{2};

  HttpSession(net_detail::tcp::socket&& socket, ServerContext& context);
  ~HttpSession();
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  void run();
  // The gateway stops: ends the connection once the answer in flight is written. Thread-safe.
  void shut_down();

private:
  using Request = net_detail::http::request<net_detail::http::string_body>;

  void on_handshake(net_detail::beast::error_code error);
  void do_read();
  void on_read(net_detail::beast::error_code error, std::size_t bytes);
  void handle_upgrade(Request request);
  void handle_session_api(const Request& request);
  void serve_file(const Request& request);
  [[nodiscard]] bool origin_ok(const Request& request) const;
  [[nodiscard]] std::optional<std::string> session_cookie(const Request& request) const;
  void send_text(net_detail::http::status status, std::string body, bool keep_alive, bool www_authenticate = false);
  void send_json(net_detail::http::status status, std::string body, bool keep_alive, std::string set_cookie = {});
  void send_too_many_attempts(bool keep_alive);
  template <typename Response>
  void send(std::shared_ptr<Response> response);
  void expires_after(std::chrono::steady_clock::duration timeout);
  void shutdown_send();
  // Ends the connection in order: TLS close_notify (bounded) or a TCP shutdown of the sending side.
  void close_connection();
  [[nodiscard]] std::string remote_text() const;

  HttpStream stream_;
  net_detail::asio::any_io_executor executor_; // the connection's strand
  ServerContext& context_;
  const std::uint64_t id_;
  net_detail::asio::steady_timer read_timer_; // http_timeout while waiting for a request
  bool reading_ = false;
  bool read_timed_out_ = false;
  bool stopping_ = false;
  bool closing_ = false;
  bool upgraded_ = false;
  net_detail::beast::flat_buffer buffer_;
  std::optional<net_detail::http::request_parser<net_detail::http::string_body>> parser_;
  std::string remote_;    // "address:port"
  std::string remote_ip_; // "address" (failed logins are counted per address)
};

} // namespace cdpr::gateway
