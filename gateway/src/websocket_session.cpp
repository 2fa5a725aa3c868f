#include "websocket_session.hpp"

#include <google/protobuf/descriptor.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <utility>

namespace cdpr::gateway {

using namespace net_detail;

namespace {

std::uint64_t wall_clock_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

template <typename Message>
std::optional<OperatorCommandPayload> decode(std::span<const std::uint8_t> bytes) {
  Message message;
  if (!message.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return std::nullopt;
  }
  return OperatorCommandPayload{std::move(message)};
}

std::optional<OperatorCommandPayload> decode_command(ClientTopic topic, std::span<const std::uint8_t> bytes) {
  switch (topic) {
  case ClientTopic::teleop:
    return decode<hmi::TeleopInput>(bytes);
  case ClientTopic::magnets:
    return decode<hmi::MagnetCommand>(bytes);
  case ClientTopic::program:
    return decode<hmi::ProgramCommand>(bytes);
  case ClientTopic::safety:
    return decode<hmi::SafetyCommand>(bytes);
  case ClientTopic::io:
    return decode<hmi::IoCommand>(bytes);
  case ClientTopic::calibration:
    return decode<hmi::CalibrationCommand>(bytes);
  }
  return std::nullopt;
}

std::string_view topic_name(ClientTopic topic) {
  for (const auto& info : client_topics()) {
    if (info.topic == topic) {
      return info.name;
    }
  }
  return "?";
}

std::uint64_t stamp_of(ServerChannel channel, const google::protobuf::Message* message) {
  if (message == nullptr) {
    return wall_clock_ns();
  }
  switch (channel) {
  case ServerChannel::geometry:
    return static_cast<const hmi::CellGeometry*>(message)->stamp_ns();
  case ServerChannel::program:
    return static_cast<const hmi::ProgramText*>(message)->stamp_ns();
  default:
    return wall_clock_ns();
  }
}

} // namespace

namespace {

// The connection's timeouts: `handshake` bounds the opening handshake and, later, the close
// handshake (with the TLS shutdown after it); an idle client is pinged after 15 s, dropped after 30 s.
websocket::stream_base::timeout session_timeouts(std::chrono::steady_clock::duration handshake) {
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = handshake;
  timeouts.idle_timeout = std::chrono::seconds(30);
  timeouts.keep_alive_pings = true;
  return timeouts;
}

WebSocketSession::Stream make_ws(HttpStream&& stream) {
  return std::visit(
      [](auto& next) -> WebSocketSession::Stream {
        using Next = std::decay_t<decltype(next)>;
        return WebSocketSession::Stream(std::in_place_type<websocket::stream<Next>>, std::move(next));
      },
      stream);
}

} // namespace

WebSocketSession::WebSocketSession(HttpStream&& stream, ServerContext& context, Identity identity,
                                   std::string subprotocol, std::string remote, Credential credential)
    : ws_(make_ws(std::move(stream))),
      executor_(std::visit([](auto& ws) { return asio::any_io_executor(ws.get_executor()); }, ws_)),
      context_(context),
      issuer_{context.next_session_id.fetch_add(1), std::move(identity), remote}, subprotocol_(std::move(subprotocol)),
      remote_(std::move(remote)), credential_(std::move(credential)), session_expiry_(executor_),
      message_bucket_(context.options.limits.message_burst, context.options.limits.message_rate,
                      TokenBucket::Clock::now()),
      byte_bucket_(context.options.limits.byte_burst, context.options.limits.byte_rate, TokenBucket::Clock::now()) {}

WebSocketSession::~WebSocketSession() { finish(); }

void WebSocketSession::run(http::request<http::string_body> request) {
  std::visit([&](auto& ws) { run_on(ws, std::move(request)); }, ws_);
}

template <typename Ws>
void WebSocketSession::run_on(Ws& ws, http::request<http::string_body> request) {
  beast::get_lowest_layer(ws).expires_never(); // the websocket stream has its own timeouts
  ws.set_option(session_timeouts(context_.options.http_timeout));
  ws.set_option(websocket::stream_base::decorator([protocol = subprotocol_](websocket::response_type& response) {
    response.set(http::field::server, "cdpr-gateway");
    response.set(http::field::sec_websocket_protocol, protocol);
  }));
  ws.read_message_max(std::max(context_.options.limits.max_binary_message_bytes,
                                context_.options.limits.max_text_message_bytes));
  ws.auto_fragment(false);
  ws.async_accept(request, beast::bind_front_handler(&WebSocketSession::on_accept, shared_from_this()));
}

void WebSocketSession::on_accept(beast::error_code error) {
  if (error) {
    spdlog::warn("client {}: WebSocket handshake failed: {}", remote_, error.message());
    return;
  }
  if (!context_.sessions.add(id(), shared_from_this())) {
    spdlog::warn("client {}: refused, {} clients connected already", remote_, context_.options.limits.max_clients);
    open_ = true;
    close_with(websocket::close_code::try_again_later, "too many clients");
    return;
  }
  open_ = true;
  spdlog::info("client {} connected: session {}, '{}' as {}{}, subprotocol {}", remote_, id(),
               issuer_.identity.name, to_string(issuer_.identity.role),
               issuer_.identity.authenticated ? "" : " (anonymous)", subprotocol_);
  context_.audit_event("websocket.connect", true, {}, &issuer_.identity, remote_, id());
  if (credential_.kind == Credential::Kind::login_session) {
    watch_session_expiry();
  }
  send_text(foxglove::encode_server_info(context_.options.server_name, {"clientPublish"}, {"protobuf"},
                                         std::to_string(id())));
  send_text(context_.advertise_message);
  do_read();
}

void WebSocketSession::watch_session_expiry() {
  const auto expiry = context_.logins.expiry(credential_.value, LoginSessions::Clock::now());
  if (!expiry) {
    on_session_expiry(); // it ended between the upgrade and now
    return;
  }
  session_expiry_.expires_at(*expiry);
  session_expiry_.async_wait([weak = weak_from_this()](beast::error_code error) {
    if (error) {
      return; // the connection ended first
    }
    if (const auto self = weak.lock()) {
      self->on_session_expiry();
    }
  });
}

void WebSocketSession::on_session_expiry() {
  if (closing_ || finished_) {
    return;
  }
  if (context_.logins.expiry(credential_.value, LoginSessions::Clock::now())) {
    watch_session_expiry(); // the timer woke early
    return;
  }
  spdlog::info("client {} (session {}, '{}' as {}): login session expired", remote_, id(), issuer_.identity.name,
               to_string(issuer_.identity.role));
  context_.audit_event("session.expired", true,
                       "login session ended after " + std::to_string(context_.logins.lifetime().count()) + " s",
                       &issuer_.identity, remote_, id());
  close_with(websocket::close_code::policy_error, "session expired");
}

void WebSocketSession::do_read() {
  std::visit(
      [&](auto& ws) { ws.async_read(buffer_, beast::bind_front_handler(&WebSocketSession::on_read, shared_from_this())); },
      ws_);
}

void WebSocketSession::on_read(beast::error_code error, std::size_t bytes) {
  if (error) {
    if (error == websocket::error::closed) {
      spdlog::info("client {} (session {}) closed the connection", remote_, id());
    } else if (error == websocket::error::buffer_overflow) {
      spdlog::warn("client {} (session {}) closed: message larger than {} bytes", remote_, id(),
                   std::visit([](auto& ws) { return ws.read_message_max(); }, ws_));
    } else if (error != asio::error::operation_aborted) {
      spdlog::info("client {} (session {}) disconnected: {}", remote_, id(), error.message());
    }
    finish();
    return;
  }
  if (closing_) {
    buffer_.consume(bytes);
    do_read(); // keep reading until the peer answers our close frame
    return;
  }
  const auto data = buffer_.cdata();
  if (std::visit([](auto& ws) { return ws.got_text(); }, ws_)) {
    handle_text(std::string_view(static_cast<const char*>(data.data()), data.size()));
  } else {
    handle_binary(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data.data()), data.size()));
  }
  buffer_.consume(buffer_.size());
  do_read();
}

