// TLS connections end in order: when the gateway closes an HTTPS connection (an answer without
// keep-alive, a connection idle past the HTTP timeout, the gateway stopping) or a WSS connection
// (a login session that expired, the gateway stopping), it sends the TLS close_notify, so the
// client's read ends with a clean TLS shutdown (eof), not with a truncated stream. Real
// GatewayServer with the certificates of deploy/security/make-certs.sh, an OpenSSL client.
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>

#include <cstdlib>
#include <thread>

#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace ssl = boost::asio::ssl;
using Clock = std::chrono::steady_clock;

// A TLS client trusting only the test CA. Every call is bounded by its timeout.
class TlsClient {
public:
  explicit TlsClient(const std::filesystem::path& ca) {
    context_.set_options(ssl::context::no_sslv2 | ssl::context::no_sslv3);
    context_.load_verify_file(ca.string());
    context_.set_verify_mode(ssl::verify_peer);
    stream_.emplace(io_, context_);
  }

  // TCP connect to 127.0.0.1:port and the TLS handshake.
  beast::error_code connect(std::uint16_t port, std::chrono::milliseconds timeout = 5s) {
    const asio::ip::tcp::endpoint endpoint(asio::ip::make_address("127.0.0.1"), port);
    auto error = run(timeout, [&](auto done) { beast::get_lowest_layer(*stream_).async_connect(endpoint, done); });
    if (error) {
      return error;
    }
    return run(timeout, [&](auto done) { stream_->async_handshake(ssl::stream_base::client, done); });
  }

  beast::error_code write(const std::string& bytes, std::chrono::milliseconds timeout = 5s) {
    return run(timeout, [&](auto done) {
      asio::async_write(*stream_, asio::buffer(bytes), [done](beast::error_code e, std::size_t) { done(e); });
    });
  }

  // Appends what arrives next to `data`; the error when the stream ended instead.
  beast::error_code read_some(std::string& data, std::chrono::milliseconds timeout) {
    std::array<char, 16 * 1024> chunk{};
    std::size_t got = 0;
    const auto error = run(timeout, [&](auto done) {
      stream_->async_read_some(asio::buffer(chunk), [done, &got](beast::error_code e, std::size_t n) {
        got = n;
        done(e);
      });
    });
    data.append(chunk.data(), got);
    return error;
  }

  // Reads until the stream ends; its error: asio::error::eof after a close_notify,
  // ssl::error::stream_truncated when the TCP connection ended without one, beast timeout.
  beast::error_code read_until_end(std::string& data, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left <= 0ms) {
        return beast::error::timeout;
      }
      if (const auto error = read_some(data, left)) {
        return error;
      }
    }
  }

  // Reads until `data` contains `text`; false on timeout or end of stream.
  bool read_until(std::string& data, std::string_view text, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (data.find(text) == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left <= 0ms || read_some(data, left)) {
        return false;
      }
    }
    return true;
  }

private:
  template <typename Start>
  beast::error_code run(std::chrono::milliseconds timeout, Start&& start) {
    beast::error_code result;
    bool finished = false;
    beast::get_lowest_layer(*stream_).expires_after(timeout);
    start([&result, &finished](beast::error_code e) {
      result = e;
      finished = true;
    });
    io_.restart();
    while (!finished && io_.run_one() > 0) {
    }
    return result;
  }

  asio::io_context io_;
  ssl::context context_{ssl::context::tls_client};
  std::optional<beast::ssl_stream<beast::tcp_stream>> stream_;
};

// One WebSocket frame from the server (servers never mask).
struct WsFrame {
  int opcode = 0;
  std::string payload;
  [[nodiscard]] int close_code() const {
    return payload.size() >= 2 ? (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1])
                               : 0;
  }
  [[nodiscard]] std::string close_reason() const { return payload.size() > 2 ? payload.substr(2) : std::string(); }
};

// Takes the first complete frame off the front of `bytes`.
std::optional<WsFrame> take_frame(std::string& bytes) {
  if (bytes.size() < 2) {
    return std::nullopt;
  }
  const auto byte = [&](std::size_t i) { return static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])); };
  std::size_t header = 2;
  std::uint64_t length = byte(1) & 0x7f;
  if (length == 126) {
    if (bytes.size() < 4) {
      return std::nullopt;
    }
    length = (byte(2) << 8) | byte(3);
    header = 4;
  } else if (length == 127) {
    if (bytes.size() < 10) {
      return std::nullopt;
    }
    length = 0;
    for (std::size_t i = 0; i < 8; ++i) {
      length = (length << 8) | byte(2 + i);
    }
    header = 10;
  }
  if (bytes.size() < header + length) {
    return std::nullopt;
  }
  WsFrame frame{static_cast<int>(byte(0) & 0x0f), bytes.substr(header, length)};
  bytes.erase(0, header + length);
  return frame;
}

