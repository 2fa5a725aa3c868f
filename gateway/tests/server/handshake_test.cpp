#include <thread>

#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

using HandshakeTest = GatewayFixture;

TEST_F(HandshakeTest, AcceptsFoxgloveWebsocketV1AndAnswersWithIt) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.subprotocols = "foxglove.websocket.v1";
  auto result = FoxgloveTestClient::connect(server_->port(), options);
  ASSERT_TRUE(result.client) << result.error;
  EXPECT_EQ(result.http_status, 101U);
  EXPECT_EQ(result.subprotocol, "foxglove.websocket.v1");
  const auto info = result.client->read_op("serverInfo", 5s);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->at("name"), "cdpr-gateway");
  EXPECT_EQ(info->at("capabilities"), nlohmann::json::array({"clientPublish"}));
  EXPECT_EQ(info->at("supportedEncodings"), nlohmann::json::array({"protobuf"}));
  EXPECT_TRUE(info->at("sessionId").is_string());
}

TEST_F(HandshakeTest, AcceptsFoxgloveSdkV1) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.subprotocols = "foxglove.sdk.v1";
  auto result = FoxgloveTestClient::connect(server_->port(), options);
  ASSERT_TRUE(result.client) << result.error;
  EXPECT_EQ(result.subprotocol, "foxglove.sdk.v1");
  EXPECT_TRUE(result.client->read_op("advertise", 5s));
}

TEST_F(HandshakeTest, PicksTheFoxgloveProtocolAmongSeveralOffered) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.subprotocols = "chat, foxglove.sdk.v1, foxglove.websocket.v1";
  auto result = FoxgloveTestClient::connect(server_->port(), options);
  ASSERT_TRUE(result.client) << result.error;
  EXPECT_EQ(result.subprotocol, "foxglove.sdk.v1");
}

TEST_F(HandshakeTest, RefusesAnotherSubprotocolWith400) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.subprotocols = "chat.v2";
  const auto result = FoxgloveTestClient::connect(server_->port(), options);
  EXPECT_FALSE(result.client);
  EXPECT_EQ(result.http_status, 400U);
  EXPECT_NE(result.body.find("foxglove.websocket.v1"), std::string::npos) << result.body;
}

TEST_F(HandshakeTest, RefusesAMissingSubprotocolWith400) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.subprotocols = "";
  const auto result = FoxgloveTestClient::connect(server_->port(), options);
  EXPECT_FALSE(result.client);
  EXPECT_EQ(result.http_status, 400U);
}

TEST_F(HandshakeTest, WrongTokenIsRefusedWith401) {
  const auto result = FoxgloveTestClient::connect(server_->port(), std::string("not-a-valid-token-at-all"));
  EXPECT_FALSE(result.client);
  EXPECT_EQ(result.http_status, 401U);
}

TEST_F(HandshakeTest, MissingTokenIsRefusedWith401WhenAnonymousViewersAreNotAllowed) {
  const auto result = FoxgloveTestClient::connect(server_->port(), FoxgloveTestClient::ConnectOptions{});
  EXPECT_FALSE(result.client);
  EXPECT_EQ(result.http_status, 401U);
}

TEST_F(HandshakeTest, BearerHeaderAuthenticates) {
  FoxgloveTestClient::ConnectOptions options;
  options.bearer = operator_token_;
  auto result = FoxgloveTestClient::connect(server_->port(), options);
  ASSERT_TRUE(result.client) << result.error;
  EXPECT_TRUE(result.client->read_op("serverInfo", 5s));
}

TEST_F(HandshakeTest, AnonymousViewerConnectsWhenAllowed) {
  GatewayOptions options;
  options.allow_anonymous_viewers = true;
  start_server(options, SyntheticCellSource::Options{});
  auto result = FoxgloveTestClient::connect(server_->port(), FoxgloveTestClient::ConnectOptions{});
  ASSERT_TRUE(result.client) << result.error;
  auto advertise = result.client->read_op("advertise", 5s);
  ASSERT_TRUE(advertise);
  // Its session channel says anonymous viewer.
  const auto session_channel = FoxgloveTestClient::channel_id(*advertise, "/gateway/session");
  ASSERT_TRUE(result.client->subscribe(9, session_channel));
  const auto data = result.client->read_message_data(9, 5s);
  ASSERT_TRUE(data);
  hmi::SessionState state;
  ASSERT_TRUE(state.ParseFromString(data->payload));
  EXPECT_EQ(state.role(), hmi::ROLE_VIEWER);
  EXPECT_FALSE(state.authenticated());
  EXPECT_EQ(state.user_name(), "anonymous");
}

TEST_F(HandshakeTest, ServerStopClosesClientsWithGoingAway) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  std::thread stopper([this] { server_->stop(); }); // the client keeps reading meanwhile
  const auto frame = connected.client->read_until_closed(5s);
  stopper.join();
  EXPECT_EQ(frame.kind, FoxgloveTestClient::Frame::Kind::closed);
  EXPECT_EQ(frame.close_code, 1001);
  EXPECT_EQ(frame.close_reason, "gateway shutting down");
}

} // namespace
} // namespace cdpr::gateway::testing