bool WebSocketSession::within_rate(std::size_t bytes) {
  const auto now = TokenBucket::Clock::now();
  if (!message_bucket_.try_consume(1.0, now) || !byte_bucket_.try_consume(static_cast<double>(bytes), now)) {
    close_with(websocket::close_code::policy_error, "rate limit exceeded");
    return false;
  }
  return true;
}

void WebSocketSession::handle_text(std::string_view text) {
  if (text.size() > context_.options.limits.max_text_message_bytes) {
    close_with(websocket::close_code::too_big, "text message of " + std::to_string(text.size()) +
                                                   " bytes exceeds " +
                                                   std::to_string(context_.options.limits.max_text_message_bytes));
    return;
  }
  if (!within_rate(text.size())) {
    return;
  }
  std::visit(
      [&](const auto& message) {
        using T = std::decay_t<decltype(message)>;
        if constexpr (std::is_same_v<T, foxglove::Subscribe>) {
          handle_subscribe(message);
        } else if constexpr (std::is_same_v<T, foxglove::Unsubscribe>) {
          handle_unsubscribe(message);
        } else if constexpr (std::is_same_v<T, foxglove::ClientAdvertise>) {
          handle_client_advertise(message);
        } else if constexpr (std::is_same_v<T, foxglove::ClientUnadvertise>) {
          handle_client_unadvertise(message);
        } else if constexpr (std::is_same_v<T, foxglove::UnsupportedOperation>) {
          send_status(foxglove::StatusLevel::error,
                      "operation '" + message.op + "' is not supported (capability not advertised)");
        } else {
          static_assert(std::is_same_v<T, foxglove::ProtocolError>);
          close_with(websocket::close_code::policy_error, message.reason);
        }
      },
      foxglove::parse_client_text(text));
}