// A client frame (masked), payload < 126 bytes.
std::string client_frame(int opcode, const std::string& payload) {
  std::string frame;
  frame.push_back(static_cast<char>(0x80 | opcode));
  frame.push_back(static_cast<char>(0x80 | payload.size()));
  constexpr std::array<char, 4> mask{0x1b, 0x2c, 0x3d, 0x4e};
  frame.append(mask.data(), mask.size());
  for (std::size_t i = 0; i < payload.size(); ++i) {
    frame.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
  }
  return frame;
}

std::string close_payload(int code) {
  return {static_cast<char>((code >> 8) & 0xff), static_cast<char>(code & 0xff)};
}

class TlsCloseTest : public GatewayFixture {
protected:
  static void SetUpTestSuite() {
    certificates_ = std::filesystem::temp_directory_path() / ("cdpr_gateway_tls_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(certificates_);
    const std::string command = "CDPR_GATEWAY_TLS_NAMES='localhost 127.0.0.1' CDPR_GATEWAY_TLS_CLIENTS=panel bash '" +
                                std::string(CDPR_MAKE_CERTS) + "' --gateway-tls-only '" + certificates_.string() +
                                "' >/dev/null 2>&1";
    certificates_made_ = std::system(command.c_str()) == 0;
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    std::filesystem::remove_all(certificates_, ignored);
  }

  void SetUp() override {
    ASSERT_TRUE(certificates_made_) << "make-certs.sh failed (" << CDPR_MAKE_CERTS << ")";
    start_tls(GatewayOptions{});
  }

  void start_tls(GatewayOptions options) {
    options.tls = TlsOptions{certificates_ / "gateway-tls" / "cert.pem", certificates_ / "gateway-tls" / "key.pem",
                             std::nullopt};
    start_server(std::move(options), SyntheticCellSource::Options{});
  }

  [[nodiscard]] std::unique_ptr<TlsClient> tls_connect() const {
    auto client = std::make_unique<TlsClient>(certificates_ / "tls_ca.pem");
    const auto error = client->connect(server_->port());
    EXPECT_FALSE(error) << "TLS connect: " << error.message();
    return error ? nullptr : std::move(client);
  }
  [[nodiscard]] std::string origin() const { return "https://127.0.0.1:" + std::to_string(server_->port()); }

  // An upgraded WSS connection (101 read) with the request's extra header lines.
  std::unique_ptr<TlsClient> websocket(const std::string& target, const std::string& headers, std::string& rest) {
    auto client = tls_connect();
    if (!client) {
      return nullptr;
    }
    const std::string request = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(server_->port()) +
                                "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                                "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                                "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\nOrigin: " +
                                origin() + "\r\n" + headers + "\r\n";
    EXPECT_FALSE(client->write(request));
    std::string data;
    if (!client->read_until(data, "\r\n\r\n", 5s)) {
      ADD_FAILURE() << "no upgrade answer: " << data;
      return nullptr;
    }
    EXPECT_TRUE(data.starts_with("HTTP/1.1 101")) << data;
    rest = data.substr(data.find("\r\n\r\n") + 4);
    return client;
  }

  // Frames until a close frame (skipping the others); nullopt on timeout or end of stream.
  static std::optional<WsFrame> read_close_frame(TlsClient& client, std::string& bytes,
                                                 std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      while (auto frame = take_frame(bytes)) {
        if (frame->opcode == 0x8) {
          return frame;
        }
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left <= 0ms || client.read_some(bytes, left)) {
        return std::nullopt;
      }
    }
  }

  inline static std::filesystem::path certificates_;
  inline static bool certificates_made_ = false;
};

