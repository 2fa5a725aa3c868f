// WaitSet with readers and a guard condition (the shutdown path of a service loop).

#include <gtest/gtest.h>

#include <array>
#include <thread>

#include "cdpr/runtime/dds/guard_condition.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_fixture.hpp"

namespace cdpr::runtime::test {
namespace {

using WaitSets = DdsTest;

constexpr dds::WaitSet::Token kData = 1;
constexpr dds::WaitSet::Token kStop = 2;

TEST_F(WaitSets, TimesOutWhenNothingHappens) {
  dds::Reader<cdpr_DriveState> reader(subscriber_, dds::qos_for(dds::TopicKind::drive_state, 500.0));
  dds::WaitSet waitset(participant_);
  waitset.attach(reader, kData);
  std::array<dds::WaitSet::Token, 2> fired{};
  const auto begin = std::chrono::steady_clock::now();
  const dds::WaitResult result = waitset.wait(50ms, fired);
  EXPECT_EQ(result.status, dds::WaitStatus::timeout);
  EXPECT_GE(std::chrono::steady_clock::now() - begin, 45ms);
}

TEST_F(WaitSets, GuardConditionWakesTheWaitFromAnotherThread) {
  dds::Reader<cdpr_DriveState> reader(subscriber_, dds::qos_for(dds::TopicKind::drive_state, 500.0));
  dds::GuardCondition stop(participant_);
  dds::WaitSet waitset(participant_);
  waitset.attach(reader, kData);
  waitset.attach(stop, kStop);
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    stop.trigger();
  });
  std::array<dds::WaitSet::Token, 2> fired{};
  const dds::WaitResult result = waitset.wait(5s, fired);
  stopper.join();
  ASSERT_EQ(result.status, dds::WaitStatus::triggered);
  ASSERT_EQ(result.count, 1U);
  EXPECT_EQ(fired[0], kStop);
  EXPECT_TRUE(stop.triggered());
  stop.reset();
  EXPECT_FALSE(stop.triggered());
}

TEST_F(WaitSets, DataWakesTheWaitWithTheReaderToken) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::drive_state, 500.0);
  dds::Reader<cdpr_DriveState> reader(subscriber_, qos);
  dds::Writer<cdpr_DriveState> writer(publisher_, qos);
  dds::WaitSet waitset(participant_);
  waitset.attach(reader, kData);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  cdpr_DriveState state{};
  ASSERT_EQ(writer.write(state), dds::WriteResult::ok);
  std::array<dds::WaitSet::Token, 2> fired{};
  const dds::WaitResult result = waitset.wait(kDiscoveryTimeout, fired);
  ASSERT_EQ(result.status, dds::WaitStatus::triggered);
  EXPECT_EQ(fired[0], kData);
  cdpr_DriveState out{};
  ASSERT_EQ(reader.take_latest(out).status, dds::TakeStatus::ok);
  // Taken: the condition is no longer triggered.
  EXPECT_EQ(waitset.wait(20ms, fired).status, dds::WaitStatus::timeout);
}

}  // namespace
}  // namespace cdpr::runtime::test