void WebSocketSession::handle_subscribe(const foxglove::Subscribe& subscribe) {
  for (const auto& subscription : subscribe.subscriptions) {
    const auto channel = find_server_channel(subscription.channel_id);
    if (!channel) {
      close_with(websocket::close_code::policy_error,
                 "subscribe: unknown channel id " + std::to_string(subscription.channel_id));
      return;
    }
    if (subscriptions_.contains(subscription.id)) {
      send_status(foxglove::StatusLevel::error,
                  "subscribe: subscription id " + std::to_string(subscription.id) + " is already in use");
      continue;
    }
    if (subscription_of_.contains(*channel)) {
      send_status(foxglove::StatusLevel::error, "subscribe: already subscribed to channel " +
                                                    std::to_string(subscription.channel_id));
      continue;
    }
    subscriptions_.emplace(subscription.id, *channel);
    subscription_of_.emplace(*channel, subscription.id);
    send_initial_value(*channel);
  }
}

void WebSocketSession::handle_unsubscribe(const foxglove::Unsubscribe& unsubscribe) {
  for (const auto subscription_id : unsubscribe.subscription_ids) {
    const auto it = subscriptions_.find(subscription_id);
    if (it == subscriptions_.end()) {
      send_status(foxglove::StatusLevel::warning,
                  "unsubscribe: no subscription with id " + std::to_string(subscription_id));
      continue;
    }
    subscription_of_.erase(it->second);
    subscriptions_.erase(it);
  }
}

