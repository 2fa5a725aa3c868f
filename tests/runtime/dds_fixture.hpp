#pragma once
// DdsTest: one participant, publisher and subscriber in a partition unique to the test.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "dds_test_environment.hpp"

namespace cdpr::runtime::test {

class DdsTest : public ::testing::Test {
 protected:
  DdsTest()
      : partition_(unique_partition()),
        participant_(test_domain(), "runtime-test"),
        publisher_(participant_, partition_),
        subscriber_(participant_, partition_) {}

  std::string partition_;
  dds::Participant participant_;
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
};

}  // namespace cdpr::runtime::test
