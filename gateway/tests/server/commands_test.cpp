#include "example_cell_messages.hpp"
#include "gateway_fixture.hpp"

namespace cdpr::gateway::testing {
namespace {

using CommandsTest = GatewayFixture;

constexpr std::uint32_t client_channel = 1;

// Expects a status error whose message contains `text`.
void expect_status_error(FoxgloveTestClient& client, const std::string& text) {
  const auto status = client.read_op("status", 3s);
  ASSERT_TRUE(status) << "no status message";
  EXPECT_EQ(status->at("level"), 2);
  EXPECT_NE(status->at("message").get<std::string>().find(text), std::string::npos) << status->at("message");
}

TEST_F(CommandsTest, ViewerTeleopIsRefusedAndNothingReachesTheBridge) {
  auto viewer = connect(viewer_token_);
  ASSERT_TRUE(viewer.client);
  advertise_client_topic(viewer, "/operator/teleop", "cdpr.hmi.TeleopInput");
  ASSERT_TRUE(viewer.client->publish(client_channel, example_teleop(1, true)));
  expect_status_error(*viewer.client, "operator or maintainer role");
  EXPECT_FALSE(source_->wait_for_commands(1, 300ms));
}

TEST_F(CommandsTest, OperatorTeleopReachesTheBridgeWithTheIssuer) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  advertise_client_topic(op, "/operator/teleop", "cdpr.hmi.TeleopInput");
  ASSERT_TRUE(op.client->publish(client_channel, example_teleop(1, true)));
  ASSERT_TRUE(source_->wait_for_commands(1, 3s));
  const auto commands = source_->commands();
  ASSERT_EQ(commands.size(), 1U);
  const auto* teleop = std::get_if<hmi::TeleopInput>(&commands[0].payload);
  ASSERT_NE(teleop, nullptr);
  EXPECT_TRUE(teleop->dead_man());
  EXPECT_EQ(teleop->twist_size(), 6);
  EXPECT_DOUBLE_EQ(teleop->twist(0), 0.5);
  EXPECT_EQ(commands[0].issuer.identity.name, "olga");
  EXPECT_EQ(commands[0].issuer.identity.role, Role::operator_);
}

TEST_F(CommandsTest, ViewerWithTokenMaySendEstop) {
  auto viewer = connect(viewer_token_);
  ASSERT_TRUE(viewer.client);
  advertise_client_topic(viewer, "/operator/safety", "cdpr.hmi.SafetyCommand");
  auto estop = example_safety_command(hmi::SAFETY_ACTION_ESTOP);
  estop.set_operator_name("somebody-else");
  ASSERT_TRUE(viewer.client->publish(client_channel, estop));
  ASSERT_TRUE(source_->wait_for_commands(1, 3s));
  const auto commands_1 = source_->commands();
  ASSERT_GT(commands_1.size(), 0U);
  const auto* safety = std::get_if<hmi::SafetyCommand>(&commands_1[0].payload);
  ASSERT_NE(safety, nullptr);
  EXPECT_EQ(safety->action(), hmi::SAFETY_ACTION_ESTOP);
  EXPECT_EQ(safety->operator_name(), "vera"); // the authenticated name, not the client's
}

TEST_F(CommandsTest, AnonymousViewerMayNotSendEstop) {
  GatewayOptions options;
  options.allow_anonymous_viewers = true;
  start_server(options, SyntheticCellSource::Options{});
  auto result = FoxgloveTestClient::connect(server_->port(), FoxgloveTestClient::ConnectOptions{});
  ASSERT_TRUE(result.client);
  ASSERT_TRUE(result.client->advertise(client_channel, "/operator/safety", "cdpr.hmi.SafetyCommand"));
  ASSERT_TRUE(result.client->publish(client_channel, example_safety_command(hmi::SAFETY_ACTION_ESTOP)));
  expect_status_error(*result.client, "anonymous");
  EXPECT_FALSE(source_->wait_for_commands(1, 300ms));
}

TEST_F(CommandsTest, ResetNeedsTheMaintainerRole) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  advertise_client_topic(op, "/operator/safety", "cdpr.hmi.SafetyCommand");
  ASSERT_TRUE(op.client->publish(client_channel, example_safety_command(hmi::SAFETY_ACTION_RESET)));
  expect_status_error(*op.client, "maintainer");
  EXPECT_FALSE(source_->wait_for_commands(1, 300ms));

