#include "foxglove_test_client.hpp"

#include <boost/beast/http.hpp>

namespace cdpr::gateway::testing {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = boost::beast::http;
namespace websocket = boost::beast::websocket;
using tcp = boost::asio::ip::tcp;

HttpReply http_request(std::uint16_t port, const HttpRequestOptions& options) {
  HttpReply reply;
  asio::io_context io;
  beast::tcp_stream stream(io);
  beast::error_code error;
  stream.socket().open(tcp::v4(), error);
  if (!options.local_address.empty()) {
    stream.socket().bind(tcp::endpoint(asio::ip::make_address(options.local_address), 0), error);
    if (error) {
      reply.error = "bind to " + options.local_address + " failed: " + error.message();
      return reply;
    }
  }
  stream.expires_after(options.timeout);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port), error);
  if (error) {
    reply.error = "connect failed: " + error.message();
    return reply;
  }
  http::request<http::string_body> request(http::string_to_verb(options.method), options.target, 11);
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (options.bearer) {
    request.set(http::field::authorization, "Bearer " + *options.bearer);
  }
  if (options.origin) {
    request.set(http::field::origin, *options.origin);
  }
  if (options.cookie) {
    request.set(http::field::cookie, *options.cookie);
  }
  request.keep_alive(false);
  request.prepare_payload();
  bool done = false;
  http::async_write(stream, request, [&](beast::error_code e, std::size_t) {
    error = e;
    done = true;
  });
  io.run();
  if (error) {
    reply.error = "write failed: " + error.message();
    return reply;
  }
  io.restart();
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::async_read(stream, buffer, response, [&](beast::error_code e, std::size_t) { error = e; });
  io.run();
  if (error) {
    reply.error = "read failed: " + error.message();
    return reply;
  }
  reply.status = response.result_int();
  reply.body = response.body();
  reply.set_cookie = std::string(response[http::field::set_cookie]);
  reply.retry_after = std::string(response[http::field::retry_after]);
  (void)done;
  return reply;
}

bool FoxgloveTestClient::run_until(const bool& done, std::chrono::milliseconds timeout) {
  io_.restart();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done && std::chrono::steady_clock::now() < deadline) {
    io_.run_one_until(deadline);
  }
  if (done) {
    return true;
  }
  beast::get_lowest_layer(*ws_).cancel();
  io_.restart();
  io_.run_for(std::chrono::seconds(1)); // completes the cancelled handler
  broken_ = true;
  return false;
}

FoxgloveTestClient::ConnectResult FoxgloveTestClient::connect(std::uint16_t port, const ConnectOptions& options) {
  ConnectResult result;
  std::unique_ptr<FoxgloveTestClient> client(new FoxgloveTestClient());
  client->ws_ = std::make_unique<websocket::stream<beast::tcp_stream>>(client->io_);
  auto& socket = beast::get_lowest_layer(*client->ws_).socket();
  beast::error_code error;
  socket.open(tcp::v4(), error);
  if (options.receive_buffer_bytes > 0) {
    socket.set_option(asio::socket_base::receive_buffer_size(options.receive_buffer_bytes), error);
  }
  if (!options.local_address.empty()) {
    socket.bind(tcp::endpoint(asio::ip::make_address(options.local_address), 0), error);
    if (error) {
      result.error = "bind to " + options.local_address + " failed: " + error.message();
      return result;
    }
  }
  bool done = false;
  const tcp::endpoint endpoint(asio::ip::make_address("127.0.0.1"), port);
  beast::get_lowest_layer(*client->ws_).async_connect(endpoint, [&](beast::error_code e) {
    error = e;
    done = true;
  });
  if (!client->run_until(done, options.timeout) || error) {
    result.error = "connect failed: " + error.message();
    return result;
  }
  client->ws_->set_option(websocket::stream_base::decorator([options](websocket::request_type& request) {
    if (!options.subprotocols.empty()) {
      request.set(http::field::sec_websocket_protocol, options.subprotocols);
    }
    if (options.bearer) {
      request.set(http::field::authorization, "Bearer " + *options.bearer);
    }
    if (options.origin) {
      request.set(http::field::origin, *options.origin);
    }
    if (options.cookie) {
      request.set(http::field::cookie, *options.cookie);
    }
  }));
  websocket::response_type response;
  done = false;
  client->ws_->async_handshake(response, "127.0.0.1:" + std::to_string(port), options.target,
                               [&](beast::error_code e) {
                                 error = e;
                                 done = true;
                               });
  const bool finished = client->run_until(done, options.timeout);
  result.http_status = response.result_int();
  result.subprotocol = std::string(response[http::field::sec_websocket_protocol]);
  result.body = response.body();
  if (!finished || error) {
    result.error = finished ? "handshake failed: " + error.message() : "handshake timed out";
    return result;
  }
  client->ws_->read_message_max(64 * 1024 * 1024);
  result.client = std::move(client);
  return result;
}

FoxgloveTestClient::ConnectResult FoxgloveTestClient::connect(std::uint16_t port, const std::string& token) {
  ConnectOptions options;
  options.target = "/?token=" + token;
  return connect(port, options);
}