void WebSocketSession::handle_client_advertise(const foxglove::ClientAdvertise& advertise) {
  for (const auto& channel : advertise.channels) {
    if (client_channels_.contains(channel.id)) {
      send_status(foxglove::StatusLevel::error,
                  "advertise: client channel id " + std::to_string(channel.id) + " is already advertised");
      continue;
    }
    const auto topic = find_client_topic(channel.topic);
    if (!topic) {
      send_status(foxglove::StatusLevel::error, "advertise: clients cannot publish on '" +
                                                    channel.topic.substr(0, 128) +
                                                    "'; topics: /operator/teleop, /operator/magnets, "
                                                    "/operator/program, /operator/safety, /operator/io");
      continue;
    }
    if (channel.encoding != "protobuf") {
      send_status(foxglove::StatusLevel::error, "advertise: " + channel.topic + " needs encoding 'protobuf', got '" +
                                                    channel.encoding.substr(0, 64) + "'");
      continue;
    }
    if (channel.schema_name != topic->descriptor->full_name()) {
      send_status(foxglove::StatusLevel::error, "advertise: " + channel.topic + " needs schemaName '" +
                                                    topic->descriptor->full_name() + "', got '" +
                                                    channel.schema_name.substr(0, 128) + "'");
      continue;
    }
    client_channels_.emplace(channel.id, topic->topic);
  }
}

void WebSocketSession::handle_client_unadvertise(const foxglove::ClientUnadvertise& unadvertise) {
  for (const auto channel_id : unadvertise.channel_ids) {
    if (client_channels_.erase(channel_id) == 0) {
      send_status(foxglove::StatusLevel::warning,
                  "unadvertise: no client channel with id " + std::to_string(channel_id));
    }
  }
}

void WebSocketSession::handle_binary(std::span<const std::uint8_t> frame) {
  if (!within_rate(frame.size())) {
    return;
  }
  const auto message = foxglove::parse_client_binary(frame);
  if (const auto* error = std::get_if<foxglove::ProtocolError>(&message)) {
    close_with(websocket::close_code::unknown_data, error->reason);
    return;
  }
  const auto& data = std::get<foxglove::ClientMessageData>(message);
  const auto it = client_channels_.find(data.channel_id);
  if (it == client_channels_.end()) {
    close_with(websocket::close_code::policy_error,
               "message on unknown client channel " + std::to_string(data.channel_id));
    return;
  }
  handle_client_message(it->second, data.payload);
}

void WebSocketSession::handle_client_message(ClientTopic topic, std::span<const std::uint8_t> payload) {
  auto command = decode_command(topic, payload);
  if (!command) {
    close_with(websocket::close_code::unknown_data, "bad protobuf on " + std::string(topic_name(topic)));
    return;
  }
  const auto outcome = context_.router.route(issuer_, std::move(*command), CommandRouter::Clock::now());
  if (!outcome.forwarded) {
    spdlog::warn("client {} (session {}, '{}' as {}): {} refused: {}", remote_, id(), issuer_.identity.name,
                 to_string(issuer_.identity.role), topic_name(topic), outcome.refusal);
    send_status(foxglove::StatusLevel::error, std::string(topic_name(topic)) + " refused: " + outcome.refusal);
  } else if (topic != ClientTopic::teleop) {
    spdlog::info("session {} ('{}'): {} forwarded", id(), issuer_.identity.name, topic_name(topic));
  }
  if (outcome.lease_changed) {
    context_.broadcast_session_state();
  }
}

void WebSocketSession::send_initial_value(ServerChannel channel) {
  switch (channel) {
  case ServerChannel::geometry: {
    const auto latest = context_.hub.geometry();
    if (latest.value) {
      send_channel_message(channel, std::make_shared<const std::string>(latest.value->SerializeAsString()),
                           stamp_of(channel, latest.value.get()));
    }
    break;
  }
  case ServerChannel::program: {
    const auto latest = context_.hub.program();
    if (latest.value) {
      send_channel_message(channel, std::make_shared<const std::string>(latest.value->SerializeAsString()),
                           stamp_of(channel, latest.value.get()));
    }
    break;
  }
  case ServerChannel::session:
    send_session_state();
    break;
  case ServerChannel::snapshot:
  case ServerChannel::parts:
  case ServerChannel::transforms:
  case ServerChannel::scene:
  case ServerChannel::pose_estimate:
  case ServerChannel::pose_setpoint:
  case ServerChannel::safety:
  case ServerChannel::motion:
  case ServerChannel::log:
    break; // the next fan-out tick delivers them
  }
}

