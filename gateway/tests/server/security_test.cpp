// Login sessions (token exchanged for an HttpOnly cookie), the Origin allow-list, failed-login
// throttling per client address, token reload (revocation) and the audit trail, against the real
// GatewayServer on loopback.
#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <thread>

#include "example_cell_messages.hpp"
#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

constexpr std::uint32_t client_channel = 1;

class SecurityTest : public GatewayFixture {
protected:
  // "cdpr_session=<id>" of a successful login with `token`.
  std::string login(const std::string& token) {
    HttpRequestOptions request;
    request.method = "POST";
    request.target = "/api/session";
    request.bearer = token;
    request.origin = own_origin();
    const auto reply = http_request(server_->port(), request);
    EXPECT_EQ(reply.status, 200U) << reply.error << reply.body;
    return reply.set_cookie.substr(0, reply.set_cookie.find(';'));
  }
  [[nodiscard]] std::string own_origin() const { return "http://127.0.0.1:" + std::to_string(server_->port()); }
  // A WebSocket opened as the page does: the session cookie and the gateway's own origin.
  FoxgloveTestClient::ConnectResult connect_with_cookie(const std::string& cookie) {
    FoxgloveTestClient::ConnectOptions options;
    options.cookie = cookie;
    options.origin = own_origin();
    return FoxgloveTestClient::connect(server_->port(), options);
  }

  [[nodiscard]] std::vector<nlohmann::json> audit_lines() const {
    std::vector<nlohmann::json> lines;
    std::ifstream in(directory_ / "audit.jsonl");
    for (std::string line; std::getline(in, line);) {
      lines.push_back(nlohmann::json::parse(line));
    }
    return lines;
  }
};

TEST_F(SecurityTest, LoginExchangesTheTokenForAnHttpOnlySameSiteStrictCookie) {
  HttpRequestOptions request;
  request.method = "POST";
  request.target = "/api/session";
  request.bearer = operator_token_;
  request.origin = own_origin();
  const auto reply = http_request(server_->port(), request);
  ASSERT_EQ(reply.status, 200U) << reply.error << reply.body;
  EXPECT_TRUE(reply.set_cookie.starts_with("cdpr_session=")) << reply.set_cookie;
  EXPECT_NE(reply.set_cookie.find("HttpOnly"), std::string::npos) << reply.set_cookie;
  EXPECT_NE(reply.set_cookie.find("SameSite=Strict"), std::string::npos) << reply.set_cookie;
  EXPECT_NE(reply.set_cookie.find("Max-Age=28800"), std::string::npos) << reply.set_cookie;
  EXPECT_EQ(reply.set_cookie.find(operator_token_), std::string::npos) << "the token itself must not be the cookie";
  const auto body = nlohmann::json::parse(reply.body);
  EXPECT_EQ(body.at("name"), "olga");
  EXPECT_EQ(body.at("role"), "operator");

  const std::string cookie = reply.set_cookie.substr(0, reply.set_cookie.find(';'));
  HttpRequestOptions who;
  who.target = "/api/session";
  who.cookie = cookie;
  const auto identity = http_request(server_->port(), who);
  ASSERT_EQ(identity.status, 200U) << identity.body;
  EXPECT_EQ(nlohmann::json::parse(identity.body).at("name"), "olga");

  // The WebSocket with the cookie only (no token in the URL or a header) is olga's.
  FoxgloveTestClient::ConnectOptions options;
  options.cookie = cookie;
  options.origin = own_origin();
  auto result = FoxgloveTestClient::connect(server_->port(), options);
  ASSERT_TRUE(result.client) << result.error << " " << result.http_status << " " << result.body;
  ASSERT_TRUE(result.client->read_op("serverInfo", 5s));
  const auto advertise = result.client->read_op("advertise", 5s);
  ASSERT_TRUE(advertise);
  ASSERT_TRUE(result.client->subscribe(7, FoxgloveTestClient::channel_id(*advertise, "/gateway/session")));
  const auto state_data = result.client->read_message_data(7, 5s);
  ASSERT_TRUE(state_data);
  hmi::SessionState state;
  ASSERT_TRUE(state.ParseFromString(state_data->payload));
  EXPECT_EQ(state.user_name(), "olga");
  EXPECT_EQ(state.role(), hmi::ROLE_OPERATOR);
  EXPECT_TRUE(state.authenticated());
}

