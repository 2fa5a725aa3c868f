#include <boost/asio/connect.hpp>
#include <boost/beast/http.hpp>

#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

namespace beast = boost::beast;
namespace http = boost::beast::http;
namespace asio = boost::asio;

class HttpStaticTest : public GatewayFixture {
protected:
  void SetUp() override {
    GatewayFixture::SetUp();
    root_ = directory_ / "hmi";
    std::filesystem::create_directories(root_ / "assets");
    std::ofstream(root_ / "index.html") << "<!doctype html><title>cdpr</title>";
    std::ofstream(root_ / "assets" / "app.js") << "console.log('hmi');";
    std::ofstream(root_ / "assets" / "style.css") << "body{}";
    std::ofstream(directory_ / "secret.txt") << "do not serve";
    std::filesystem::create_symlink(directory_ / "secret.txt", root_ / "escape.txt");
    GatewayOptions options;
    options.hmi_dir = root_;
    start_server(options, SyntheticCellSource::Options{});
  }

  // Sends `target` verbatim (no client-side normalization) and returns the response.
  http::response<http::string_body> get(const std::string& target, http::verb verb = http::verb::get) {
    asio::io_context io;
    beast::tcp_stream stream(io);
    stream.expires_after(5s);
    stream.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    http::request<http::empty_body> request(verb, target, 11);
    request.set(http::field::host, "127.0.0.1");
    http::write(stream, request);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.skip(verb == http::verb::head);
    http::read(stream, buffer, parser);
    return parser.release();
  }

  std::filesystem::path root_;
};

TEST_F(HttpStaticTest, RootServesIndexHtml) {
  const auto response = get("/");
  EXPECT_EQ(response.result(), http::status::ok);
  EXPECT_EQ(response[http::field::content_type], "text/html; charset=utf-8");
  EXPECT_EQ(response.body(), "<!doctype html><title>cdpr</title>");
}

TEST_F(HttpStaticTest, ServesFilesWithTheirMimeType) {
  const auto script = get("/assets/app.js?v=1");
  EXPECT_EQ(script.result(), http::status::ok);
  EXPECT_EQ(script[http::field::content_type], "text/javascript; charset=utf-8");
  EXPECT_EQ(script.body(), "console.log('hmi');");
  EXPECT_EQ(get("/assets/style.css")[http::field::content_type], "text/css; charset=utf-8");
}

TEST_F(HttpStaticTest, HeadHasTheLengthButNoBody) {
  const auto response = get("/assets/app.js", http::verb::head);
  EXPECT_EQ(response.result(), http::status::ok);
  EXPECT_EQ(response[http::field::content_length], "19");
  EXPECT_TRUE(response.body().empty());
}

TEST_F(HttpStaticTest, MissingFileIs404) { EXPECT_EQ(get("/nope.js").result(), http::status::not_found); }

TEST_F(HttpStaticTest, PathTraversalIsRefused) {
  EXPECT_EQ(get("/../secret.txt").result(), http::status::forbidden);
  EXPECT_EQ(get("/assets/../../secret.txt").result(), http::status::forbidden);
  EXPECT_EQ(get("/%2e%2e/secret.txt").result(), http::status::forbidden);
  EXPECT_EQ(get("/assets%2f..%2f..%2fsecret.txt").result(), http::status::forbidden);
  EXPECT_EQ(get("/..%5csecret.txt").result(), http::status::forbidden);
}

TEST_F(HttpStaticTest, SymlinkOutOfTheRootIsRefused) {
  EXPECT_EQ(get("/escape.txt").result(), http::status::forbidden);
}

TEST_F(HttpStaticTest, OnlyGetAndHeadAreServed) {
  EXPECT_EQ(get("/", http::verb::post).result(), http::status::method_not_allowed);
}

TEST_F(HttpStaticTest, WebSocketWorksOnTheSamePort) {
  auto connected = connect(viewer_token_);
  EXPECT_TRUE(connected.client);
}

} // namespace
} // namespace cdpr::gateway::testing
