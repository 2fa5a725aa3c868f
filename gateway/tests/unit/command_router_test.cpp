#include "cdpr/gateway/command_router.hpp"

#include <gtest/gtest.h>

#include "example_cell_messages.hpp"

namespace cdpr::gateway {
namespace {

using namespace std::chrono_literals;

class RecordingBridge final : public CellBridge {
public:
  void start(CellDataSink& /*sink*/) override {}
  void stop() override {}
  CommandResult submit(const OperatorCommand& command) override {
    commands.push_back(command);
    return {answer, answer == CommandStatus::accepted ? "" : "drives off"};
  }
  std::vector<OperatorCommand> commands;
  CommandStatus answer = CommandStatus::accepted;
};

const auto t0 = CommandRouter::Clock::time_point{} + 1h;
const CommandIssuer viewer{1, {Role::viewer, "vera", true}};
const CommandIssuer anonymous{2, {Role::viewer, "anonymous", false}};
const CommandIssuer olga{3, {Role::operator_, "olga", true}};
const CommandIssuer otto{4, {Role::operator_, "otto", true}};
const CommandIssuer max{5, {Role::maintainer, "max", true}};

TEST(CommandRouter, RolesDecideWhatIsForwarded) {
  RecordingBridge bridge;
  CommandRouter router(bridge, 250ms, CommandLimits{});
  EXPECT_FALSE(router.route(viewer, testing::example_magnet_command(), t0).forwarded);
  EXPECT_FALSE(router.route(viewer, testing::example_teleop(1, true), t0).forwarded);
  EXPECT_TRUE(router.route(viewer, testing::example_safety_command(hmi::SAFETY_ACTION_ESTOP), t0).forwarded);
  EXPECT_FALSE(router.route(anonymous, testing::example_safety_command(hmi::SAFETY_ACTION_ESTOP), t0).forwarded);
  EXPECT_FALSE(router.route(olga, testing::example_safety_command(hmi::SAFETY_ACTION_RESET), t0).forwarded);
  EXPECT_TRUE(router.route(max, testing::example_safety_command(hmi::SAFETY_ACTION_RESET), t0).forwarded);
  EXPECT_TRUE(router.route(olga, testing::example_program_command(), t0).forwarded);
  EXPECT_TRUE(router.route(max, testing::example_io_command(), t0).forwarded);
  EXPECT_EQ(bridge.commands.size(), 4U);
  // The manual calibration is the maintainer's.
  const auto calibration = router.route(olga, testing::example_calibration_command(), t0);
  EXPECT_FALSE(calibration.forwarded);
  EXPECT_NE(calibration.refusal.find("maintainer"), std::string::npos) << calibration.refusal;
  EXPECT_FALSE(router.route(viewer, testing::example_calibration_command(), t0).forwarded);
  EXPECT_TRUE(router.route(max, testing::example_calibration_command(), t0).forwarded);
  EXPECT_EQ(bridge.commands.size(), 5U);
  EXPECT_TRUE(std::holds_alternative<hmi::CalibrationCommand>(bridge.commands.back().payload));
  // Without the confirmation of the home stops, or with a torque out of range, nothing is sent.
  auto unconfirmed = testing::example_calibration_command();
  unconfirmed.set_home_confirmed(false);
  const auto refused = router.route(max, unconfirmed, t0);
  EXPECT_FALSE(refused.forwarded);
  EXPECT_NE(refused.refusal.find("home_confirmed"), std::string::npos) << refused.refusal;
  auto too_strong = testing::example_calibration_command();
  too_strong.set_torque(50.0);
  EXPECT_FALSE(router.route(max, too_strong, t0).forwarded);
  EXPECT_EQ(bridge.commands.size(), 5U);
}

TEST(CommandRouter, ValidationRefusesBadContent) {
  RecordingBridge bridge;
  CommandRouter router(bridge, 250ms, CommandLimits{});
  hmi::ProgramCommand unspecified;
  EXPECT_FALSE(router.route(olga, unspecified, t0).forwarded);
  auto move_to = testing::example_program_command();
  move_to.mutable_target()->mutable_orientation()->set_w(3.0);
  EXPECT_NE(router.route(olga, move_to, t0).refusal.find("unit quaternion"), std::string::npos);
  hmi::TeleopInput short_twist;
  short_twist.add_twist(0.0);
  short_twist.set_dead_man(true);
  EXPECT_NE(router.route(olga, short_twist, t0).refusal.find("6 values"), std::string::npos);
  EXPECT_TRUE(bridge.commands.empty());
}

TEST(CommandRouter, LeaseIsExclusiveAndExpiresWithAStop) {
  RecordingBridge bridge;
  CommandRouter router(bridge, 250ms, CommandLimits{});
  const auto first = router.route(olga, testing::example_teleop(1, true), t0);
  EXPECT_TRUE(first.forwarded);
  EXPECT_TRUE(first.lease_changed);
  const auto second = router.route(otto, testing::example_teleop(1, true), t0);
  EXPECT_FALSE(second.forwarded);
  EXPECT_NE(second.refusal.find("olga"), std::string::npos);
  EXPECT_FALSE(router.expire_stale_lease(t0 + 200ms));
  EXPECT_TRUE(router.expire_stale_lease(t0 + 300ms));
  ASSERT_EQ(bridge.commands.size(), 2U);
  const auto& stop = std::get<hmi::TeleopInput>(bridge.commands[1].payload);
  EXPECT_FALSE(stop.dead_man());
  EXPECT_EQ(stop.seq(), 2U);
  EXPECT_FALSE(router.lease().held);
}

TEST(CommandRouter, DisconnectOfTheHolderReleasesWithAStop) {
  RecordingBridge bridge;
  CommandRouter router(bridge, 250ms, CommandLimits{});
  ASSERT_TRUE(router.route(olga, testing::example_teleop(1, true), t0).forwarded);
  EXPECT_FALSE(router.on_session_closed(otto));
  EXPECT_TRUE(router.on_session_closed(olga));
  EXPECT_EQ(bridge.commands.size(), 2U);
}

TEST(CommandRouter, NoLeaseIsKeptWhenTheBridgeRefusesTheFirstInput) {
  RecordingBridge bridge;
  bridge.answer = CommandStatus::unavailable;
  CommandRouter router(bridge, 250ms, CommandLimits{});
  const auto outcome = router.route(olga, testing::example_teleop(1, true), t0);
  EXPECT_FALSE(outcome.forwarded);
  EXPECT_NE(outcome.refusal.find("cell unavailable"), std::string::npos);
  EXPECT_FALSE(router.lease().held);
}

} // namespace
} // namespace cdpr::gateway