void WebSocketSession::send_session_state() {
  if (!subscription_of_.contains(ServerChannel::session)) {
    return;
  }
  const auto lease = context_.router.lease();
  hmi::SessionState state;
  const std::uint64_t now = wall_clock_ns();
  state.set_stamp_ns(now);
  state.set_session_id(id());
  switch (issuer_.identity.role) {
  case Role::viewer:
    state.set_role(hmi::ROLE_VIEWER);
    break;
  case Role::operator_:
    state.set_role(hmi::ROLE_OPERATOR);
    break;
  case Role::maintainer:
    state.set_role(hmi::ROLE_MAINTAINER);
    break;
  }
  state.set_user_name(issuer_.identity.name);
  state.set_authenticated(issuer_.identity.authenticated);
  state.set_lease_held(lease.held);
  state.set_lease_held_by_you(lease.held && lease.holder_session_id == id());
  state.set_lease_holder(lease.holder_name);
  send_channel_message(ServerChannel::session, std::make_shared<const std::string>(state.SerializeAsString()), now);
}

void WebSocketSession::deliver(ServerChannel channel, std::shared_ptr<const std::string> payload,
                               std::uint64_t log_time_ns) {
  asio::post(executor_, [self = shared_from_this(), channel, payload = std::move(payload), log_time_ns]() mutable {
    self->send_channel_message(channel, std::move(payload), log_time_ns);
  });
}

void WebSocketSession::notify_session_state() {
  asio::post(executor_, [self = shared_from_this()] { self->send_session_state(); });
}

void WebSocketSession::shut_down() {
  asio::post(executor_, [self = shared_from_this()] {
    self->close_with(websocket::close_code::going_away, "gateway shutting down");
  });
}

void WebSocketSession::revalidate() {
  asio::post(executor_, [self = shared_from_this()] {
    const auto& identity = self->issuer_.identity;
    bool valid = true;
    switch (self->credential_.kind) {
    case Credential::Kind::none:
      break;
    case Credential::Kind::token: {
      const auto now_grants = self->context_.tokens()->authenticate(self->credential_.value);
      valid = now_grants && now_grants->name == identity.name && now_grants->role == identity.role;
      break;
    }
    case Credential::Kind::login_session:
      valid = self->context_.logins.find(self->credential_.value, LoginSessions::Clock::now()).has_value();
      break;
    }
    if (!valid) {
      self->context_.audit_event("access.revoked", true, "token withdrawn or session ended", &identity, self->remote_,
                                 self->id());
      self->close_with(websocket::close_code::policy_error, "access revoked");
    }
  });
}

void WebSocketSession::abort() {
  asio::post(executor_, [self = shared_from_this()] { self->drop("gateway shutting down"); });
}

void WebSocketSession::send_channel_message(ServerChannel channel, std::shared_ptr<const std::string> payload,
                                            std::uint64_t log_time_ns) {
  const auto it = subscription_of_.find(channel);
  if (it == subscription_of_.end()) {
    return;
  }
  OutgoingFrame frame;
  frame.binary = true;
  frame.header = foxglove::encode_message_data_header(it->second, log_time_ns);
  frame.header_size = frame.header.size();
  frame.body = std::move(payload);
  enqueue(std::move(frame));
}

void WebSocketSession::send_text(std::string text) {
  OutgoingFrame frame;
  frame.body = std::make_shared<const std::string>(std::move(text));
  enqueue(std::move(frame));
}

