#pragma once

#include <memory>
#include <optional>
#include <string>

#include "beast.hpp"
#include "server_context.hpp"

namespace cdpr::gateway {

// One HTTP connection: serves static files (keep-alive) until it turns into a WebSocket session
// through an upgrade, or refuses that upgrade (wrong subprotocol 400, token 401, full 503).
class HttpSession : public std::enable_shared_from_this<HttpSession> {
public:
  HttpSession(net_detail::tcp::socket&& socket, ServerContext& context);

  void run();

private:
  void do_read();
  void on_read(net_detail::beast::error_code error, std::size_t bytes);
  void handle_upgrade(net_detail::http::request<net_detail::http::string_body> request);
  void serve_file(const net_detail::http::request<net_detail::http::string_body>& request);
  void send_text(net_detail::http::status status, std::string body, bool keep_alive, bool www_authenticate = false);
  template <typename Response>
  void send(std::shared_ptr<Response> response);

  net_detail::beast::tcp_stream stream_;
  ServerContext& context_;
  net_detail::beast::flat_buffer buffer_;
  std::optional<net_detail::http::request_parser<net_detail::http::string_body>> parser_;
  std::string remote_;
};

} // namespace cdpr::gateway
