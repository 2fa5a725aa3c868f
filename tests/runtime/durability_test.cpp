// Transient-local states reach readers that join late.

#include <gtest/gtest.h>

#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_fixture.hpp"
#include "sample_factory.hpp"

namespace cdpr::runtime::test {
namespace {

using Durability = DdsTest;

TEST_F(Durability, LateJoinerReceivesOnlyTheLastSafetyState) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::safety_state, 500.0);
  dds::Writer<cdpr_SafetyState> writer(publisher_, qos);
  dds::OwnedSample<cdpr_SafetyState> state;
  OwnedSampleFactory<cdpr_SafetyState>::fill(state);
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    state->seq = seq;
    ASSERT_EQ(writer.write(*state), dds::WriteResult::ok);
  }

  // Joins after the fact, from another participant (as a restarted gateway would).
  dds::Participant late_participant(test_domain(), "late-joiner");
  dds::Subscriber late_subscriber(late_participant, partition_);
  dds::Reader<cdpr_SafetyState> late(late_subscriber, qos);
  ASSERT_TRUE(late.wait_for_data(kDiscoveryTimeout));
  std::array<dds::OwnedSample<cdpr_SafetyState>, 4> received;
  const dds::TakeResult result = late.take_all(received);
  ASSERT_EQ(result.count, 1U);
  EXPECT_EQ(received[0]->seq, 3U);
  OwnedSampleFactory<cdpr_SafetyState>::expect_equal(*state, *received[0]);
}

TEST_F(Durability, VolatileTopicsDoNotReplayToLateJoiners) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::drive_command, 500.0);
  dds::Writer<cdpr_DriveCommand> writer(publisher_, qos);
  dds::Reader<cdpr_DriveCommand> witness(subscriber_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  cdpr_DriveCommand command{};
  command.cycle = 1;
  ASSERT_EQ(writer.write(command), dds::WriteResult::ok);
  ASSERT_TRUE(witness.wait_for_data(kDiscoveryTimeout));

  dds::Reader<cdpr_DriveCommand> late(subscriber_, qos);
  ASSERT_TRUE(writer.wait_for_readers(2, kDiscoveryTimeout));
  EXPECT_FALSE(late.wait_for_data(300ms));
}

}  // namespace
}  // namespace cdpr::runtime::test
