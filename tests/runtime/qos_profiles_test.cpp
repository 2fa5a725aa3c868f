// QoS profiles: values of the architecture's topic table, deadlines in cycles of the cell rate.

#include <gtest/gtest.h>

#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_fixture.hpp"

namespace cdpr::runtime::test {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

TEST(QosProfile, DriveDeadlinesAreFiveCyclesOfTheCellRate) {
  EXPECT_EQ(dds::profile_for(dds::TopicKind::drive_state, 500.0).deadline, milliseconds(10));
  EXPECT_EQ(dds::profile_for(dds::TopicKind::drive_state, 2000.0).deadline, microseconds(2500));
  EXPECT_EQ(dds::profile_for(dds::TopicKind::drive_command, 500.0).deadline, milliseconds(10));
  EXPECT_EQ(dds::profile_for(dds::TopicKind::cable_tension, 1000.0).deadline, milliseconds(5));
  EXPECT_EQ(dds::profile_for(dds::TopicKind::platform_setpoint, 500.0).deadline, milliseconds(10));
  EXPECT_EQ(dds::profile_for(dds::TopicKind::payload_estimate, 500.0).deadline, milliseconds(50));
}

TEST(QosProfile, CycleDurationRoundsToTheNanosecond) {
  EXPECT_EQ(dds::cycles_to_duration(5, 3000.0), std::chrono::nanoseconds(1'666'667));
  EXPECT_THROW((void)dds::cycles_to_duration(5, 0.0), std::invalid_argument);
  EXPECT_THROW((void)dds::profile_for(dds::TopicKind::drive_state, -1.0), std::invalid_argument);
}

TEST(QosProfile, TimeBasedDeadlinesDoNotDependOnTheRate) {
  for (const double rate : {100.0, 500.0, 2000.0}) {
    EXPECT_EQ(dds::profile_for(dds::TopicKind::teleop_command, rate).deadline, milliseconds(200));
    EXPECT_EQ(dds::profile_for(dds::TopicKind::safety_state, rate).deadline, milliseconds(100));
  }
}

TEST(QosProfile, StatesForLateJoinersAreTransientLocalAndReliable) {
  for (const auto kind : {dds::TopicKind::safety_state, dds::TopicKind::motion_status, dds::TopicKind::io_state,
                          dds::TopicKind::service_status, dds::TopicKind::part_event}) {
    const auto profile = dds::profile_for(kind, 500.0);
    EXPECT_EQ(profile.durability, dds::Durability::transient_local) << dds::topic_name(kind);
    EXPECT_EQ(profile.reliability, dds::Reliability::reliable) << dds::topic_name(kind);
    EXPECT_EQ(profile.history, (dds::History{dds::HistoryKind::keep_last, 1})) << dds::topic_name(kind);
  }
  for (const auto kind : {dds::TopicKind::motion_request, dds::TopicKind::safety_request, dds::TopicKind::io_command,
                          dds::TopicKind::sim_command}) {
    const auto profile = dds::profile_for(kind, 500.0);
    EXPECT_EQ(profile.durability, dds::Durability::volatile_) << dds::topic_name(kind);
    EXPECT_EQ(profile.history.depth, dds::kRequestQueueDepth) << dds::topic_name(kind);
  }
}

TEST(QosProfile, AuditRecordsAreReliableVolatileWithADeepQueue) {
  const auto profile = dds::profile_for(dds::TopicKind::audit_record, 500.0);
  EXPECT_EQ(profile.reliability, dds::Reliability::reliable);
  EXPECT_EQ(profile.durability, dds::Durability::volatile_);
  EXPECT_EQ(profile.history, (dds::History{dds::HistoryKind::keep_last, dds::kAuditQueueDepth}));
  EXPECT_EQ(dds::kAuditQueueDepth, 64);
  EXPECT_EQ(dds::topic_name(dds::TopicKind::audit_record), "AuditRecord");
}

TEST(QosProfile, NoLivelinessLeaseIsShorterThan100Milliseconds) {
  for (const auto kind : dds::kAllTopicKinds) {
    const auto lease = dds::profile_for(kind, 2000.0).liveliness.lease;
    EXPECT_GE(lease, dds::kMinLivelinessLease) << dds::topic_name(kind);
  }
  EXPECT_EQ(dds::profile_for(dds::TopicKind::service_status, 500.0).liveliness,
            (dds::Liveliness{dds::LivelinessKind::automatic, milliseconds(250)}));
}

TEST(QosProfile, TopicNamesAreTheIdlTypeNames) {
  EXPECT_EQ(dds::topic_name(dds::TopicKind::drive_state), "DriveState");
  EXPECT_EQ(dds::TopicTraits<cdpr_SafetyState>::default_name, "SafetyState");
  EXPECT_EQ(dds::TopicTraits<cdpr_ServiceStatus>::kind, dds::TopicKind::service_status);
}

TEST(Qos, BuilderValuesReadBack) {
  const dds::Qos qos = dds::Qos{}
                           .reliable(milliseconds(20))
                           .transient_local()
                           .keep_last(3)
                           .deadline(milliseconds(7))
                           .liveliness(dds::LivelinessKind::manual_by_topic, milliseconds(300))
                           .lifespan(milliseconds(900))
                           .partitions({"a", "b"});
  EXPECT_EQ(qos.reliability(), dds::Reliability::reliable);
  EXPECT_EQ(qos.max_blocking_time(), milliseconds(20));
  EXPECT_EQ(qos.durability(), dds::Durability::transient_local);
  EXPECT_EQ(qos.history(), (dds::History{dds::HistoryKind::keep_last, 3}));
  EXPECT_EQ(qos.deadline(), milliseconds(7));
  EXPECT_EQ(qos.liveliness(), (dds::Liveliness{dds::LivelinessKind::manual_by_topic, milliseconds(300)}));
  EXPECT_EQ(qos.lifespan(), milliseconds(900));
  EXPECT_EQ(qos.partitions(), (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(dds::Qos{}.deadline().has_value());

  const dds::Qos copy = qos;  // deep copy
  EXPECT_EQ(copy.deadline(), milliseconds(7));
  dds::Qos merged = dds::Qos{}.deadline(milliseconds(1)).keep_all();
  merged.merge(dds::Qos{}.deadline(milliseconds(2)));
  EXPECT_EQ(merged.deadline(), milliseconds(2));
  EXPECT_EQ(merged.history()->kind, dds::HistoryKind::keep_all);
}

using QosOnEntities = DdsTest;

TEST_F(QosOnEntities, ReaderAndWriterCarryTheProfile) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::drive_state, 500.0);
  dds::Reader<cdpr_DriveState> reader(subscriber_, qos);
  dds::Writer<cdpr_DriveState> writer(publisher_, qos);
  EXPECT_EQ(reader.qos().deadline(), milliseconds(10));
  EXPECT_EQ(writer.qos().deadline(), milliseconds(10));
  EXPECT_EQ(writer.qos().reliability(), dds::Reliability::reliable);
  EXPECT_EQ(reader.qos().history(), (dds::History{dds::HistoryKind::keep_last, 1}));
}

}  // namespace
}  // namespace cdpr::runtime::test