TEST_F(SecurityTest, LogoutEndsTheSessionAndItsCookieNoLongerOpensTheSocket) {
  const std::string cookie = login(maintainer_token_);
  HttpRequestOptions logout;
  logout.method = "DELETE";
  logout.target = "/api/session";
  logout.cookie = cookie;
  logout.origin = own_origin();
  const auto reply = http_request(server_->port(), logout);
  EXPECT_EQ(reply.status, 200U) << reply.body;
  EXPECT_NE(reply.set_cookie.find("Max-Age=0"), std::string::npos) << reply.set_cookie;

  FoxgloveTestClient::ConnectOptions options;
  options.cookie = cookie;
  const auto result = FoxgloveTestClient::connect(server_->port(), options);
  EXPECT_FALSE(result.client);
  EXPECT_EQ(result.http_status, 401U);
  EXPECT_NE(result.body.find("expired or revoked"), std::string::npos) << result.body;
}

TEST_F(SecurityTest, AWrongTokenLoginIs401AndSetsNoCookie) {
  HttpRequestOptions request;
  request.method = "POST";
  request.target = "/api/session";
  request.bearer = "not-the-right-token-at-all";
  const auto reply = http_request(server_->port(), request);
  EXPECT_EQ(reply.status, 401U);
  EXPECT_TRUE(reply.set_cookie.empty());
}

TEST_F(SecurityTest, AForeignOriginIsRefusedWith403OnTheUpgradeAndOnLogin) {
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + operator_token_;
  options.origin = "http://127.0.0.1:1"; // another port is another origin
  auto refused = FoxgloveTestClient::connect(server_->port(), options);
  EXPECT_FALSE(refused.client);
  EXPECT_EQ(refused.http_status, 403U);
  EXPECT_NE(refused.body.find("origin 'http://127.0.0.1:1' not allowed"), std::string::npos) << refused.body;

  HttpRequestOptions request;
  request.method = "POST";
  request.target = "/api/session";
  request.bearer = operator_token_;
  request.origin = "https://evil.example";
  const auto reply = http_request(server_->port(), request);
  EXPECT_EQ(reply.status, 403U);
  EXPECT_TRUE(reply.set_cookie.empty());

  // The gateway's own origin, and no Origin at all (Foxglove Studio desktop, scripts), are served.
  options.origin = own_origin();
  EXPECT_TRUE(FoxgloveTestClient::connect(server_->port(), options).client);
  options.origin.reset();
  EXPECT_TRUE(FoxgloveTestClient::connect(server_->port(), options).client);
}

TEST_F(SecurityTest, AllowedOriginOptionAddsAnOrigin) {
  GatewayOptions gateway_options;
  gateway_options.allowed_origins = {"https://studio.example:8443"};
  start_server(gateway_options, SyntheticCellSource::Options{});
  FoxgloveTestClient::ConnectOptions options;
  options.target = "/?token=" + viewer_token_;
  options.origin = "https://studio.example:8443";
  EXPECT_TRUE(FoxgloveTestClient::connect(server_->port(), options).client);
  options.origin = "https://studio.example";
  EXPECT_EQ(FoxgloveTestClient::connect(server_->port(), options).http_status, 403U);
}

