// TopicTraits::heap_free agrees with what the idlc descriptors say about each type.

#include <gtest/gtest.h>

#include "cdpr/runtime/dds/topic_traits.hpp"

namespace cdpr::runtime::test {
namespace {

template <class T>
void expect_traits_match_descriptor() {
  EXPECT_EQ(dds::TopicTraits<T>::heap_free, !dds::descriptor_has_heap_members(*dds::TopicTraits<T>::descriptor()))
      << dds::TopicTraits<T>::default_name;
  EXPECT_EQ(dds::TopicTraits<T>::default_name, dds::topic_name(dds::TopicTraits<T>::kind));
}

TEST(TopicTraits, HeapFreeFlagMatchesTheSerializationProgram) {
  expect_traits_match_descriptor<cdpr_DriveState>();
  expect_traits_match_descriptor<cdpr_CableTension>();
  expect_traits_match_descriptor<cdpr_DriveCommand>();
  expect_traits_match_descriptor<cdpr_PlatformSetpoint>();
  expect_traits_match_descriptor<cdpr_MotionRequest>();
  expect_traits_match_descriptor<cdpr_MotionStatus>();
  expect_traits_match_descriptor<cdpr_TeleopCommand>();
  expect_traits_match_descriptor<cdpr_IoCommand>();
  expect_traits_match_descriptor<cdpr_IoState>();
  expect_traits_match_descriptor<cdpr_PartEvent>();
  expect_traits_match_descriptor<cdpr_PayloadEstimate>();
  expect_traits_match_descriptor<cdpr_PoseEstimate>();
  expect_traits_match_descriptor<cdpr_ControlStatus>();
  expect_traits_match_descriptor<cdpr_SafetyState>();
  expect_traits_match_descriptor<cdpr_SafetyRequest>();
  expect_traits_match_descriptor<cdpr_ServiceStatus>();
  expect_traits_match_descriptor<cdpr_SimTruth>();
  expect_traits_match_descriptor<cdpr_SimCommand>();
  expect_traits_match_descriptor<cdpr_AuditRecord>();
  expect_traits_match_descriptor<cdpr_LogLine>();
}

TEST(TopicTraits, CableArraysHoldEightCables) {
  EXPECT_EQ(cdpr_MAX_CABLES, 8);
  EXPECT_EQ(sizeof(cdpr_DriveState::q) / sizeof(double), 8U);
  EXPECT_EQ(sizeof(cdpr_ControlStatus::t_desired) / sizeof(double), 8U);
}

}  // namespace
}  // namespace cdpr::runtime::test
