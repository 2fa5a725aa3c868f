#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <google/protobuf/message.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace cdpr::gateway::testing {

// One plain HTTP/1.1 request to the gateway on 127.0.0.1 (the login-session API), with a timeout.
struct HttpReply {
  unsigned status = 0; // 0: no answer (error says why)
  std::string body;
  std::string set_cookie; // Set-Cookie header of the answer
  std::string retry_after;
  std::string error;
};
struct HttpRequestOptions {
  std::string method = "GET";
  std::string target = "/";
  std::optional<std::string> bearer;
  std::optional<std::string> origin;
  std::optional<std::string> cookie;
  std::string local_address;
  std::chrono::milliseconds timeout{5000};
};
[[nodiscard]] HttpReply http_request(std::uint16_t port, const HttpRequestOptions& options);

// A minimal Foxglove WebSocket client for the gateway tests (Beast). Every blocking call has a
// timeout so a broken server fails the test instead of hanging it.
class FoxgloveTestClient {
public:
  struct ConnectOptions {
    std::string target = "/";
    std::string subprotocols = "foxglove.websocket.v1"; // empty: no Sec-WebSocket-Protocol header
    std::optional<std::string> bearer;                  // Authorization: Bearer <token>
    int receive_buffer_bytes = 0;                       // >0: SO_RCVBUF before connecting
    std::optional<std::string> origin;                  // Origin header (browsers always send one)
    std::optional<std::string> cookie;                  // Cookie header
    std::string local_address;                          // bind the client socket here first (e.g. 127.0.0.2)
    std::chrono::milliseconds timeout{5000};
  };
  struct ConnectResult {
    std::unique_ptr<FoxgloveTestClient> client; // null when the upgrade failed
    unsigned http_status = 0;                   // of the handshake response
    std::string subprotocol;                    // Sec-WebSocket-Protocol of the response
    std::string body;                           // response body when refused
    std::string error;
  };
  struct Frame {
    enum class Kind { text, binary, closed, timeout, error } kind = Kind::error;
    std::string data;
    int close_code = 0;
    std::string close_reason;
  };
  struct MessageData {
    std::uint32_t subscription_id = 0;
    std::uint64_t log_time_ns = 0;
    std::string payload;
  };

  [[nodiscard]] static ConnectResult connect(std::uint16_t port, const ConnectOptions& options);
  [[nodiscard]] static ConnectResult connect(std::uint16_t port, const std::string& token);

  [[nodiscard]] Frame read(std::chrono::milliseconds timeout);
  // Reads frames until a JSON text message with `op` (others are skipped); nullopt on timeout/close.
  [[nodiscard]] std::optional<nlohmann::json> read_op(const std::string& op, std::chrono::milliseconds timeout);
  // Reads frames until message data for `subscription_id`; nullopt on timeout/close.
  [[nodiscard]] std::optional<MessageData> read_message_data(std::uint32_t subscription_id,
                                                             std::chrono::milliseconds timeout);
  // Reads frames until the server closes; the returned frame is `closed` (or timeout/error).
  [[nodiscard]] Frame read_until_closed(std::chrono::milliseconds timeout);

  bool send_text(const std::string& text);
  bool send_binary(const std::string& bytes);
  bool subscribe(std::uint32_t subscription_id, std::uint32_t channel_id);
  bool advertise(std::uint32_t channel_id, const std::string& topic, const std::string& schema_name);
  bool publish(std::uint32_t channel_id, const google::protobuf::Message& message);
  bool publish_raw(std::uint32_t channel_id, const std::string& payload);

  // The channel id the server advertised for `topic` in `advertise`, or 0.
  [[nodiscard]] static std::uint32_t channel_id(const nlohmann::json& advertise, const std::string& topic);

private:
  FoxgloveTestClient() = default;
  // Runs the io_context until `done` or the timeout; on timeout cancels the socket.
  bool run_until(const bool& done, std::chrono::milliseconds timeout);

  boost::asio::io_context io_;
  std::unique_ptr<boost::beast::websocket::stream<boost::beast::tcp_stream>> ws_;
  boost::beast::flat_buffer buffer_;
  bool broken_ = false;
};

} // namespace cdpr::gateway::testing
