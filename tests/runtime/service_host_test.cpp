// ServiceHost publishes its lifecycle on ServiceStatus; SIGTERM ends a service process cleanly.

#include <gtest/gtest.h>

#include <csignal>
#include <sys/wait.h>

#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/service/service_host.hpp"
#include "cdpr/runtime/service/signal_handler.hpp"
#include "dds_fixture.hpp"

namespace cdpr::runtime::test {
namespace {

class ServiceStatusWatcher {
 public:
  explicit ServiceStatusWatcher(const dds::Subscriber& subscriber)
      : reader_(subscriber, dds::qos_for(dds::TopicKind::service_status, 500.0)) {}

  // Waits for a status of `name` in `state`; returns the last status seen.
  bool wait_for(std::string_view name, cdpr_LifecycleState state, std::chrono::nanoseconds timeout = kDiscoveryTimeout) {
    return eventually(
        [&] {
          std::array<dds::OwnedSample<cdpr_ServiceStatus>, 8> samples;
          const auto result = reader_.take_all(samples);
          for (std::size_t i = 0; i < result.count; ++i) {
            if (dds::view(samples[i]->name) == name) last_ = std::move(samples[i]);
          }
          return last_->name != nullptr && last_->state == state;
        },
        timeout);
  }
  const cdpr_ServiceStatus& last() const { return *last_; }

 private:
  dds::Reader<cdpr_ServiceStatus> reader_;
  dds::OwnedSample<cdpr_ServiceStatus> last_;
};

ServiceHostSettings settings_for(const std::string& partition, const std::string& name) {
  ServiceHostSettings settings;
  settings.name = name;
  settings.version = "9.9.9";
  settings.options.partition = partition;
  settings.rate_hz = 500.0;
  settings.status_period = 50ms;
  settings.handle_signals = false;
  settings.domain = test_domain();
  return settings;
}

using ServiceHostTest = DdsTest;

TEST_F(ServiceHostTest, PublishesEveryLifecycleStateAndTheStatistics) {
  ServiceStatusWatcher watcher(subscriber_);
  ServiceHost host(settings_for(partition_, "control"));
  EXPECT_EQ(host.partition(), partition_);
  ASSERT_TRUE(watcher.wait_for("control", cdpr_LIFECYCLE_CONFIGURING));
  EXPECT_EQ(dds::view(watcher.last().version), "9.9.9");
  EXPECT_EQ(watcher.last().pid, static_cast<int32_t>(::getpid()));

  host.set_state(LifecycleState::ready);
  ASSERT_TRUE(watcher.wait_for("control", cdpr_LIFECYCLE_READY));
  host.set_state(LifecycleState::active);
  for (int i = 1; i <= 100; ++i) {
    host.statistics().record(std::chrono::microseconds(i), i > 98);
    host.set_last_cycle(static_cast<std::uint64_t>(i));
  }
  ASSERT_TRUE(eventually([&] {
    return watcher.wait_for("control", cdpr_LIFECYCLE_ACTIVE, 100ms) && watcher.last().cycles == 100;
  }));
  const cdpr_ServiceStatus& active = watcher.last();
  EXPECT_EQ(active.last_cycle, 100U);
  EXPECT_EQ(active.missed_deadlines, 2U);
  EXPECT_EQ(active.compute_max_ns, 100'000);
  EXPECT_NEAR(static_cast<double>(active.compute_p50_ns), 50'000.0, 50'000.0 / 16.0 + 1.0);
  EXPECT_GT(active.uptime_ns, 0);

  EXPECT_THROW(host.set_state(LifecycleState::finished), std::logic_error);  // ACTIVE -> FINISHED skips STOPPING
  EXPECT_EQ(host.finish(), 0);
  ASSERT_TRUE(watcher.wait_for("control", cdpr_LIFECYCLE_FINISHED));
  EXPECT_EQ(host.state(), LifecycleState::finished);
}

TEST_F(ServiceHostTest, FaultIsReportedWithItsMessageAndGivesExitCodeOne) {
  ServiceStatusWatcher watcher(subscriber_);
  ServiceHost host(settings_for(partition_, "estimation"));
  host.set_state(LifecycleState::fault, "cell romp: no force sensors configured");
  ASSERT_TRUE(watcher.wait_for("estimation", cdpr_LIFECYCLE_FAULT));
  EXPECT_EQ(dds::view(watcher.last().message), "cell romp: no force sensors configured");
  EXPECT_THROW(host.set_state(LifecycleState::active), std::logic_error);
  EXPECT_EQ(host.finish(), 1);
  ASSERT_TRUE(watcher.wait_for("estimation", cdpr_LIFECYCLE_FINISHED));
}

TEST_F(ServiceHostTest, RequestStopTriggersTheGuardAndStopping) {
  ServiceStatusWatcher watcher(subscriber_);
  ServiceHost host(settings_for(partition_, "trajectory"));
  host.set_state(LifecycleState::ready);
  EXPECT_FALSE(host.wait_for_stop(10ms));
  host.request_stop();
  EXPECT_TRUE(host.stop_requested());
  EXPECT_TRUE(host.stop_guard().triggered());
  EXPECT_TRUE(host.wait_for_stop(10ms));
  ASSERT_TRUE(watcher.wait_for("trajectory", cdpr_LIFECYCLE_STOPPING));
  host.set_state(LifecycleState::active);  // ignored after a stop request
  EXPECT_EQ(host.state(), LifecycleState::stopping);
}

TEST_F(ServiceHostTest, SigtermStopsAServiceProcessCleanly) {
  ServiceStatusWatcher watcher(subscriber_);
  ChildProcess child({"host", "--domain", std::to_string(test_domain_id()), "--partition", partition_, "--config",
                      CDPR_TEST_CYCLONEDDS_XML, "--name", "child-host"});
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(watcher.wait_for("child-host", cdpr_LIFECYCLE_ACTIVE));
  ASSERT_TRUE(eventually([&] { return watcher.wait_for("child-host", cdpr_LIFECYCLE_ACTIVE, 50ms) &&
                                      watcher.last().cycles > 5; }));
  child.signal(SIGTERM);
  const auto status = child.wait_exit(10s);
  ASSERT_TRUE(status.has_value());
  ASSERT_TRUE(WIFEXITED(*status));
  EXPECT_EQ(WEXITSTATUS(*status), 0);
  EXPECT_TRUE(watcher.wait_for("child-host", cdpr_LIFECYCLE_FINISHED, 3s));
}

TEST(SignalHandler, SigtermSetsTheFlagAndCallsBackOutsideTheHandler) {
  std::atomic<int> seen{0};
  SignalHandler handler([&](int number) { seen = number; });
  EXPECT_FALSE(handler.stop_requested());
  EXPECT_THROW(SignalHandler second, std::logic_error);
  ASSERT_EQ(::raise(SIGTERM), 0);
  EXPECT_TRUE(handler.stop_requested());
  EXPECT_EQ(handler.signal_number(), SIGTERM);
  EXPECT_TRUE(eventually([&] { return seen.load() == SIGTERM; }, 2s));
}

}  // namespace
}  // namespace cdpr::runtime::test
