// The golden files of tests/data/hmi: decoded with nothing but their FileDescriptorSet, compared
// with the manifest and with known field values, and checked to be up to date with the generator.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cdpr/gateway/channel_catalog.hpp"
#include "cdpr/proto/hmi.pb.h"
#include "golden_catalog.hpp"

namespace cdpr::gateway::testing {
namespace {

namespace pb = google::protobuf;

const std::filesystem::path golden_dir = CDPR_GOLDEN_DIR;

std::string read_file(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream content;
  content << file.rdbuf();
  return content.str();
}

class GoldenMessagesTest : public ::testing::Test {
protected:
  void SetUp() override {
    manifest_ = nlohmann::json::parse(read_file(golden_dir / golden_manifest_file), nullptr, false);
    ASSERT_FALSE(manifest_.is_discarded()) << "cannot read " << golden_dir / golden_manifest_file;
    pb::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromString(read_file(golden_dir / manifest_.at("descriptorSet").get<std::string>())));
    for (const auto& file : set.file()) {
      ASSERT_NE(pool_.BuildFile(file), nullptr);
    }
  }

  const nlohmann::json& entry(const std::string& name) const {
    for (const auto& message : manifest_.at("messages")) {
      if (message.at("name") == name) {
        return message;
      }
    }
    throw std::runtime_error("no golden message " + name);
  }

  std::unique_ptr<pb::Message> decode(const nlohmann::json& message) {
    const auto* descriptor = pool_.FindMessageTypeByName(message.at("schemaName").get<std::string>());
    EXPECT_NE(descriptor, nullptr);
    if (descriptor == nullptr) {
      return nullptr;
    }
    std::unique_ptr<pb::Message> decoded(factory_.GetPrototype(descriptor)->New());
    EXPECT_TRUE(decoded->ParseFromString(read_file(golden_dir / message.at("file").get<std::string>())));
    return decoded;
  }

  nlohmann::json manifest_;
  pb::DescriptorPool pool_;
  pb::DynamicMessageFactory factory_;
};

TEST_F(GoldenMessagesTest, EveryFileDecodesToItsManifestExpectation) {
  ASSERT_EQ(manifest_.at("messages").size(), 11U);
  for (const auto& message : manifest_.at("messages")) {
    SCOPED_TRACE(message.at("name").get<std::string>());
    const auto decoded = decode(message);
    ASSERT_TRUE(decoded);
    std::unique_ptr<pb::Message> expected(decoded->New());
    ASSERT_TRUE(pb::util::JsonStringToMessage(message.at("expected").dump(), expected.get()).ok());
    EXPECT_TRUE(pb::util::MessageDifferencer::Equals(*decoded, *expected));
  }
}

TEST_F(GoldenMessagesTest, SnapshotFieldsHaveTheirKnownValues) {
  const auto decoded = decode(entry("cell_snapshot"));
  ASSERT_TRUE(decoded);
  hmi::CellSnapshot snapshot;
  ASSERT_TRUE(snapshot.ParseFromString(decoded->SerializeAsString()));
  EXPECT_EQ(snapshot.stamp_ns(), 1'700'000'000'000'000'000ULL);
  EXPECT_EQ(snapshot.cables_size(), 8);
  EXPECT_DOUBLE_EQ(snapshot.cables(3).tension(), 475.0);
  EXPECT_DOUBLE_EQ(snapshot.cables(0).tension_max(), 3000.0);
  EXPECT_DOUBLE_EQ(snapshot.pose_setpoint().position().x(), 0.5);
  EXPECT_DOUBLE_EQ(snapshot.pose_setpoint().orientation().w(), 1.0);
  EXPECT_TRUE(snapshot.magnets(0).on());
  EXPECT_EQ(snapshot.magnets(0).plate_id(), 7U);
  EXPECT_EQ(snapshot.plates_size(), 3);
  EXPECT_DOUBLE_EQ(snapshot.payload().mass(), 18.6);
  EXPECT_EQ(snapshot.safety().state(), hmi::SAFETY_STATE_OPERATIONAL);
  EXPECT_EQ(snapshot.motion().running_line(), 12U);
  EXPECT_EQ(snapshot.motion().work_offset().code(), "G56");
  EXPECT_EQ(snapshot.motion().work_offset().work_piece(), "stand 2");
  EXPECT_DOUBLE_EQ(snapshot.motion().work_offset().origin().y(), 1.4);
  EXPECT_TRUE(snapshot.control().tda_feasible());
}

TEST_F(GoldenMessagesTest, OperatorMessagesHaveTheirKnownValues) {
  hmi::TeleopInput teleop;
  ASSERT_TRUE(teleop.ParseFromString(decode(entry("operator_teleop"))->SerializeAsString()));
  ASSERT_EQ(teleop.twist_size(), 6);
  EXPECT_DOUBLE_EQ(teleop.twist(1), -0.25);
  EXPECT_TRUE(teleop.dead_man());
  EXPECT_EQ(teleop.seq(), 17U);
  hmi::SafetyCommand safety;
  ASSERT_TRUE(safety.ParseFromString(decode(entry("operator_safety_estop"))->SerializeAsString()));
  EXPECT_EQ(safety.action(), hmi::SAFETY_ACTION_ESTOP);
}

TEST_F(GoldenMessagesTest, FilesAreUpToDateWithTheGenerator) {
  // Fails after a change of hmi.proto or of the example messages: regenerate with
  // cdpr-gateway-golden-generator tests/data/hmi
  const auto messages = golden_messages();
  for (const auto& golden : messages) {
    EXPECT_EQ(read_file(golden_dir / (golden.name + ".pb")), golden.message->SerializeAsString()) << golden.name;
  }
  EXPECT_EQ(read_file(golden_dir / golden_descriptor_set_file), hmi_descriptor_set());
  EXPECT_EQ(read_file(golden_dir / golden_manifest_file), golden_manifest(messages));
}

} // namespace
} // namespace cdpr::gateway::testing