  auto maintainer = connect(maintainer_token_);
  ASSERT_TRUE(maintainer.client);
  advertise_client_topic(maintainer, "/operator/safety", "cdpr.hmi.SafetyCommand");
  ASSERT_TRUE(maintainer.client->publish(client_channel, example_safety_command(hmi::SAFETY_ACTION_RESET)));
  ASSERT_TRUE(source_->wait_for_commands(1, 3s));
  const auto commands_2 = source_->commands();
  ASSERT_GT(commands_2.size(), 0U);
  const auto* reset = std::get_if<hmi::SafetyCommand>(&commands_2[0].payload);
  ASSERT_NE(reset, nullptr);
  EXPECT_EQ(reset->action(), hmi::SAFETY_ACTION_RESET);
  EXPECT_EQ(reset->operator_name(), "max");
}

TEST_F(CommandsTest, OperatorMagnetProgramAndIoCommandsAreForwarded) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  ASSERT_TRUE(op.client->advertise(1, "/operator/magnets", "cdpr.hmi.MagnetCommand"));
  ASSERT_TRUE(op.client->advertise(2, "/operator/program", "cdpr.hmi.ProgramCommand"));
  ASSERT_TRUE(op.client->advertise(3, "/operator/io", "cdpr.hmi.IoCommand"));
  ASSERT_TRUE(op.client->publish(1, example_magnet_command()));
  ASSERT_TRUE(op.client->publish(2, example_program_command()));
  ASSERT_TRUE(op.client->publish(3, example_io_command()));
  ASSERT_TRUE(source_->wait_for_commands(3, 3s));
  const auto commands = source_->commands();
  EXPECT_TRUE(std::holds_alternative<hmi::MagnetCommand>(commands[0].payload));
  EXPECT_TRUE(std::holds_alternative<hmi::ProgramCommand>(commands[1].payload));
  EXPECT_TRUE(std::holds_alternative<hmi::IoCommand>(commands[2].payload));
}

TEST_F(CommandsTest, InvalidTeleopTwistIsRefused) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  advertise_client_topic(op, "/operator/teleop", "cdpr.hmi.TeleopInput");
  auto input = example_teleop(1, true);
  input.set_twist(0, 1.5);
  ASSERT_TRUE(op.client->publish(client_channel, input));
  expect_status_error(*op.client, "[-1, 1]");
  EXPECT_FALSE(source_->wait_for_commands(1, 300ms));
}

TEST_F(CommandsTest, AdvertiseOfAnUnknownTopicOrWrongSchemaIsAStatusError) {
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  ASSERT_TRUE(op.client->advertise(1, "/operator/launch_missiles", "cdpr.hmi.TeleopInput"));
  expect_status_error(*op.client, "cannot publish");
  ASSERT_TRUE(op.client->advertise(2, "/operator/teleop", "cdpr.hmi.MagnetCommand"));
  expect_status_error(*op.client, "schemaName");
}