TEST_F(SecurityTest, TwentyWrongTokensFromOneAddressAreRefusedWhileAnotherAddressIsServed) {
  std::map<unsigned, int> answers;
  for (int i = 0; i < 20; ++i) {
    FoxgloveTestClient::ConnectOptions options;
    options.target = "/?token=wrong-token-number-" + std::to_string(i);
    options.local_address = "127.0.0.1";
    const auto result = FoxgloveTestClient::connect(server_->port(), options);
    EXPECT_FALSE(result.client);
    ++answers[result.http_status];
  }
  // The default limits: 10 failures at once, then one every 5 s (the loop takes far less).
  EXPECT_EQ(answers[401], 10);
  EXPECT_EQ(answers[429], 10);

  // From the throttled address even the right token waits ...
  FoxgloveTestClient::ConnectOptions same;
  same.target = "/?token=" + operator_token_;
  same.local_address = "127.0.0.1";
  const auto throttled = FoxgloveTestClient::connect(server_->port(), same);
  EXPECT_FALSE(throttled.client);
  EXPECT_EQ(throttled.http_status, 429U);
  HttpRequestOptions login_request;
  login_request.method = "POST";
  login_request.target = "/api/session";
  login_request.bearer = operator_token_;
  login_request.local_address = "127.0.0.1";
  const auto throttled_login = http_request(server_->port(), login_request);
  EXPECT_EQ(throttled_login.status, 429U);
  EXPECT_FALSE(throttled_login.retry_after.empty());

  // ... while a client on another address is served at once.
  FoxgloveTestClient::ConnectOptions other;
  other.target = "/?token=" + operator_token_;
  other.local_address = "127.0.0.2";
  auto served = FoxgloveTestClient::connect(server_->port(), other);
  ASSERT_TRUE(served.client) << served.error << " HTTP " << served.http_status << " " << served.body;
  EXPECT_TRUE(served.client->read_op("serverInfo", 5s));
}

TEST_F(SecurityTest, TokenReloadClosesClientsAndEndsSessionsOfWithdrawnTokens) {
  auto olga = connect(operator_token_);
  ASSERT_TRUE(olga.client);
  auto max = connect(maintainer_token_);
  ASSERT_TRUE(max.client);
  const std::string olga_cookie = login(operator_token_);

  // The new token file no longer has olga.
  server_->reload_tokens(TokenStore::parse("maintainer max " + maintainer_token_ + "\n", "reloaded"));
  const auto closed = olga.client->read_until_closed(5s);
  EXPECT_EQ(closed.kind, FoxgloveTestClient::Frame::Kind::closed);
  EXPECT_EQ(closed.close_code, 1008);
  EXPECT_EQ(closed.close_reason, "access revoked");
  HttpRequestOptions who;
  who.target = "/api/session";
  who.cookie = olga_cookie;
  const auto after = http_request(server_->port(), who);
  EXPECT_EQ(after.status, 200U);
  EXPECT_EQ(after.body, R"({"session":false})");
  EXPECT_EQ(FoxgloveTestClient::connect(server_->port(), operator_token_).http_status, 401U);
  // max keeps his connection.
  EXPECT_TRUE(max.client->send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})"));
  const auto frame = max.client->read(1s);
  EXPECT_NE(frame.kind, FoxgloveTestClient::Frame::Kind::closed);
}

class AuditTest : public SecurityTest {
protected:
  void SetUp() override {
    audit_ = true;
    start_server(GatewayOptions{}, SyntheticCellSource::Options{});
  }
};

