#include "cdpr/gateway/foxglove_protocol.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace cdpr::gateway::foxglove {
namespace {

TEST(FoxgloveProtocol, MessageDataHeaderIsLittleEndian) {
  const auto header = encode_message_data_header(0x04030201U, 0x0C0B0A0908070605ULL);
  const std::array<std::uint8_t, 13> expected{0x01, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06,
                                              0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C};
  EXPECT_EQ(header, expected);
}

TEST(FoxgloveProtocol, EncodesStatusAndAdvertise) {
  const auto status = nlohmann::json::parse(encode_status(StatusLevel::warning, "careful"));
  EXPECT_EQ(status, (nlohmann::json{{"op", "status"}, {"level", 1}, {"message", "careful"}}));
  const auto advertise =
      nlohmann::json::parse(encode_advertise({{3, "/cell/snapshot", "protobuf", "cdpr.hmi.CellSnapshot", "AAAA"}}));
  EXPECT_EQ(advertise.at("op"), "advertise");
  const auto& channel = advertise.at("channels").at(0);
  EXPECT_EQ(channel.at("id"), 3);
  EXPECT_EQ(channel.at("topic"), "/cell/snapshot");
  EXPECT_EQ(channel.at("encoding"), "protobuf");
  EXPECT_EQ(channel.at("schemaName"), "cdpr.hmi.CellSnapshot");
  EXPECT_EQ(channel.at("schema"), "AAAA");
}

TEST(FoxgloveProtocol, StatusWithInvalidUtf8DoesNotThrow) {
  EXPECT_NO_THROW((void)encode_status(StatusLevel::error, std::string("bad \xff byte")));
}

TEST(FoxgloveProtocol, ParsesSubscribeAndUnsubscribe) {
  const auto subscribe = parse_client_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":5}]})");
  ASSERT_TRUE(std::holds_alternative<Subscribe>(subscribe));
  EXPECT_EQ(std::get<Subscribe>(subscribe).subscriptions.at(0).channel_id, 5U);
  const auto unsubscribe = parse_client_text(R"({"op":"unsubscribe","subscriptionIds":[1,2]})");
  ASSERT_TRUE(std::holds_alternative<Unsubscribe>(unsubscribe));
  EXPECT_EQ(std::get<Unsubscribe>(unsubscribe).subscription_ids, (std::vector<std::uint32_t>{1, 2}));
}

TEST(FoxgloveProtocol, ParsesClientAdvertiseAndUnadvertise) {
  const auto advertise = parse_client_text(
      R"({"op":"advertise","channels":[{"id":2,"topic":"/operator/teleop","encoding":"protobuf","schemaName":"cdpr.hmi.TeleopInput"}]})");
  ASSERT_TRUE(std::holds_alternative<ClientAdvertise>(advertise));
  EXPECT_EQ(std::get<ClientAdvertise>(advertise).channels.at(0).schema_name, "cdpr.hmi.TeleopInput");
  const auto unadvertise = parse_client_text(R"({"op":"unadvertise","channelIds":[2]})");
  ASSERT_TRUE(std::holds_alternative<ClientUnadvertise>(unadvertise));
}

TEST(FoxgloveProtocol, MalformedMessagesAreProtocolErrors) {
  for (const char* text : {"{", "[]", R"({"op":5})", R"({"op":"subscribe"})",
                           R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
                           R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})",
                           R"({"op":"unsubscribe","subscriptionIds":["1"]})", R"({"op":"reboot"})"}) {
    EXPECT_TRUE(std::holds_alternative<ProtocolError>(parse_client_text(text))) << text;
  }
  EXPECT_TRUE(std::holds_alternative<UnsupportedOperation>(parse_client_text(R"({"op":"getParameters"})")));
}

TEST(FoxgloveProtocol, ParsesClientBinaryMessages) {
  const std::vector<std::uint8_t> frame{0x01, 0x07, 0x00, 0x00, 0x00, 0xAA, 0xBB};
  const auto message = parse_client_binary(frame);
  ASSERT_TRUE(std::holds_alternative<ClientMessageData>(message));
  EXPECT_EQ(std::get<ClientMessageData>(message).channel_id, 7U);
  EXPECT_EQ(std::get<ClientMessageData>(message).payload.size(), 2U);
  EXPECT_TRUE(std::holds_alternative<ProtocolError>(parse_client_binary(std::vector<std::uint8_t>{0x01, 0x07})));
  EXPECT_TRUE(std::holds_alternative<ProtocolError>(parse_client_binary(std::vector<std::uint8_t>{0x02, 0, 0, 0, 0})));
  EXPECT_TRUE(std::holds_alternative<ProtocolError>(parse_client_binary(std::vector<std::uint8_t>{})));
}

} // namespace
} // namespace cdpr::gateway::foxglove
