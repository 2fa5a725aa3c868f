#include <atomic>
#include <thread>

#include "example_cell_messages.hpp"
#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

// A well-behaved client, subscribed to /cell/snapshot, counting snapshots on its own thread.
class SnapshotWatcher {
public:
  SnapshotWatcher(std::uint16_t port, const std::string& token) {
    auto result = FoxgloveTestClient::connect(port, token);
    if (!result.client) {
      ADD_FAILURE() << "watcher: " << result.error;
      return;
    }
    client_ = std::move(result.client);
    const auto advertise = client_->read_op("advertise", 5s);
    if (!advertise || !client_->subscribe(1, FoxgloveTestClient::channel_id(*advertise, "/cell/snapshot"))) {
      ADD_FAILURE() << "watcher: no advertise";
      return;
    }
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        if (client_->read_message_data(1, 2s)) {
          received_.fetch_add(1);
        } else {
          failed_.store(true);
          return;
        }
      }
    });
  }
  ~SnapshotWatcher() {
    stop_.store(true);
    if (thread_.joinable()) {
      thread_.join();
    }
  }
  SnapshotWatcher(const SnapshotWatcher&) = delete;
  SnapshotWatcher& operator=(const SnapshotWatcher&) = delete;

  // Snapshots received during the next `window`.
  int count_during(std::chrono::milliseconds window) {
    const int before = received_.load();
    std::this_thread::sleep_for(window);
    return received_.load() - before;
  }
  [[nodiscard]] bool failed() const { return failed_.load(); }

private:
  std::unique_ptr<FoxgloveTestClient> client_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::atomic<int> received_{0};
};

class RobustnessTest : public GatewayFixture {
protected:
  void SetUp() override {
    GatewayFixture::SetUp();
    watcher_ = std::make_unique<SnapshotWatcher>(server_->port(), viewer_token_);
  }
  void TearDown() override {
    watcher_.reset();
    GatewayFixture::TearDown();
  }

  // The misbehaving client is closed with `code` and a reason containing `reason`; the watcher
  // keeps receiving snapshots at about the fan-out rate (50 Hz) meanwhile.
  void expect_closed(FoxgloveTestClient& client, int code, const std::string& reason) {
    const auto frame = client.read_until_closed(5s);
    ASSERT_EQ(frame.kind, FoxgloveTestClient::Frame::Kind::closed) << "frame kind " << static_cast<int>(frame.kind);
    EXPECT_EQ(frame.close_code, code) << frame.close_reason;
    EXPECT_NE(frame.close_reason.find(reason), std::string::npos) << frame.close_reason;
    expect_watcher_healthy();
  }

  void expect_watcher_healthy() {
    const int received = watcher_->count_during(1000ms);
    EXPECT_GE(received, 20) << "the well-behaved client was disturbed (50 Hz expected)";
    EXPECT_FALSE(watcher_->failed());
  }

  std::unique_ptr<SnapshotWatcher> watcher_;
};

TEST_F(RobustnessTest, MalformedJsonClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->send_text("{\"op\": \"subscribe\", "));
  expect_closed(*bad.client, 1008, "malformed JSON");
}

TEST_F(RobustnessTest, UnknownOpClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->send_text(R"({"op":"selfDestruct"})"));
  expect_closed(*bad.client, 1008, "unknown op");
}

TEST_F(RobustnessTest, SubscribingToAnUnknownChannelClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->subscribe(1, 999));
  expect_closed(*bad.client, 1008, "unknown channel id 999");
}

TEST_F(RobustnessTest, BadProtobufClosesThatClientAndForwardsNothing) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->advertise(1, "/operator/teleop", "cdpr.hmi.TeleopInput"));
  ASSERT_TRUE(bad.client->publish_raw(1, std::string("\x0a\xff\xff\xff\xff\x0f garbage", 14)));
  expect_closed(*bad.client, 1003, "bad protobuf on /operator/teleop");
  EXPECT_TRUE(source_->commands().empty());
}

TEST_F(RobustnessTest, MessageOnAnUnadvertisedClientChannelClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->publish(77, example_teleop(1, true)));
  expect_closed(*bad.client, 1008, "unknown client channel 77");
  EXPECT_TRUE(source_->commands().empty());
}

TEST_F(RobustnessTest, UnknownBinaryOpcodeClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->send_binary(std::string("\x09\x01\x00\x00\x00", 5)));
  expect_closed(*bad.client, 1003, "unsupported binary opcode 9");
}

TEST_F(RobustnessTest, OversizeTextMessageClosesThatClient) {
  auto bad = connect(operator_token_);
  const std::string huge = R"({"op":"subscribe","subscriptions":[],"padding":")" + std::string(70 * 1024, 'x') + "\"}";
  ASSERT_TRUE(bad.client->send_text(huge));
  expect_closed(*bad.client, 1009, "exceeds 65536");
}

