#pragma once
// DdsProbe: the test's own DDS participant in the test's domain and partition, with readers and
// writers using the product's QoS profiles (qos_profiles.hpp) at the cell rate. A reader may ask
// for a deeper history than the profile's keep-last 1 so that a test sees every cycle.

#include <cstdint>

#include "cdpr/integration/test_environment.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"

namespace cdpr::integration {

class DdsProbe {
 public:
  explicit DdsProbe(const TestEnvironment& environment, double rate_hz = 500.0)
      : rate_hz_(rate_hz),
        participant_(environment.domain(), "integration-test"),
        publisher_(participant_, environment.partition()),
        subscriber_(participant_, environment.partition()) {}

  // A reader of T with the product's profile; history keep-last `depth` when depth > 1.
  template <dds::TopicType T>
  [[nodiscard]] dds::Reader<T> reader(std::int32_t depth = 1) const {
    dds::Qos qos = dds::qos_for(dds::TopicTraits<T>::kind, rate_hz_);
    if (depth > 1) qos.keep_last(depth);
    return dds::Reader<T>(subscriber_, qos);
  }
  template <dds::TopicType T>
  [[nodiscard]] dds::Writer<T> writer() const {
    return dds::Writer<T>(publisher_, dds::qos_for(dds::TopicTraits<T>::kind, rate_hz_));
  }

  [[nodiscard]] const dds::Participant& participant() const noexcept { return participant_; }
  [[nodiscard]] double rate_hz() const noexcept { return rate_hz_; }

 private:
  double rate_hz_;
  dds::Participant participant_;  // first: deleted last
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
};

}  // namespace cdpr::integration
