#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>

#include <set>

#include "cdpr/gateway/base64.hpp"
#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

namespace pb = google::protobuf;

using ChannelsTest = GatewayFixture;

// Decodes payloads with nothing but the schema the server advertised.
class AdvertisedSchema {
public:
  explicit AdvertisedSchema(const nlohmann::json& channel) {
    EXPECT_EQ(channel.at("encoding"), "protobuf");
    const auto bytes = base64_decode(channel.at("schema").get<std::string>());
    EXPECT_TRUE(bytes);
    pb::FileDescriptorSet set;
    EXPECT_TRUE(bytes && set.ParseFromString(*bytes));
    for (const auto& file : set.file()) {
      EXPECT_NE(pool_.BuildFile(file), nullptr) << file.name();
    }
    descriptor_ = pool_.FindMessageTypeByName(channel.at("schemaName").get<std::string>());
    EXPECT_NE(descriptor_, nullptr) << channel.at("schemaName");
  }

  std::unique_ptr<pb::Message> decode(const std::string& payload) {
    if (descriptor_ == nullptr) {
      return nullptr;
    }
    std::unique_ptr<pb::Message> message(factory_.GetPrototype(descriptor_)->New());
    if (!message->ParseFromString(payload)) {
      return nullptr;
    }
    return message;
  }

private:
  pb::DescriptorPool pool_;
  pb::DynamicMessageFactory factory_;
  const pb::Descriptor* descriptor_ = nullptr;
};

const nlohmann::json& channel_named(const nlohmann::json& advertise, const std::string& topic) {
  for (const auto& channel : advertise.at("channels")) {
    if (channel.at("topic") == topic) {
      return channel;
    }
  }
  throw std::runtime_error("not advertised: " + topic);
}

TEST_F(ChannelsTest, AdvertisesEveryHmiChannelWithProtobufSchemas) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  std::set<std::string> topics;
  std::set<std::uint32_t> ids;
  for (const auto& channel : connected.advertise.at("channels")) {
    topics.insert(channel.at("topic").get<std::string>());
    ids.insert(channel.at("id").get<std::uint32_t>());
    EXPECT_EQ(channel.at("encoding"), "protobuf");
    const auto schema_name = channel.at("schemaName").get<std::string>();
    EXPECT_TRUE(schema_name.starts_with("cdpr.hmi.") || schema_name.starts_with("foxglove.")) << schema_name;
  }
  EXPECT_EQ(topics, (std::set<std::string>{"/cell/snapshot", "/cell/geometry", "/cell/program", "/cell/parts",
                                           "/gateway/session", "/tf", "/cell/scene", "/cell/pose_estimate",
                                           "/cell/pose_setpoint", "/cell/safety", "/cell/motion", "/log"}));
  EXPECT_EQ(ids.size(), 12U);
  EXPECT_EQ(channel_named(connected.advertise, "/log").at("schemaName"), "foxglove.Log");
  EXPECT_EQ(channel_named(connected.advertise, "/cell/snapshot").at("schemaName"), "cdpr.hmi.CellSnapshot");
  EXPECT_EQ(channel_named(connected.advertise, "/tf").at("schemaName"), "foxglove.FrameTransforms");
  EXPECT_EQ(channel_named(connected.advertise, "/cell/scene").at("schemaName"), "foxglove.SceneUpdate");
  EXPECT_EQ(channel_named(connected.advertise, "/cell/pose_estimate").at("schemaName"), "foxglove.PoseInFrame");
}

TEST_F(ChannelsTest, SnapshotDecodesWithTheAdvertisedSchema) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  const auto& channel = channel_named(connected.advertise, "/cell/snapshot");
  AdvertisedSchema schema(channel);
  ASSERT_TRUE(connected.client->subscribe(42, channel.at("id").get<std::uint32_t>()));
  const auto data = connected.client->read_message_data(42, 5s);
  ASSERT_TRUE(data);
  const auto message = schema.decode(data->payload);
  ASSERT_TRUE(message);

  const auto* descriptor = message->GetDescriptor();
  const auto* reflection = message->GetReflection();
  const auto* cables = descriptor->FindFieldByName("cables");
  ASSERT_NE(cables, nullptr);
  EXPECT_EQ(reflection->FieldSize(*message, cables), 8);
  const auto& cable = reflection->GetRepeatedMessage(*message, cables, 0);
  const auto* tension = cable.GetDescriptor()->FindFieldByName("tension");
  EXPECT_DOUBLE_EQ(cable.GetReflection()->GetDouble(cable, tension), 400.0);
  const auto stamp = reflection->GetUInt64(*message, descriptor->FindFieldByName("stamp_ns"));
  EXPECT_EQ(data->log_time_ns, stamp);
  const auto& safety = reflection->GetMessage(*message, descriptor->FindFieldByName("safety"));
  const auto* state = safety.GetDescriptor()->FindFieldByName("state");
  EXPECT_EQ(safety.GetReflection()->GetEnum(safety, state)->name(), "SAFETY_STATE_OPERATIONAL");
}