TEST_F(CommandsTest, SecondOperatorIsRefusedTheTeleopLeaseUntilReleased) {
  GatewayOptions options;
  options.teleop_lease_timeout = 5000ms; // Olga sends no periodic input in this test
  start_server(options, SyntheticCellSource::Options{});
  auto olga = connect(operator_token_);
  auto otto = connect(second_operator_token_);
  ASSERT_TRUE(olga.client && otto.client);
  advertise_client_topic(olga, "/operator/teleop", "cdpr.hmi.TeleopInput");
  advertise_client_topic(otto, "/operator/teleop", "cdpr.hmi.TeleopInput");

  ASSERT_TRUE(olga.client->publish(client_channel, example_teleop(1, true)));
  ASSERT_TRUE(source_->wait_for_commands(1, 3s));
  ASSERT_TRUE(otto.client->publish(client_channel, example_teleop(1, true)));
  expect_status_error(*otto.client, "held by 'olga'");
  EXPECT_FALSE(source_->wait_for_commands(2, 300ms));

  // Olga's session state says she holds it.
  ASSERT_TRUE(olga.client->subscribe(9, olga.channel("/gateway/session")));
  const auto data = olga.client->read_message_data(9, 2s);
  ASSERT_TRUE(data);
  hmi::SessionState state;
  ASSERT_TRUE(state.ParseFromString(data->payload));
  EXPECT_TRUE(state.lease_held_by_you());
  EXPECT_EQ(state.lease_holder(), "olga");

  // Releasing the dead-man releases the lease; then Otto gets it.
  ASSERT_TRUE(olga.client->publish(client_channel, example_teleop(2, false)));
  ASSERT_TRUE(source_->wait_for_commands(2, 3s));
  ASSERT_TRUE(otto.client->publish(client_channel, example_teleop(2, true)));
  ASSERT_TRUE(source_->wait_for_commands(3, 3s));
  EXPECT_EQ(source_->commands()[2].issuer.identity.name, "otto");
}

TEST_F(CommandsTest, StaleTeleopReleasesTheLeaseAndStops) {
  auto olga = connect(operator_token_);
  ASSERT_TRUE(olga.client);
  advertise_client_topic(olga, "/operator/teleop", "cdpr.hmi.TeleopInput");
  ASSERT_TRUE(olga.client->publish(client_channel, example_teleop(1, true)));
  // No more input: after the lease timeout (250 ms) the gateway forwards a stop.
  ASSERT_TRUE(source_->wait_for_commands(2, 3s));
  const auto commands_3 = source_->commands();
  ASSERT_GT(commands_3.size(), 1U);
  const auto* stop = std::get_if<hmi::TeleopInput>(&commands_3[1].payload);
  ASSERT_NE(stop, nullptr);
  EXPECT_FALSE(stop->dead_man());
  for (const double value : stop->twist()) {
    EXPECT_EQ(value, 0.0);
  }
  auto otto = connect(second_operator_token_);
  advertise_client_topic(otto, "/operator/teleop", "cdpr.hmi.TeleopInput");
  ASSERT_TRUE(otto.client->publish(client_channel, example_teleop(1, true)));
  ASSERT_TRUE(source_->wait_for_commands(3, 3s));
  EXPECT_EQ(source_->commands()[2].issuer.identity.name, "otto");
}

TEST_F(CommandsTest, DisconnectReleasesTheLeaseAndStops) {
  {
    auto olga = connect(operator_token_);
    ASSERT_TRUE(olga.client);
    advertise_client_topic(olga, "/operator/teleop", "cdpr.hmi.TeleopInput");
    ASSERT_TRUE(olga.client->publish(client_channel, example_teleop(1, true)));
    ASSERT_TRUE(source_->wait_for_commands(1, 3s));
  } // the client goes away without a close handshake
  ASSERT_TRUE(source_->wait_for_commands(2, 3s));
  const auto commands_4 = source_->commands();
  ASSERT_GT(commands_4.size(), 1U);
  const auto* stop = std::get_if<hmi::TeleopInput>(&commands_4[1].payload);
  ASSERT_NE(stop, nullptr);
  EXPECT_FALSE(stop->dead_man());
}

TEST_F(CommandsTest, BridgeUnavailableIsReportedToTheClient) {
  SyntheticCellSource::Options source_options;
  source_options.answer = CommandStatus::unavailable;
  start_server(GatewayOptions{}, source_options);
  auto op = connect(operator_token_);
  ASSERT_TRUE(op.client);
  advertise_client_topic(op, "/operator/magnets", "cdpr.hmi.MagnetCommand");
  ASSERT_TRUE(op.client->publish(client_channel, example_magnet_command()));
  expect_status_error(*op.client, "cell unavailable");
}

} // namespace
} // namespace cdpr::gateway::testing
