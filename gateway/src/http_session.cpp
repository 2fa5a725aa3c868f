#include "http_session.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "cdpr/gateway/handshake_policy.hpp"
#include "websocket_session.hpp"

namespace cdpr::gateway {

using namespace net_detail;

namespace {

constexpr std::uint32_t max_header_bytes = 8 * 1024;
constexpr std::uint64_t max_body_bytes = 8 * 1024; // the gateway takes no uploads over HTTP
constexpr std::string_view session_cookie_name = "cdpr_session";
constexpr std::string_view session_path = "/api/session";

HttpStream make_stream(tcp::socket&& socket, ServerContext& context) {
  if (context.tls) {
    return HttpStream(std::in_place_type<tls_stream>, std::move(socket), *context.tls);
  }
  return HttpStream(std::in_place_type<beast::tcp_stream>, std::move(socket));
}

tcp::socket& socket_of(HttpStream& stream) {
  return std::visit([](auto& s) -> tcp::socket& { return beast::get_lowest_layer(s).socket(); }, stream);
}

std::string path_of(std::string_view target) { return std::string(target.substr(0, target.find('?'))); }

} // namespace

HttpSession::HttpSession(tcp::socket&& socket, ServerContext& context)
    : stream_(make_stream(std::move(socket), context)), executor_(socket_of(stream_).get_executor()),
      context_(context), id_(context.next_http_id.fetch_add(1)), read_timer_(executor_) {
  beast::error_code error;
  const auto endpoint = socket_of(stream_).remote_endpoint(error);
  if (error) {
    remote_ = remote_ip_ = "?";
  } else {
    remote_ip_ = endpoint.address().to_string();
    remote_ = remote_ip_ + ":" + std::to_string(endpoint.port());
  }
}

HttpSession::~HttpSession() { context_.http_connections.remove(id_); }

std::string HttpSession::remote_text() const { return remote_; }

void HttpSession::expires_after(std::chrono::steady_clock::duration timeout) {
  std::visit([&](auto& s) { beast::get_lowest_layer(s).expires_after(timeout); }, stream_);
}

void HttpSession::shutdown_send() {
  beast::error_code ignored;
  socket_of(stream_).shutdown(tcp::socket::shutdown_send, ignored);
}

void HttpSession::close_connection() {
  if (closing_) {
    return;
  }
  closing_ = true;
  auto* tls = std::get_if<tls_stream>(&stream_);
  if (tls == nullptr) {
    shutdown_send();
    return;
  }
  // close_notify, then the client's; a client that does not answer in time is cut off.
  expires_after(tls_shutdown_timeout);
  tls->async_shutdown([self = shared_from_this()](beast::error_code error) {
    if (error && error != asio::error::eof && error != ssl::error::stream_truncated) {
      spdlog::debug("https {}: TLS shutdown ended: {}", self->remote_, error.message());
    }
    beast::error_code ignored;
    socket_of(self->stream_).close(ignored);
  });
}

void HttpSession::shut_down() {
  asio::post(executor_, [self = shared_from_this()] {
    self->stopping_ = true;
    if (self->reading_ && !self->upgraded_) {
      beast::error_code ignored;
      socket_of(self->stream_).cancel(ignored); // on_read ends the connection
    }
  });
}

void HttpSession::run() {
  auto self = shared_from_this();
  context_.http_connections.add(id_, self);
  asio::dispatch(executor_, [self] {
    if (auto* tls = std::get_if<tls_stream>(&self->stream_)) {
      self->expires_after(self->context_.options.http_timeout);
      tls->async_handshake(ssl::stream_base::server,
                           beast::bind_front_handler(&HttpSession::on_handshake, self->shared_from_this()));
    } else {
      self->do_read();
    }
  });
}

void HttpSession::on_handshake(beast::error_code error) {
  if (error) {
    // Plain HTTP to the TLS port, an untrusted or missing client certificate, an old TLS version.
    spdlog::warn("https {}: TLS handshake refused: {}", remote_, error.message());
    context_.audit_event("tls.handshake", false, error.message(), nullptr, remote_);
    return;
  }
  do_read();
}

void HttpSession::do_read() {
  if (stopping_) {
    close_connection();
    return;
  }
  parser_.emplace();
  parser_->header_limit(max_header_bytes);
  parser_->body_limit(max_body_bytes);
  // Our own timer rather than the stream's: a stream timeout closes the socket at once, this one
  // lets the connection end in order (close_notify).
  std::visit([](auto& s) { beast::get_lowest_layer(s).expires_never(); }, stream_);
  read_timed_out_ = false;
  read_timer_.expires_after(context_.options.http_timeout);
  read_timer_.async_wait([weak = weak_from_this()](beast::error_code error) {
    if (error) {
      return;
    }
    if (const auto self = weak.lock(); self && self->reading_) {
      self->read_timed_out_ = true;
      beast::error_code ignored;
      socket_of(self->stream_).cancel(ignored);
    }
  });
  reading_ = true;
  std::visit(
      [&](auto& s) {
        http::async_read(s, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
      },
      stream_);
}

void HttpSession::on_read(beast::error_code error, std::size_t /*bytes*/) {
  reading_ = false;
  read_timer_.cancel();
  if (error == http::error::end_of_stream) {
    close_connection();
    return;
  }
  if (error) {
    if (error == asio::error::operation_aborted && (read_timed_out_ || stopping_)) {
      spdlog::debug("http {}: {}: closing", remote_, stopping_ ? "gateway stopping" : "no request in time");
      close_connection();
      return;
    }
    if (error != asio::error::operation_aborted) {
      spdlog::debug("http {}: read failed: {}", remote_, error.message());
    }
    if (error == http::error::header_limit || error == http::error::body_limit) {
      send_text(http::status::payload_too_large, "request too large\n", false);
      return;
    }
    if (error.category() == http::make_error_code(http::error::bad_target).category()) {
      close_connection(); // a malformed request: the transport itself is fine
    }
    return;
  }
  auto request = parser_->release();
  if (websocket::is_upgrade(request)) {
    handle_upgrade(std::move(request));
    return;
  }
  if (path_of(request.target()) == session_path) {
    handle_session_api(request);
    return;
  }
  serve_file(request);
}

bool HttpSession::origin_ok(const Request& request) const {
  return origin_allowed(request[http::field::origin], request[http::field::host], context_.tls != nullptr,
                        context_.options.allowed_origins);
}

std::optional<std::string> HttpSession::session_cookie(const Request& request) const {
  return cookie_value(request[http::field::cookie], session_cookie_name);
}

void HttpSession::handle_upgrade(Request request) {
  const auto now = LoginThrottle::Clock::now();
  if (!origin_ok(request)) {
    const std::string reason = "origin '" + std::string(request[http::field::origin].substr(0, 128)) + "' not allowed";
    spdlog::warn("http {}: WebSocket upgrade refused (403): {}", remote_, reason);
    context_.audit_event("websocket.connect", false, reason, nullptr, remote_);
    send_text(http::status::forbidden, reason + " (--allowed-origin)\n", false);
    return;
  }
  if (context_.sessions.full()) {
    spdlog::warn("http {}: WebSocket upgrade refused: {} clients connected", remote_,
                 context_.options.limits.max_clients);
    send_text(http::status::service_unavailable, "too many clients\n", false);
    return;
  }
  if (!context_.login_throttle.allowed(remote_ip_, now)) {
    spdlog::warn("http {}: WebSocket upgrade refused (429): too many failed logins from {}", remote_, remote_ip_);
    context_.audit_event("websocket.connect", false, "too many failed logins from " + remote_ip_, nullptr, remote_);
    send_too_many_attempts(false);
    return;
  }
  UpgradeRequest upgrade{request.target(), request[http::field::authorization],
                         request[http::field::sec_websocket_protocol]};
  const auto cookie = session_cookie(request);
  if (cookie && !cookie->empty()) {
    upgrade.session = context_.logins.find(*cookie, now);
    upgrade.session_cookie_stale = !upgrade.session;
  }
  auto decision = decide_upgrade(upgrade, *context_.tokens(), context_.options.allow_anonymous_viewers);
  if (auto* refused = std::get_if<UpgradeRefused>(&decision)) {
    if (refused->failed_login) {
      context_.login_throttle.record_failure(remote_ip_, now);
    }
    spdlog::warn("http {}: WebSocket upgrade refused ({}): {}", remote_, refused->http_status, refused->reason);
    context_.audit_event("websocket.connect", false, refused->reason, nullptr, remote_);
    send_text(static_cast<http::status>(refused->http_status), refused->reason + "\n", false,
              refused->http_status == 401);
    return;
  }
  auto& accepted = std::get<UpgradeAccepted>(decision);
  upgraded_ = true; // the stream moves to the WebSocket session, which ends it from now on
  read_timer_.cancel();
  context_.http_connections.remove(id_);
  WebSocketSession::Credential credential;
  if (!accepted.token.empty()) {
    credential = WebSocketSession::Credential{WebSocketSession::Credential::Kind::token, std::move(accepted.token)};
  } else if (upgrade.session) {
    credential = WebSocketSession::Credential{WebSocketSession::Credential::Kind::login_session, *cookie};
  }
  std::make_shared<WebSocketSession>(std::move(stream_), context_, std::move(accepted.identity),
                                     std::move(accepted.subprotocol), remote_, std::move(credential))
      ->run(std::move(request));
}

void HttpSession::handle_session_api(const Request& request) {
  const bool keep_alive = request.keep_alive();
  const auto now = LoginSessions::Clock::now();
  const bool changes_state = request.method() != http::verb::get && request.method() != http::verb::head;
  if (changes_state && !origin_ok(request)) {
    const std::string reason = "origin '" + std::string(request[http::field::origin].substr(0, 128)) + "' not allowed";
    spdlog::warn("http {}: {} {} refused (403): {}", remote_, std::string(request.method_string()),
                 std::string(session_path), reason);
    context_.audit_event("login", false, reason, nullptr, remote_);
    send_text(http::status::forbidden, reason + "\n", keep_alive);
    return;
  }
  const auto lifetime = context_.logins.lifetime().count();
  const auto identity_json = [&](const Identity& identity, long long lifetime_s) {
    return nlohmann::json{{"role", to_string(identity.role)}, {"name", identity.name}, {"lifetime_s", lifetime_s}, {"session", true}}
        .dump();
  };
  switch (request.method()) {
  case http::verb::post: {
    if (!context_.login_throttle.allowed(remote_ip_, now)) {
      context_.audit_event("login", false, "too many failed logins from " + remote_ip_, nullptr, remote_);
      send_too_many_attempts(keep_alive);
      return;
    }
    const auto token = bearer_token(request[http::field::authorization]);
    const auto identity = token ? context_.tokens()->authenticate(*token) : std::nullopt;
    if (!identity) {
      context_.login_throttle.record_failure(remote_ip_, now);
      const std::string reason = token ? "invalid token" : "expected 'Authorization: Bearer <token>'";
      spdlog::warn("http {}: login refused: {}", remote_, reason);
      context_.audit_event("login", false, reason, nullptr, remote_);
      send_json(http::status::unauthorized, nlohmann::json{{"error", reason}}.dump(), keep_alive);
      return;
    }
    const std::string id = context_.logins.create(*identity, *token, now);
    spdlog::info("http {}: login of '{}' as {}", remote_, identity->name, to_string(identity->role));
    context_.audit_event("login", true, {}, &*identity, remote_);
    std::string cookie = std::string(session_cookie_name) + "=" + id + "; Path=/; HttpOnly; SameSite=Strict; Max-Age=" +
                         std::to_string(lifetime);
    if (context_.tls) {
      cookie += "; Secure";
    }
    send_json(http::status::ok, identity_json(*identity, lifetime), keep_alive, std::move(cookie));
    return;
  }
  case http::verb::get:
  case http::verb::head: {
    const auto cookie = session_cookie(request);
    const auto identity = cookie ? context_.logins.find(*cookie, now) : std::nullopt;
    if (!identity) {
      // 200, not 401: a page asking after a reload logs no console error when it has to log in.
      send_json(http::status::ok, R"({"session":false})", keep_alive);
      return;
    }
    send_json(http::status::ok, identity_json(*identity, lifetime), keep_alive);
    return;
  }
  case http::verb::delete_: {
    const auto cookie = session_cookie(request);
    const auto identity = cookie ? context_.logins.find(*cookie, now) : std::nullopt;
    const bool ended = cookie && context_.logins.revoke(*cookie);
    context_.audit_event("logout", identity.has_value(), identity ? "" : "no live login session",
                         identity ? &*identity : nullptr, remote_);
    if (ended) {
      // The session's open WebSockets end with it ("access revoked"), as after a token reload.
      for (const auto& session : context_.sessions.sessions()) {
        session->revalidate();
      }
    }
    std::string clear = std::string(session_cookie_name) + "=; Path=/; HttpOnly; SameSite=Strict; Max-Age=0";
    if (context_.tls) {
      clear += "; Secure";
    }
    send_json(http::status::ok, R"({"logged_out":true})", keep_alive, std::move(clear));
    return;
  }
  default:
    send_text(http::status::method_not_allowed, "POST, GET or DELETE " + std::string(session_path) + "\n", keep_alive);
    return;
  }
}

void HttpSession::serve_file(const Request& request) {
  const bool keep_alive = request.keep_alive();
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    if (!origin_ok(request)) {
      send_text(http::status::forbidden,
                "origin '" + std::string(request[http::field::origin].substr(0, 128)) + "' not allowed\n", keep_alive);
      return;
    }
    send_text(http::status::method_not_allowed, "only GET and HEAD are served\n", keep_alive);
    return;
  }
  if (!context_.files) {
    send_text(http::status::not_found, "no HMI directory configured (--hmi-dir)\n", keep_alive);
    return;
  }
  const auto result = context_.files->resolve(request.target());
  if (const auto* forbidden = std::get_if<StaticFileResolver::Forbidden>(&result)) {
    spdlog::warn("http {}: {} refused: {}", remote_, path_of(request.target().substr(0, 256)), forbidden->reason);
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
    // The first page load may carry ?token= (the HMI removes it at once): never pass it on.
    response.set("Referrer-Policy", "no-referrer");
    response.set("X-Frame-Options", "DENY");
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

void HttpSession::send_json(http::status status, std::string body, bool keep_alive, std::string set_cookie) {
  auto response = std::make_shared<http::response<http::string_body>>(status, 11);
  response->set(http::field::server, "cdpr-gateway");
  response->set(http::field::content_type, "application/json");
  response->set(http::field::cache_control, "no-store");
  if (!set_cookie.empty()) {
    response->set(http::field::set_cookie, set_cookie);
  }
  response->keep_alive(keep_alive);
  response->body() = std::move(body);
  response->prepare_payload();
  send(std::move(response));
}

void HttpSession::send_too_many_attempts(bool keep_alive) {
  const double retry = context_.login_throttle.retry_after_s(remote_ip_, LoginThrottle::Clock::now()); // [s]
  auto response = std::make_shared<http::response<http::string_body>>(http::status::too_many_requests, 11);
  response->set(http::field::server, "cdpr-gateway");
  response->set(http::field::content_type, "text/plain; charset=utf-8");
  response->set(http::field::retry_after, std::to_string(static_cast<long long>(std::max(1.0, retry))));
  response->keep_alive(keep_alive);
  response->body() = "too many failed logins from " + remote_ip_ + ": try again later\n";
  response->prepare_payload();
  send(std::move(response));
}

template <typename Response>
void HttpSession::send(std::shared_ptr<Response> response) {
  expires_after(context_.options.http_timeout);
  std::visit(
      [&](auto& s) {
        http::async_write(s, *response,
                          [self = shared_from_this(), response](beast::error_code error, std::size_t /*bytes*/) {
                            if (error) {
                              return;
                            }
                            if (!response->keep_alive() || self->stopping_) {
                              self->close_connection();
                              return;
                            }
                            self->do_read();
                          });
      },
      stream_);
}

} // namespace cdpr::gateway