void WebSocketSession::send_status(foxglove::StatusLevel level, std::string message) {
  send_text(foxglove::encode_status(level, message));
}

void WebSocketSession::enqueue(OutgoingFrame frame) {
  if (!open_ || closing_) {
    return;
  }
  // A single frame larger than the bound still goes out when nothing else is queued.
  if (queued_bytes_ > 0 && queued_bytes_ + frame.size() > context_.options.limits.max_send_queue_bytes) {
    drop("send queue over " + std::to_string(context_.options.limits.max_send_queue_bytes) +
         " bytes (client too slow)");
    return;
  }
  queued_bytes_ += frame.size();
  queue_.push_back(std::move(frame));
  if (!writing_) {
    do_write();
  }
}

void WebSocketSession::do_write() {
  if (queue_.empty()) {
    writing_ = false;
    if (pending_close_) {
      writing_ = true;
      std::visit(
          [&](auto& ws) {
            // Bounds the close handshake and, over TLS, the close_notify exchange after it.
            ws.set_option(session_timeouts(close_timeout));
            ws.async_close(*pending_close_, [self = shared_from_this()](beast::error_code error) {
              self->writing_ = false;
              if (error && error != asio::error::operation_aborted) {
                spdlog::debug("session {}: close handshake ended: {}", self->id(), error.message());
              }
            });
          },
          ws_);
      pending_close_.reset();
    }
    return;
  }
  writing_ = true;
  const OutgoingFrame& frame = queue_.front();
  const std::array<asio::const_buffer, 2> buffers{asio::buffer(frame.header.data(), frame.header_size),
                                                  asio::buffer(*frame.body)};
  std::visit(
      [&](auto& ws) {
        ws.binary(frame.binary);
        ws.async_write(buffers, beast::bind_front_handler(&WebSocketSession::on_write, shared_from_this()));
      },
      ws_);
}

void WebSocketSession::on_write(beast::error_code error, std::size_t /*bytes*/) {
  if (!queue_.empty()) {
    queued_bytes_ -= queue_.front().size();
    queue_.pop_front();
  }
  if (error) {
    writing_ = false;
    if (error != asio::error::operation_aborted) {
      drop("write failed: " + error.message());
    }
    return;
  }
  do_write();
}

void WebSocketSession::close_with(websocket::close_code code, std::string reason) {
  if (closing_ || !open_) {
    return;
  }
  closing_ = true;
  spdlog::warn("client {} (session {}, '{}'): closing with code {}: {}", remote_, id(), issuer_.identity.name,
               static_cast<int>(code), reason);
  // Only the frame in flight is finished; everything queued behind it is discarded.
  while (queue_.size() > (writing_ ? 1U : 0U)) {
    queued_bytes_ -= queue_.back().size();
    queue_.pop_back();
  }
  // Close reasons are limited to 123 bytes by RFC 6455.
  if (reason.size() > 123) {
    reason.resize(123);
  }
  pending_close_ = websocket::close_reason(code, reason);
  if (!writing_) {
    do_write();
  }
}

void WebSocketSession::drop(std::string_view reason) {
  if (finished_) {
    return;
  }
  spdlog::warn("client {} (session {}, '{}') dropped: {}", remote_, id(), issuer_.identity.name, reason);
  closing_ = true;
  pending_close_.reset();
  beast::error_code ignored;
  std::visit(
      [&](auto& ws) {
        beast::get_lowest_layer(ws).socket().shutdown(tcp::socket::shutdown_both, ignored);
        beast::get_lowest_layer(ws).close();
      },
      ws_);
  finish();
}

void WebSocketSession::finish() {
  if (finished_) {
    return;
  }
  finished_ = true;
  context_.sessions.remove(id());
  if (context_.router.on_session_closed(issuer_)) {
    context_.broadcast_session_state();
  }
}

} // namespace cdpr::gateway
