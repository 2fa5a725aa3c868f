// Partitions named after the cell isolate cells sharing one domain.

#include <gtest/gtest.h>

#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_test_environment.hpp"

namespace cdpr::runtime::test {
namespace {

TEST(Partition, ReaderOfAnotherCellDoesNotSeeTheData) {
  const std::string romp = unique_partition("romp");
  const std::string rowc = unique_partition("rowc");
  dds::Participant participant(test_domain(), "partition-test");
  dds::Publisher romp_publisher(participant, romp);
  dds::Subscriber romp_subscriber(participant, romp);
  dds::Subscriber rowc_subscriber(participant, rowc);
  const dds::Qos qos = dds::qos_for(dds::TopicKind::drive_state, 500.0);

  dds::Reader<cdpr_DriveState> romp_reader(romp_subscriber, qos);
  dds::Reader<cdpr_DriveState> rowc_reader(rowc_subscriber, qos);
  dds::Writer<cdpr_DriveState> romp_writer(romp_publisher, qos);

  ASSERT_TRUE(romp_writer.wait_for_readers(1, kDiscoveryTimeout));
  // Give a wrongly matching reader every chance to appear before checking it did not.
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(romp_writer.matched_readers(), 1U);
  EXPECT_EQ(rowc_reader.matched_writers(), 0U);

  cdpr_DriveState state{};
  state.cycle = 99;
  ASSERT_EQ(romp_writer.write(state), dds::WriteResult::ok);
  ASSERT_TRUE(romp_reader.wait_for_data(kDiscoveryTimeout));
  cdpr_DriveState received{};
  ASSERT_EQ(romp_reader.take_latest(received).status, dds::TakeStatus::ok);
  EXPECT_EQ(received.cycle, 99U);

  EXPECT_FALSE(rowc_reader.wait_for_data(300ms));
  EXPECT_EQ(rowc_reader.take_latest(received).status, dds::TakeStatus::no_data);
}

}  // namespace
}  // namespace cdpr::runtime::test