TEST_F(AuditTest, EveryCommandKindGivesOneLineWithItsNameAndAnswer) {
  auto op = connect(operator_token_);
  auto max = connect(maintainer_token_);
  ASSERT_TRUE(op.client && max.client);
  // Operator: one channel per topic.
  const std::vector<std::pair<std::string, std::string>> topics{
      {"/operator/program", "cdpr.hmi.ProgramCommand"}, {"/operator/magnets", "cdpr.hmi.MagnetCommand"},
      {"/operator/io", "cdpr.hmi.IoCommand"},           {"/operator/teleop", "cdpr.hmi.TeleopInput"},
      {"/operator/safety", "cdpr.hmi.SafetyCommand"}};
  std::uint32_t id = 1;
  std::map<std::string, std::uint32_t> channel_of;
  for (const auto& [topic, schema] : topics) {
    ASSERT_TRUE(op.client->advertise(id, topic, schema));
    channel_of[topic] = id++;
  }
  ASSERT_TRUE(max.client->advertise(1, "/operator/calibration", "cdpr.hmi.CalibrationCommand"));
  ASSERT_TRUE(max.client->advertise(2, "/operator/safety", "cdpr.hmi.SafetyCommand"));

  std::size_t sent = 0;
  const auto program = [&](hmi::ProgramAction action) {
    hmi::ProgramCommand command;
    command.set_action(action);
    if (action == hmi::PROGRAM_ACTION_LOAD_BUILTIN) {
      command.set_program_name("romp-pick-place");
    } else if (action == hmi::PROGRAM_ACTION_LOAD_TEXT) {
      command.set_program_text("G1 X0.1\n");
    } else if (action == hmi::PROGRAM_ACTION_MOVE_TO) {
      command.mutable_target()->mutable_position()->set_z(1.0);
      command.mutable_target()->mutable_orientation()->set_w(1.0);
    }
    ASSERT_TRUE(op.client->publish(channel_of["/operator/program"], command));
    ++sent;
  };
  for (const auto action : {hmi::PROGRAM_ACTION_LOAD_TEXT, hmi::PROGRAM_ACTION_LOAD_BUILTIN, hmi::PROGRAM_ACTION_START,
                            hmi::PROGRAM_ACTION_PAUSE, hmi::PROGRAM_ACTION_RESUME, hmi::PROGRAM_ACTION_ABORT,
                            hmi::PROGRAM_ACTION_HOME, hmi::PROGRAM_ACTION_MOVE_TO}) {
    program(action);
  }
  hmi::MagnetCommand magnet;
  magnet.set_index(2);
  magnet.set_on(true);
  ASSERT_TRUE(op.client->publish(channel_of["/operator/magnets"], magnet));
  hmi::IoCommand water;
  water.set_action(hmi::IO_ACTION_WATER_JET);
  water.set_on(true);
  ASSERT_TRUE(op.client->publish(channel_of["/operator/io"], water));
  hmi::IoCommand tool;
  tool.set_action(hmi::IO_ACTION_TOOL_AXIS);
  ASSERT_TRUE(op.client->publish(channel_of["/operator/io"], tool));
  ASSERT_TRUE(op.client->publish(channel_of["/operator/teleop"], example_teleop(1, true)));  // lease taken
  ASSERT_TRUE(op.client->publish(channel_of["/operator/teleop"], example_teleop(2, true)));  // renewed: no line
  ASSERT_TRUE(op.client->publish(channel_of["/operator/teleop"], example_teleop(3, false))); // lease released
  ASSERT_TRUE(op.client->publish(channel_of["/operator/safety"], example_safety_command(hmi::SAFETY_ACTION_RESET)));
  ASSERT_TRUE(op.client->publish(channel_of["/operator/safety"], example_safety_command(hmi::SAFETY_ACTION_ESTOP)));
  hmi::CalibrationCommand start;
  start.set_action(hmi::CALIBRATION_ACTION_START);
  start.set_home_confirmed(true);
  ASSERT_TRUE(max.client->publish(1, start));
  hmi::CalibrationCommand abort;
  abort.set_action(hmi::CALIBRATION_ACTION_ABORT);
  ASSERT_TRUE(max.client->publish(1, abort));
  ASSERT_TRUE(max.client->publish(2, example_safety_command(hmi::SAFETY_ACTION_RESET)));
  // 8 program + magnet + 2 io + 3 teleop + e-stop (operator) + 2 calibration + reset (maintainer)
  ASSERT_TRUE(source_->wait_for_commands(8 + 1 + 2 + 3 + 1 + 2 + 1, 5s));

  const std::vector<std::string> accepted_by_olga{
      "program.load_text", "program.load_builtin", "program.start", "program.pause",   "program.resume",
      "program.abort",     "program.home",         "program.move_to", "magnets",       "io.water_jet",
      "io.tool_axis",      "teleop.lease_taken",   "teleop.lease_released", "safety.estop"};
  // name -> (answer, name of the issuer) of every command line. The two connections' commands are
  // audited on their own connections' threads (an e-stop after it is forwarded): wait until every
  // expected line is written, whatever their order.
  std::multimap<std::string, nlohmann::json> by_command;
  const auto every_line_written = [&] {
    for (const auto& name : accepted_by_olga) {
      if (by_command.count(name) == 0) return false;
    }
    return by_command.count("calibration.start") > 0 && by_command.count("calibration.abort") > 0 &&
           by_command.count("safety.reset") == 2;
  };
  for (const auto until = std::chrono::steady_clock::now() + 5s; std::chrono::steady_clock::now() < until;) {
    by_command.clear();
    for (const auto& line : audit_lines()) {
      by_command.emplace(line.at("command").get<std::string>(), line);
    }
    if (every_line_written()) {
      break;
    }
    std::this_thread::sleep_for(20ms);
  }
  for (const auto& name : accepted_by_olga) {
    ASSERT_EQ(by_command.count(name), 1U) << name;
    const auto& line = by_command.find(name)->second;
    EXPECT_EQ(line.at("answer"), "accepted") << name;
    EXPECT_EQ(line.at("name"), "olga") << name;
    EXPECT_EQ(line.at("role"), "operator") << name;
    EXPECT_TRUE(line.at("address").get<std::string>().starts_with("127.0.0.1:")) << line;
    EXPECT_TRUE(line.at("time").get<std::string>().ends_with("Z")) << line;
  }
  EXPECT_EQ(by_command.find("magnets")->second.at("detail"), "magnet 2 on");
  EXPECT_EQ(by_command.find("program.load_builtin")->second.at("detail"), "builtin romp-pick-place");
  for (const auto& name : {"calibration.start", "calibration.abort"}) {
    ASSERT_EQ(by_command.count(name), 1U) << name;
    EXPECT_EQ(by_command.find(name)->second.at("answer"), "accepted") << name;
    EXPECT_EQ(by_command.find(name)->second.at("name"), "max") << name;
  }
  // The reset: refused for the operator (with the reason), accepted for the maintainer.
  ASSERT_EQ(by_command.count("safety.reset"), 2U);
  const auto resets = by_command.equal_range("safety.reset");
  std::map<std::string, nlohmann::json> reset_by;
  for (auto it = resets.first; it != resets.second; ++it) {
    reset_by[it->second.at("name").get<std::string>()] = it->second;
  }
  EXPECT_EQ(reset_by["olga"].at("answer"), "refused");
  EXPECT_EQ(reset_by["olga"].at("role"), "operator");
  EXPECT_NE(reset_by["olga"].at("reason").get<std::string>().find("maintainer role"), std::string::npos)
      << reset_by["olga"];
  EXPECT_EQ(reset_by["max"].at("answer"), "accepted");
  EXPECT_EQ(by_command.count("teleop"), 0U) << "a held lease's input stream is not audited line by line";
}

