#include "cdpr/gateway/handshake_policy.hpp"

#include <gtest/gtest.h>

namespace cdpr::gateway {
namespace {

const TokenStore tokens = TokenStore::parse("operator olga olga-token-0123456789\n", "test");

TEST(HandshakePolicy, TokenFromQueryOrBearer) {
  auto decision = decide_upgrade({"/?token=olga-token-0123456789", "", "foxglove.websocket.v1"}, tokens, false);
  ASSERT_TRUE(std::holds_alternative<UpgradeAccepted>(decision));
  EXPECT_EQ(std::get<UpgradeAccepted>(decision).identity.name, "olga");
  decision = decide_upgrade({"/", "Bearer olga-token-0123456789", "foxglove.sdk.v1"}, tokens, false);
  ASSERT_TRUE(std::holds_alternative<UpgradeAccepted>(decision));
  EXPECT_EQ(std::get<UpgradeAccepted>(decision).subprotocol, "foxglove.sdk.v1");
}

TEST(HandshakePolicy, RefusalsCarryTheHttpStatus) {
  const auto status = [](const UpgradeDecision& decision) {
    return std::holds_alternative<UpgradeRefused>(decision) ? std::get<UpgradeRefused>(decision).http_status : 101U;
  };
  EXPECT_EQ(status(decide_upgrade({"/?token=olga-token-0123456789", "", "json"}, tokens, false)), 400U);
  EXPECT_EQ(status(decide_upgrade({"/?token=wrong", "", "foxglove.websocket.v1"}, tokens, false)), 401U);
  EXPECT_EQ(status(decide_upgrade({"/", "", "foxglove.websocket.v1"}, tokens, false)), 401U);
  EXPECT_EQ(status(decide_upgrade({"/", "Basic abc", "foxglove.websocket.v1"}, tokens, true)), 401U);
  EXPECT_EQ(status(decide_upgrade({"/?token=other", "Bearer olga-token-0123456789", "foxglove.websocket.v1"},
                                  tokens, false)),
            401U);
  // A wrong token stays wrong even when anonymous viewers are allowed.
  EXPECT_EQ(status(decide_upgrade({"/?token=wrong", "", "foxglove.websocket.v1"}, tokens, true)), 401U);
}

TEST(HandshakePolicy, AnonymousViewerWhenAllowed) {
  const auto decision = decide_upgrade({"/", "", "foxglove.websocket.v1"}, tokens, true);
  ASSERT_TRUE(std::holds_alternative<UpgradeAccepted>(decision));
  const auto& identity = std::get<UpgradeAccepted>(decision).identity;
  EXPECT_EQ(identity.role, Role::viewer);
  EXPECT_FALSE(identity.authenticated);
}

TEST(HandshakePolicy, QueryParameterIsPercentDecoded) {
  EXPECT_EQ(query_parameter("/?a=1&token=a%2Bb%3D&c", "token"), "a+b=");
  EXPECT_EQ(query_parameter("/?tokenx=1", "token"), std::nullopt);
  EXPECT_EQ(query_parameter("/?token=%zz", "token"), std::nullopt);
  EXPECT_EQ(query_parameter("/path", "token"), std::nullopt);
}

TEST(OriginAllowed, OwnOriginListedOriginsAndNoOriginOnly) {
  const std::vector<std::string> allowed{"https://studio.example:8443"};
  EXPECT_TRUE(origin_allowed("", "panel:8765", true, allowed));                       // not a browser
  EXPECT_TRUE(origin_allowed("https://panel:8765", "panel:8765", true, allowed));      // own
  EXPECT_TRUE(origin_allowed("HTTPS://Panel:8765", "panel:8765", true, allowed));
  EXPECT_FALSE(origin_allowed("http://panel:8765", "panel:8765", true, allowed));      // scheme differs
  EXPECT_FALSE(origin_allowed("https://panel:8766", "panel:8765", true, allowed));     // port differs
  EXPECT_TRUE(origin_allowed("https://studio.example:8443", "panel:8765", true, allowed));
  EXPECT_FALSE(origin_allowed("https://studio.example", "panel:8765", true, allowed));
  EXPECT_FALSE(origin_allowed("null", "panel:8765", true, allowed));
  EXPECT_FALSE(origin_allowed("https://panel:8765", "", true, {}));                    // no Host: nothing is own
}

TEST(CookieValue, FindsTheNamedCookie) {
  EXPECT_EQ(cookie_value("a=1; cdpr_session=abc; b=2", "cdpr_session"), "abc");
  EXPECT_EQ(cookie_value("cdpr_session=abc", "cdpr_session"), "abc");
  EXPECT_FALSE(cookie_value("xcdpr_session=abc", "cdpr_session"));
  EXPECT_FALSE(cookie_value("", "cdpr_session"));
}

TEST(HandshakePolicy, ALiveSessionAuthenticatesWithoutAToken) {
  UpgradeRequest request{"/", "", "foxglove.websocket.v1"};
  request.session = Identity{Role::operator_, "olga", true};
  const auto decision = decide_upgrade(request, tokens, false);
  ASSERT_TRUE(std::holds_alternative<UpgradeAccepted>(decision));
  EXPECT_EQ(std::get<UpgradeAccepted>(decision).identity.name, "olga");
  EXPECT_TRUE(std::get<UpgradeAccepted>(decision).token.empty());
}

TEST(HandshakePolicy, AStaleSessionCookieIs401EvenWithAnonymousViewers) {
  UpgradeRequest request{"/", "", "foxglove.websocket.v1"};
  request.session_cookie_stale = true;
  const auto decision = decide_upgrade(request, tokens, true);
  ASSERT_TRUE(std::holds_alternative<UpgradeRefused>(decision));
  EXPECT_EQ(std::get<UpgradeRefused>(decision).http_status, 401U);
  EXPECT_FALSE(std::get<UpgradeRefused>(decision).failed_login);
}

TEST(HandshakePolicy, AWrongTokenCountsAsAFailedLogin) {
  const auto decision = decide_upgrade({"/?token=wrong-wrong-wrong", "", "foxglove.websocket.v1"}, tokens, false);
  ASSERT_TRUE(std::holds_alternative<UpgradeRefused>(decision));
  EXPECT_TRUE(std::get<UpgradeRefused>(decision).failed_login);
}

} // namespace
} // namespace cdpr::gateway