TEST_F(ChannelsTest, SnapshotsAreDecimatedToTheConfiguredRate) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  ASSERT_TRUE(connected.client->subscribe(1, connected.channel("/cell/snapshot")));
  ASSERT_TRUE(connected.client->read_message_data(1, 5s)); // first one
  const auto published_before = source_->snapshots_published();
  const auto start = std::chrono::steady_clock::now();
  int received = 0;
  while (std::chrono::steady_clock::now() - start < 1s) {
    if (connected.client->read_message_data(1, 1s)) {
      ++received;
    }
  }
  const auto published = source_->snapshots_published() - published_before;
  // The source publishes at 200 Hz, the gateway forwards at 50 Hz (generous band for loaded CI).
  EXPECT_GE(received, 25);
  EXPECT_LE(received, 56);
  EXPECT_GT(published, static_cast<std::uint64_t>(received));
}

TEST_F(ChannelsTest, GeometryAndProgramArriveRightAfterSubscribing) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  ASSERT_TRUE(connected.client->subscribe(5, connected.channel("/cell/geometry")));
  const auto geometry_data = connected.client->read_message_data(5, 2s);
  ASSERT_TRUE(geometry_data);
  hmi::CellGeometry geometry;
  ASSERT_TRUE(geometry.ParseFromString(geometry_data->payload));
  EXPECT_EQ(geometry.cables_size(), 8);
  EXPECT_EQ(geometry.cell_name(), "romp");

  ASSERT_TRUE(connected.client->subscribe(6, connected.channel("/cell/program")));
  const auto program_data = connected.client->read_message_data(6, 2s);
  ASSERT_TRUE(program_data);
  hmi::ProgramText program;
  ASSERT_TRUE(program.ParseFromString(program_data->payload));
  EXPECT_EQ(program.name(), "pick_and_place");
}

TEST_F(ChannelsTest, PartEventsAreForwarded) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  ASSERT_TRUE(connected.client->subscribe(7, connected.channel("/cell/parts")));
  const auto data = connected.client->read_message_data(7, 3s);
  ASSERT_TRUE(data);
  hmi::PartEvent event;
  ASSERT_TRUE(event.ParseFromString(data->payload));
  EXPECT_EQ(event.kind(), hmi::PART_EVENT_PICKED);
  EXPECT_GE(event.plate_id(), 100U);
}

TEST_F(ChannelsTest, UnsubscribeStopsTheData) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  ASSERT_TRUE(connected.client->subscribe(3, connected.channel("/cell/snapshot")));
  ASSERT_TRUE(connected.client->read_message_data(3, 2s));
  ASSERT_TRUE(connected.client->send_text(R"({"op":"unsubscribe","subscriptionIds":[3]})"));
  // Drain what was in flight, then nothing more for subscription 3 (session data checks liveness).
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(connected.client->subscribe(4, connected.channel("/gateway/session")));
  int snapshots_after = 0;
  for (;;) {
    const auto frame = connected.client->read(2s);
    ASSERT_EQ(frame.kind, FoxgloveTestClient::Frame::Kind::binary);
    const auto subscription = static_cast<std::uint8_t>(frame.data[1]);
    if (subscription == 4) {
      break;
    }
    ++snapshots_after;
    ASSERT_LT(snapshots_after, 20) << "snapshots keep coming after unsubscribe";
  }
  EXPECT_FALSE(connected.client->read_message_data(3, 300ms));
}

TEST_F(ChannelsTest, DuplicateSubscriptionIdIsAStatusError) {
  auto connected = connect(viewer_token_);
  ASSERT_TRUE(connected.client);
  ASSERT_TRUE(connected.client->subscribe(3, connected.channel("/cell/snapshot")));
  ASSERT_TRUE(connected.client->subscribe(3, connected.channel("/cell/geometry")));
  const auto status = connected.client->read_op("status", 2s);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->at("level"), 2);
  EXPECT_NE(status->at("message").get<std::string>().find("already in use"), std::string::npos);
  EXPECT_TRUE(connected.client->read_message_data(3, 2s)); // the first one still works
}

} // namespace
} // namespace cdpr::gateway::testing