TEST_F(AuditTest, RefusedLoginsAndUpgradesAreAudited) {
  (void)FoxgloveTestClient::connect(server_->port(), std::string("wrong-token-for-audit"));
  FoxgloveTestClient::ConnectOptions foreign;
  foreign.target = "/?token=" + operator_token_;
  foreign.origin = "https://evil.example";
  (void)FoxgloveTestClient::connect(server_->port(), foreign);
  std::vector<nlohmann::json> refused;
  for (int attempt = 0; attempt < 50 && refused.size() < 2; ++attempt) {
    refused.clear();
    for (const auto& line : audit_lines()) {
      if (line.at("command").get<std::string>() == "websocket.connect" &&
          line.at("answer").get<std::string>() == "refused") {
        refused.push_back(line);
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(refused.size(), 2U);
  EXPECT_EQ(refused[0].at("reason"), "invalid token");
  EXPECT_EQ(refused[1].at("reason"), "origin 'https://evil.example' not allowed");
  for (const auto& line : audit_lines()) {
    EXPECT_EQ(line.dump().find("wrong-token-for-audit"), std::string::npos) << "tokens never reach the audit trail";
  }
}

TEST_F(AuditTest, ACookieConnectionIsClosedWhenItsLoginSessionExpiresAndTheExpiryIsAudited) {
  GatewayOptions options;
  options.session_lifetime = 2s;
  start_server(options, SyntheticCellSource::Options{});
  const std::string cookie = login(operator_token_);
  const auto logged_in = std::chrono::steady_clock::now();
  auto olga = connect_with_cookie(cookie);
  ASSERT_TRUE(olga.client) << olga.error << " " << olga.http_status << " " << olga.body;
  auto max = connect(maintainer_token_); // a token connection (Foxglove Studio): no session lifetime

  const auto closed = olga.client->read_until_closed(10s);
  ASSERT_EQ(closed.kind, FoxgloveTestClient::Frame::Kind::closed);
  EXPECT_EQ(closed.close_code, 1008);
  EXPECT_EQ(closed.close_reason, "session expired");
  EXPECT_GE(std::chrono::steady_clock::now() - logged_in, 1900ms) << "closed before the session's lifetime ended";

  // The token connection is still served.
  ASSERT_TRUE(max.client);
  ASSERT_TRUE(max.client->subscribe(3, max.channel("/gateway/session")));
  EXPECT_TRUE(max.client->read_message_data(3, 5s)) << "the token connection no longer answers";

  std::vector<nlohmann::json> expired;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (expired.empty() && std::chrono::steady_clock::now() < deadline) {
    for (const auto& line : audit_lines()) {
      if (line.at("command") == "session.expired") {
        expired.push_back(line);
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(expired.size(), 1U);
  EXPECT_EQ(expired[0].at("name"), "olga");
  EXPECT_EQ(expired[0].at("role"), "operator");
  EXPECT_EQ(expired[0].at("answer"), "accepted");
  EXPECT_NE(expired[0].at("session").get<std::uint64_t>(), 0U);
  EXPECT_TRUE(expired[0].at("address").get<std::string>().starts_with("127.0.0.1:")) << expired[0];
}

TEST_F(AuditTest, LoggingOutClosesTheSessionsWebSocketAndNoOther) {
  const std::string cookie = login(operator_token_);
  auto olga = connect_with_cookie(cookie);
  ASSERT_TRUE(olga.client) << olga.error << " " << olga.http_status << " " << olga.body;
  auto other = connect_with_cookie(login(operator_token_));  // a second login of the same operator
  ASSERT_TRUE(other.client) << other.error;
  const auto advertise = other.client->read_op("advertise", 5s);
  ASSERT_TRUE(advertise);

  HttpRequestOptions logout;
  logout.method = "DELETE";
  logout.target = "/api/session";
  logout.cookie = cookie;
  logout.origin = own_origin();
  const auto reply = http_request(server_->port(), logout);
  ASSERT_EQ(reply.status, 200U) << reply.error << reply.body;

  const auto closed = olga.client->read_until_closed(5s);
  ASSERT_EQ(closed.kind, FoxgloveTestClient::Frame::Kind::closed);
  EXPECT_EQ(closed.close_code, 1008);
  EXPECT_EQ(closed.close_reason, "access revoked");
  // The other login session's connection is still served.
  ASSERT_TRUE(other.client->subscribe(3, FoxgloveTestClient::channel_id(*advertise, "/gateway/session")));
  EXPECT_TRUE(other.client->read_message_data(3, 5s)) << "the other session's connection no longer answers";
}

} // namespace
} // namespace cdpr::gateway::testing