FoxgloveTestClient::Frame FoxgloveTestClient::read(std::chrono::milliseconds timeout) {
  Frame frame;
  if (broken_) {
    frame.kind = Frame::Kind::error;
    return frame;
  }
  bool done = false;
  beast::error_code error;
  buffer_.clear();
  ws_->async_read(buffer_, [&](beast::error_code e, std::size_t) {
    error = e;
    done = true;
  });
  if (!run_until(done, timeout)) {
    frame.kind = Frame::Kind::timeout;
    return frame;
  }
  if (error == websocket::error::closed) {
    frame.kind = Frame::Kind::closed;
    frame.close_code = static_cast<int>(ws_->reason().code);
    frame.close_reason = std::string(ws_->reason().reason.c_str());
    broken_ = true;
    return frame;
  }
  if (error) {
    frame.kind = Frame::Kind::error;
    frame.data = error.message();
    frame.close_code = static_cast<int>(ws_->reason().code); // a close frame may have come first
    broken_ = true;
    return frame;
  }
  frame.kind = ws_->got_text() ? Frame::Kind::text : Frame::Kind::binary;
  frame.data = beast::buffers_to_string(buffer_.data());
  return frame;
}

std::optional<nlohmann::json> FoxgloveTestClient::read_op(const std::string& op, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto frame = read(std::max(left, std::chrono::milliseconds(1)));
    if (frame.kind == Frame::Kind::text) {
      auto message = nlohmann::json::parse(frame.data, nullptr, false);
      if (!message.is_discarded() && message.value("op", "") == op) {
        return message;
      }
    } else if (frame.kind != Frame::Kind::binary) {
      return std::nullopt;
    }
  }
  return std::nullopt;
}

std::optional<FoxgloveTestClient::MessageData> FoxgloveTestClient::read_message_data(std::uint32_t subscription_id,
                                                                                     std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto frame = read(std::max(left, std::chrono::milliseconds(1)));
    if (frame.kind == Frame::Kind::binary) {
      if (frame.data.size() < 13 || static_cast<std::uint8_t>(frame.data[0]) != 0x01) {
        continue;
      }
      MessageData data;
      for (std::size_t i = 0; i < 4; ++i) {
        data.subscription_id |= std::uint32_t{static_cast<std::uint8_t>(frame.data[1 + i])} << (8U * i);
      }
      for (std::size_t i = 0; i < 8; ++i) {
        data.log_time_ns |= std::uint64_t{static_cast<std::uint8_t>(frame.data[5 + i])} << (8U * i);
      }
      if (data.subscription_id == subscription_id) {
        data.payload = frame.data.substr(13);
        return data;
      }
    } else if (frame.kind != Frame::Kind::text) {
      return std::nullopt;
    }
  }
  return std::nullopt;
}

FoxgloveTestClient::Frame FoxgloveTestClient::read_until_closed(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  Frame frame;
  frame.kind = Frame::Kind::timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    frame = read(std::max(left, std::chrono::milliseconds(1)));
    if (frame.kind != Frame::Kind::text && frame.kind != Frame::Kind::binary) {
      return frame;
    }
  }
  return frame;
}

bool FoxgloveTestClient::send_text(const std::string& text) {
  if (broken_) {
    return false;
  }
  beast::error_code error;
  ws_->text(true);
  ws_->write(asio::buffer(text), error);
  return !error;
}

bool FoxgloveTestClient::send_binary(const std::string& bytes) {
  if (broken_) {
    return false;
  }
  beast::error_code error;
  ws_->binary(true);
  ws_->write(asio::buffer(bytes), error);
  return !error;
}

bool FoxgloveTestClient::subscribe(std::uint32_t subscription_id, std::uint32_t channel_id) {
  const nlohmann::json message = {{"op", "subscribe"},
                                  {"subscriptions", {{{"id", subscription_id}, {"channelId", channel_id}}}}};
  return send_text(message.dump());
}

bool FoxgloveTestClient::advertise(std::uint32_t channel_id, const std::string& topic, const std::string& schema_name) {
  const nlohmann::json message = {
      {"op", "advertise"},
      {"channels", {{{"id", channel_id}, {"topic", topic}, {"encoding", "protobuf"}, {"schemaName", schema_name}}}}};
  return send_text(message.dump());
}

bool FoxgloveTestClient::publish_raw(std::uint32_t channel_id, const std::string& payload) {
  std::string frame(5, '\0');
  frame[0] = '\x01';
  for (std::size_t i = 0; i < 4; ++i) {
    frame[1 + i] = static_cast<char>((channel_id >> (8U * i)) & 0xFFU);
  }
  frame += payload;
  return send_binary(frame);
}

bool FoxgloveTestClient::publish(std::uint32_t channel_id, const google::protobuf::Message& message) {
  return publish_raw(channel_id, message.SerializeAsString());
}

std::uint32_t FoxgloveTestClient::channel_id(const nlohmann::json& advertise, const std::string& topic) {
  for (const auto& channel : advertise.at("channels")) {
    if (channel.at("topic") == topic) {
      return channel.at("id").get<std::uint32_t>();
    }
  }
  return 0;
}

} // namespace cdpr::gateway::testing