TEST_F(RobustnessTest, OversizeBinaryMessageClosesThatClient) {
  auto bad = connect(operator_token_);
  ASSERT_TRUE(bad.client->advertise(1, "/operator/program", "cdpr.hmi.ProgramCommand"));
  // Beast refuses frames over read_message_max from their header and closes with 1009; the rest of
  // the frame still in flight may turn the close into a connection reset on the client side.
  bad.client->publish_raw(1, std::string(2 * 1024 * 1024, 'x'));
  const auto frame = bad.client->read_until_closed(5s);
  ASSERT_NE(frame.kind, FoxgloveTestClient::Frame::Kind::timeout) << "the oversize client was not disconnected";
  if (frame.kind == FoxgloveTestClient::Frame::Kind::closed) {
    EXPECT_EQ(frame.close_code, 1009);
  }
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (server_->client_count() > 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(server_->client_count(), 1U);
  EXPECT_TRUE(source_->commands().empty());
  expect_watcher_healthy();
}

TEST_F(RobustnessTest, ProgramOfOneMebibyteIsAccepted) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client->advertise(1, "/operator/program", "cdpr.hmi.ProgramCommand"));
  hmi::ProgramCommand load;
  load.set_action(hmi::PROGRAM_ACTION_LOAD_TEXT);
  load.set_program_name("big");
  load.set_program_text(std::string(1024 * 1024, 'G'));
  ASSERT_TRUE(op.client->publish(1, load));
  ASSERT_TRUE(source_->wait_for_commands(1, 5s));
  load.set_program_text(std::string(1024 * 1024 + 1, 'G'));
  ASSERT_TRUE(op.client->publish(1, load));
  const auto status = op.client->read_op("status", 3s);
  ASSERT_TRUE(status);
  EXPECT_NE(status->at("message").get<std::string>().find("longer than"), std::string::npos);
}

TEST_F(RobustnessTest, FloodClosesThatClient) {
  auto bad = connect(operator_token_);
  for (int i = 0; i < 2000; ++i) {
    if (!bad.client->send_text(R"({"op":"unsubscribe","subscriptionIds":[]})")) {
      break; // already closed by the server
    }
  }
  expect_closed(*bad.client, 1008, "rate limit exceeded");
}

TEST_F(RobustnessTest, ViewerCommandFloodIsRateLimitedToo) {
  auto bad = connect(viewer_token_);
  ASSERT_TRUE(bad.client->advertise(1, "/operator/teleop", "cdpr.hmi.TeleopInput"));
  for (int i = 0; i < 2000; ++i) {
    if (!bad.client->publish(1, example_teleop(static_cast<std::uint64_t>(i), true))) {
      break;
    }
  }
  expect_closed(*bad.client, 1008, "rate limit exceeded");
  EXPECT_TRUE(source_->commands().empty());
}

using SlowClientTest = GatewayFixture;

// The slow client never reads; its send queue grows until the gateway drops it.
TEST_F(SlowClientTest, SlowClientIsDroppedWithoutStallingOthers) {
  GatewayOptions options;
  options.snapshot_rate = 50.0;
  // Above what a client is sent at once on connecting (serverInfo, the advertise of every channel
  // with its schema, the Foxglove well-known ones included), far below 40 kB snapshots at 100 Hz.
  options.limits.max_send_queue_bytes = 1024 * 1024;
  SyntheticCellSource::Options source_options;
  source_options.snapshot_rate = 100.0;
  source_options.plate_count = 400; // ~40 kB snapshots: 2 MB/s towards each client
  start_server(options, source_options);
  SnapshotWatcher watcher(server_->port(), viewer_token_);

  FoxgloveTestClient::ConnectOptions slow_options;
  slow_options.target = "/?token=" + viewer_token_;
  slow_options.receive_buffer_bytes = 4096;
  auto slow = FoxgloveTestClient::connect(server_->port(), slow_options);
  ASSERT_TRUE(slow.client) << slow.error;
  ASSERT_TRUE(slow.client->subscribe(1, 1)); // /cell/snapshot, then never read
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (server_->client_count() > 1 && std::chrono::steady_clock::now() < deadline) {
    // Thresholds leave room for a loaded CI machine; a stalled fan-out would give 0.
    EXPECT_GE(watcher.count_during(500ms), 8) << "the well-behaved client stalled";
  }
  EXPECT_EQ(server_->client_count(), 1U) << "the slow client was not dropped";
  EXPECT_GE(watcher.count_during(1000ms), 25);
  EXPECT_FALSE(watcher.failed());
}

} // namespace
} // namespace cdpr::gateway::testing
