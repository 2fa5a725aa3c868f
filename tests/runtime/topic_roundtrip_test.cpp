// Every topic type written and taken back unchanged through real Cyclone DDS on loopback.

#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "dds_fixture.hpp"
#include "sample_factory.hpp"

namespace cdpr::runtime::test {
namespace {

constexpr double kRateHz = 500.0;

template <class T>
class HeapFreeRoundTrip : public DdsTest {};

using HeapFreeTypes =
    ::testing::Types<cdpr_DriveState, cdpr_CableTension, cdpr_DriveCommand, cdpr_PlatformSetpoint, cdpr_TeleopCommand,
                     cdpr_IoCommand, cdpr_IoState, cdpr_PayloadEstimate, cdpr_PoseEstimate, cdpr_ControlStatus,
                     cdpr_SimTruth, cdpr_SimCommand>;
TYPED_TEST_SUITE(HeapFreeRoundTrip, HeapFreeTypes);

TYPED_TEST(HeapFreeRoundTrip, TakeLatestReturnsTheWrittenSampleBitForBit) {
  using T = TypeParam;
  const dds::Qos qos = dds::qos_for(dds::TopicTraits<T>::kind, kRateHz);
  dds::Reader<T> reader(this->subscriber_, qos);
  dds::Writer<T> writer(this->publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));

  T sent;
  std::memset(&sent, 0, sizeof sent);
  HeapFreeSample<T>::fill(sent);
  ASSERT_EQ(writer.write(sent), dds::WriteResult::ok);

  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));
  T received;
  std::memset(&received, 0, sizeof received);
  dds::SampleInfo info;
  const dds::TakeResult result = reader.take_latest(received, &info);
  ASSERT_EQ(result.status, dds::TakeStatus::ok);
  EXPECT_EQ(result.count, 1U);
  EXPECT_TRUE(info.valid);
  EXPECT_EQ(0, std::memcmp(&sent, &received, sizeof(T)));

  // Nothing left: a second take reports no data and leaves the output untouched.
  EXPECT_EQ(reader.take_latest(received).status, dds::TakeStatus::no_data);
  EXPECT_EQ(0, std::memcmp(&sent, &received, sizeof(T)));
}

template <class T>
class OwnedRoundTrip : public DdsTest {};

using OwnedTypes = ::testing::Types<cdpr_MotionRequest, cdpr_MotionStatus, cdpr_PartEvent, cdpr_SafetyState,
                                    cdpr_SafetyRequest, cdpr_ServiceStatus>;
TYPED_TEST_SUITE(OwnedRoundTrip, OwnedTypes);

TYPED_TEST(OwnedRoundTrip, TakeLatestReturnsStringsAndSequences) {
  using T = TypeParam;
  const dds::Qos qos = dds::qos_for(dds::TopicTraits<T>::kind, kRateHz);
  dds::Reader<T> reader(this->subscriber_, qos);
  dds::Writer<T> writer(this->publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));

  dds::OwnedSample<T> sent;
  OwnedSampleFactory<T>::fill(sent);
  ASSERT_EQ(writer.write(*sent), dds::WriteResult::ok);

  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));
  dds::OwnedSample<T> received;
  ASSERT_EQ(reader.take_latest(received).status, dds::TakeStatus::ok);
  OwnedSampleFactory<T>::expect_equal(*sent, *received);

  // Taking into the same sample again reuses and frees its buffers correctly (valgrind-clean).
  ASSERT_EQ(writer.write(*sent), dds::WriteResult::ok);
  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));
  ASSERT_EQ(reader.take_latest(received).status, dds::TakeStatus::ok);
  OwnedSampleFactory<T>::expect_equal(*sent, *received);
}

using TakeAll = DdsTest;

TEST_F(TakeAll, HeapFreeSamplesComeOldestFirstUpToTheBufferSize) {
  const dds::Qos qos = dds::Qos{}.reliable().keep_last(64).volatile_durability();
  dds::Reader<cdpr_DriveState> reader(subscriber_, qos);
  dds::Writer<cdpr_DriveState> writer(publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  constexpr int kWritten = 40;  // more than one internal take batch
  for (int i = 0; i < kWritten; ++i) {
    cdpr_DriveState state{};
    state.cycle = static_cast<uint64_t>(i);
    ASSERT_EQ(writer.write(state), dds::WriteResult::ok);
  }
  ASSERT_TRUE(eventually([&] {
    // Wait until the last one has arrived (reliable: all of them then).
    return writer.wait_for_acknowledgments(std::chrono::milliseconds(10));
  }));

  std::array<cdpr_DriveState, 30> first{};
  std::array<dds::SampleInfo, 30> infos{};
  const dds::TakeResult a = reader.take_all(first, infos);
  ASSERT_EQ(a.status, dds::TakeStatus::ok);
  ASSERT_EQ(a.count, first.size());
  for (std::size_t i = 0; i < a.count; ++i) {
    EXPECT_EQ(first[i].cycle, i);
    EXPECT_TRUE(infos[i].valid);
  }
  std::array<cdpr_DriveState, 30> rest{};
  const dds::TakeResult b = reader.take_all(rest);
  ASSERT_EQ(b.count, static_cast<std::size_t>(kWritten) - first.size());
  EXPECT_EQ(rest[0].cycle, first.size());
}

TEST_F(TakeAll, OwnedSamplesOfSeveralInstances) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::service_status, kRateHz);
  dds::Reader<cdpr_ServiceStatus> reader(subscriber_, qos);
  dds::Writer<cdpr_ServiceStatus> writer(publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  const std::array<const char*, 3> names{"sim", "control", "safety"};
  for (const char* name : names) {
    dds::OwnedSample<cdpr_ServiceStatus> status;
    dds::assign_string(status->name, name);
    dds::assign_string(status->version, "1");
    ASSERT_EQ(writer.write(*status), dds::WriteResult::ok);
  }
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 8> received;
  std::size_t count = 0;
  ASSERT_TRUE(eventually([&] {
    count += reader.take_all(std::span(received).subspan(count)).count;
    return count == names.size();
  }));
  std::vector<std::string> got;
  for (std::size_t i = 0; i < count; ++i) got.emplace_back(dds::view(received[i]->name));
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::string>{"control", "safety", "sim"}));
}

TEST_F(TakeAll, DisposeNotificationsAreConsumedButNotReturned) {
  const dds::Qos qos = dds::qos_for(dds::TopicKind::io_state, kRateHz);
  dds::Reader<cdpr_IoState> reader(subscriber_, qos);
  dds::Writer<cdpr_IoState> writer(publisher_, qos);
  ASSERT_TRUE(writer.wait_for_readers(1, kDiscoveryTimeout));
  cdpr_IoState state{};
  state.unit = 4;
  ASSERT_EQ(writer.write(state), dds::WriteResult::ok);
  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));
  cdpr_IoState out{};
  ASSERT_EQ(reader.take_latest(out).status, dds::TakeStatus::ok);
  ASSERT_EQ(writer.dispose(state), dds::WriteResult::ok);
  ASSERT_TRUE(reader.wait_for_data(kDiscoveryTimeout));  // the dispose notification
  EXPECT_EQ(reader.take_latest(out).status, dds::TakeStatus::no_data);
  EXPECT_FALSE(reader.wait_for_data(std::chrono::milliseconds(0)));
}

}  // namespace
}  // namespace cdpr::runtime::test