TEST_F(TlsCloseTest, AnHttpsAnswerWithoutKeepAliveEndsWithCloseNotify) {
  auto client = tls_connect();
  ASSERT_TRUE(client);
  ASSERT_FALSE(client->write("GET /api/session HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  std::string answer;
  const auto end = client->read_until_end(answer, 5s);
  EXPECT_TRUE(answer.starts_with("HTTP/1.1 200")) << answer;
  EXPECT_NE(answer.find(R"({"session":false})"), std::string::npos) << answer;
  EXPECT_EQ(end, asio::error::eof) << "expected close_notify, the read ended with: " << end.message();
}

TEST_F(TlsCloseTest, AnHttpsConnectionIdlePastTheHttpTimeoutEndsWithCloseNotify) {
  GatewayOptions options;
  options.http_timeout = 1s;
  start_tls(options);
  auto client = tls_connect();
  ASSERT_TRUE(client);
  const auto start = Clock::now();
  std::string data;
  const auto end = client->read_until_end(data, 10s);
  EXPECT_EQ(end, asio::error::eof) << "expected close_notify, the read ended with: " << end.message();
  EXPECT_TRUE(data.empty()) << data;
  EXPECT_GE(Clock::now() - start, 900ms) << "closed before the HTTP timeout";
}

TEST_F(TlsCloseTest, AKeepAliveHttpsConnectionEndsWithCloseNotifyWhenTheGatewayStops) {
  auto client = tls_connect();
  ASSERT_TRUE(client);
  ASSERT_FALSE(client->write("GET /api/session HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")); // keep-alive
  std::string answer;
  ASSERT_TRUE(client->read_until(answer, R"({"session":false})", 5s)) << answer;
  std::thread stopper([this] { server_->stop(); });
  std::string after;
  const auto end = client->read_until_end(after, 10s);
  stopper.join();
  EXPECT_EQ(end, asio::error::eof) << "expected close_notify, the read ended with: " << end.message();
  EXPECT_TRUE(after.empty()) << after;
}

TEST_F(TlsCloseTest, AWssLoginSessionThatExpiresIsClosedWithTheReasonAndCloseNotify) {
  GatewayOptions options;
  options.session_lifetime = 2s;
  start_tls(options);
  // Log in over HTTPS: the cookie.
  auto login = tls_connect();
  ASSERT_TRUE(login);
  ASSERT_FALSE(login->write("POST /api/session HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(server_->port()) +
                            "\r\nAuthorization: Bearer " + operator_token_ +
                            "\r\nOrigin: " + origin() + "\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"));
  const auto logged_in = Clock::now();
  std::string answer;
  (void)login->read_until_end(answer, 5s);
  ASSERT_TRUE(answer.starts_with("HTTP/1.1 200")) << answer;
  const auto cookie_at = answer.find("cdpr_session=");
  ASSERT_NE(cookie_at, std::string::npos) << answer;
  const std::string cookie = answer.substr(cookie_at, answer.find(';', cookie_at) - cookie_at);
  EXPECT_NE(answer.find("; Secure"), std::string::npos) << answer;

  std::string cookie_bytes;
  auto by_cookie = websocket("/", "Cookie: " + cookie + "\r\n", cookie_bytes);
  ASSERT_TRUE(by_cookie);
  std::string token_bytes;
  auto by_token = websocket("/?token=" + second_operator_token_, "", token_bytes);
  ASSERT_TRUE(by_token);

  const auto close = read_close_frame(*by_cookie, cookie_bytes, 10s);
  ASSERT_TRUE(close) << "the session's connection was not closed";
  EXPECT_GE(Clock::now() - logged_in, 1900ms) << "closed before the session's lifetime ended";
  EXPECT_EQ(close->close_code(), 1008);
  EXPECT_EQ(close->close_reason(), "session expired");
  ASSERT_FALSE(by_cookie->write(client_frame(0x8, close_payload(1008))));
  std::string after;
  const auto end = by_cookie->read_until_end(after, 10s);
  EXPECT_EQ(end, asio::error::eof) << "expected close_notify, the read ended with: " << end.message();

  // The token connection stays open: it answers a ping.
  ASSERT_FALSE(by_token->write(client_frame(0x9, "still there?")));
  std::optional<WsFrame> pong;
  const auto deadline = Clock::now() + 5s;
  while (!pong) {
    if (auto frame = take_frame(token_bytes)) {
      ASSERT_NE(frame->opcode, 0x8) << "token connection closed: " << frame->close_reason();
      if (frame->opcode == 0xa) {
        pong = frame;
      }
      continue;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left <= 0ms || by_token->read_some(token_bytes, left)) {
      break;
    }
  }
  ASSERT_TRUE(pong) << "no pong on the token connection";
  EXPECT_EQ(pong->payload, "still there?");
}

TEST_F(TlsCloseTest, AWssConnectionEndsWithCloseNotifyWhenTheGatewayStops) {
  std::string bytes;
  auto client = websocket("/?token=" + viewer_token_, "", bytes);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->read_until(bytes, "advertise", 5s)) << "no advertise";
  std::thread stopper([this] { server_->stop(); });
  const auto close = read_close_frame(*client, bytes, 10s);
  std::optional<beast::error_code> end;
  if (close) {
    EXPECT_EQ(close->close_code(), 1001);
    EXPECT_EQ(close->close_reason(), "gateway shutting down");
    EXPECT_FALSE(client->write(client_frame(0x8, close_payload(1001))));
    std::string after;
    end = client->read_until_end(after, 10s);
  }
  stopper.join();
  ASSERT_TRUE(close) << "no close frame when the gateway stopped";
  EXPECT_EQ(*end, asio::error::eof) << "expected close_notify, the read ended with: " << end->message();
}

} // namespace
} // namespace cdpr::gateway::testing
