#include "http_session.hpp"

#include <spdlog/spdlog.h>

#include "cdpr/gateway/handshake_policy.hpp"
#include "websocket_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

namespace {

constexpr std::uint32_t max_header_bytes = 8 * 1024;
constexpr std::uint64_t max_body_bytes = 8 * 1024; // the gateway takes no uploads over HTTP

std::string endpoint_text(const tcp::socket& socket) {
  beast::error_code error;
  const auto endpoint = socket.remote_endpoint(error);
  if (error) {
    return "?";
  }
  return endpoint.address().to_string() + ":" + std::to_string(endpoint.port());
}

} // namespace

HttpSession::HttpSession(tcp::socket&& socket, ServerContext& context)
    : stream_(std::move(socket)), context_(context), remote_(endpoint_text(stream_.socket())) {}

void HttpSession::run() {
  asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
}

void HttpSession::do_read() {
  parser_.emplace();
  parser_->header_limit(max_header_bytes);
  parser_->body_limit(max_body_bytes);
  stream_.expires_after(context_.options.http_timeout);
  http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read(beast::error_code error, std::size_t /*bytes*/) {
  if (error == http::error::end_of_stream) {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    return;
  }
  if (error) {
    if (error != beast::error::timeout && error != asio::error::operation_aborted) {
      spdlog::debug("http {}: read failed: {}", remote_, error.message());
    }
    if (error == http::error::header_limit || error == http::error::body_limit) {
      send_text(http::status::payload_too_large, "request too large\n", false);
    }
    return;
  }
  auto request = parser_->release();
  if (websocket::is_upgrade(request)) {
    handle_upgrade(std::move(request));
    return;
  }
  serve_file(request);
}

void HttpSession::handle_upgrade(http::request<http::string_body> request) {
  if (context_.sessions.full()) {
    spdlog::warn("http {}: WebSocket upgrade refused: {} clients connected", remote_,
                 context_.options.limits.max_clients);
    send_text(http::status::service_unavailable, "too many clients\n", false);
    return;
  }
  const UpgradeRequest upgrade{request.target(), request[http::field::authorization],
                               request[http::field::sec_websocket_protocol]};
  auto decision = decide_upgrade(upgrade, context_.tokens, context_.options.allow_anonymous_viewers);
  if (auto* refused = std::get_if<UpgradeRefused>(&decision)) {
    spdlog::warn("http {}: WebSocket upgrade refused ({}): {}", remote_, refused->http_status, refused->reason);
    send_text(static_cast<http::status>(refused->http_status), refused->reason + "\n", false,
              refused->http_status == 401);
    return;
  }
  auto& accepted = std::get<UpgradeAccepted>(decision);
  std::make_shared<WebSocketSession>(stream_.release_socket(), context_, std::move(accepted.identity),
                                     std::move(accepted.subprotocol), remote_)
      ->run(std::move(request));
}

void HttpSession::serve_file(const http::request<http::string_body>& request) {
  const bool keep_alive = request.keep_alive();
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    send_text(http::status::method_not_allowed, "only GET and HEAD are served\n", keep_alive);
    return;
  }
  if (!context_.files) {
    send_text(http::status::not_found, "no HMI directory configured (--hmi-dir)\n", keep_alive);
    return;
  }
  const auto result = context_.files->resolve(request.target());
  if (const auto* forbidden = std::get_if<StaticFileResolver::Forbidden>(&result)) {
    spdlog::warn("http {}: {} refused: {}", remote_, std::string(request.target().substr(0, 256)), forbidden->reason);
    send_text(http::status::forbidden, "forbidden\n", keep_alive);
    return;
  }
  if (std::holds_alternative<StaticFileResolver::NotFound>(result)) {
    send_text(http::status::not_found, "not found\n", keep_alive);
    return;
  }
  const auto& found = std::get<StaticFileResolver::Found>(result);
  http::file_body::value_type body;
  beast::error_code error;
  body.open(found.path.c_str(), beast::file_mode::scan, error);
  if (error) {
    send_text(http::status::not_found, "not found\n", keep_alive);
    return;
  }
  const auto size = body.size();
  const bool is_html = found.mime_type.starts_with("text/html");
  const auto set_headers = [&](auto& response) {
    response.set(http::field::server, "cdpr-gateway");
    response.set(http::field::content_type, found.mime_type);
    response.set("X-Content-Type-Options", "nosniff");
    response.set(http::field::cache_control, is_html ? "no-cache" : "public, max-age=3600");
    response.content_length(size);
    response.keep_alive(keep_alive);
  };
  if (request.method() == http::verb::head) {
    auto response = std::make_shared<http::response<http::empty_body>>(http::status::ok, request.version());
    set_headers(*response);
    send(std::move(response));
    return;
  }
  auto response = std::make_shared<http::response<http::file_body>>(
      std::piecewise_construct, std::make_tuple(std::move(body)), std::make_tuple(http::status::ok, request.version()));
  set_headers(*response);
  send(std::move(response));
}

void HttpSession::send_text(http::status status, std::string body, bool keep_alive, bool www_authenticate) {
  auto response = std::make_shared<http::response<http::string_body>>(status, 11);
  response->set(http::field::server, "cdpr-gateway");
  response->set(http::field::content_type, "text/plain; charset=utf-8");
  if (www_authenticate) {
    response->set(http::field::www_authenticate, "Bearer");
  }
  response->keep_alive(keep_alive);
  response->body() = std::move(body);
  response->prepare_payload();
  send(std::move(response));
}

template <typename Response>
void HttpSession::send(std::shared_ptr<Response> response) {
  stream_.expires_after(context_.options.http_timeout);
  http::async_write(stream_, *response,
                    [self = shared_from_this(), response](beast::error_code error, std::size_t /*bytes*/) {
                      if (error) {
                        return;
                      }
                      if (!response->keep_alive()) {
                        beast::error_code ignored;
                        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                        return;
                      }
                      self->do_read();
                    });
}

} // namespace cdpr::gateway
