// The bind / token rule of the gateway options: off loopback the token is mandatory.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "cdpr/gateway/gateway_options.hpp"

namespace cdpr::gateway {
namespace {

TEST(GatewayOptions, LoopbackAddressesAreRecognised) {
  for (const char* address : {"127.0.0.1", "127.1.2.3", "::1", "::ffff:127.0.0.1", "localhost"}) {
    EXPECT_TRUE(is_loopback_address(address)) << address;
  }
  for (const char* address : {"0.0.0.0", "10.0.0.5", "::", "fe80::1", "::ffff:10.0.0.1", "128.0.0.1", "", "127.0.0"}) {
    EXPECT_FALSE(is_loopback_address(address)) << address;
  }
}

TEST(GatewayOptions, LoopbackRunsWithoutTokens) {
  GatewayOptions options;
  options.bind_address = "127.0.0.1";
  EXPECT_NO_THROW(require_tokens_off_loopback(options, false));
}

TEST(GatewayOptions, AnyOtherAddressNeedsATokenAndTheErrorNamesIt) {
  GatewayOptions options;
  options.bind_address = "0.0.0.0";
  options.allow_anonymous_viewers = true;
  try {
    require_tokens_off_loopback(options, false);
    FAIL() << "0.0.0.0 without tokens was accepted";
  } catch (const std::invalid_argument& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("--bind 0.0.0.0"), std::string::npos) << text;
    EXPECT_NE(text.find("--tokens"), std::string::npos) << text;
    EXPECT_NE(text.find("--allow-anonymous-viewers"), std::string::npos) << text;
  }
  EXPECT_NO_THROW(require_tokens_off_loopback(options, true));
  options.bind_address = "10.20.0.7";
  options.allow_anonymous_viewers = false;
  EXPECT_THROW(require_tokens_off_loopback(options, false), std::invalid_argument);
}

}  // namespace
}  // namespace cdpr::gateway
