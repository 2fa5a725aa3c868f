#include "cdpr/runtime/dds/discovery.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <set>
#include <thread>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/entity.hpp"
#include "cdpr/runtime/dds/topic_traits.hpp"

namespace cdpr::runtime::dds {

std::vector<std::string> service_status_partitions(const Participant& participant, std::chrono::milliseconds timeout,
                                                   std::chrono::milliseconds settle) {
  const Entity reader(check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                            "create the DCPSPublication reader"));
  const std::string topic{topic_name(TopicKind::service_status)};
  dds_guid_t own{};
  (void)dds_get_guid(participant.handle(), &own);

  std::set<std::string> partitions;
  const auto start = std::chrono::steady_clock::now();
  auto last_change = start;
  for (;;) {
    std::array<void*, 32> samples{};
    std::array<dds_sample_info_t, 32> infos{};
    const dds_return_t n = dds_take(reader.handle(), samples.data(), infos.data(), samples.size(),
                                    static_cast<std::uint32_t>(samples.size()));
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[static_cast<std::size_t>(i)].valid_data) continue;
      const auto* endpoint = static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
      if (endpoint->topic_name == nullptr || topic != endpoint->topic_name) continue;
      if (std::equal(std::begin(own.v), std::end(own.v), std::begin(endpoint->participant_key.v))) continue;
      std::uint32_t count = 0;
      char** names = nullptr;
      if (endpoint->qos != nullptr && dds_qget_partition(endpoint->qos, &count, &names)) {
        for (std::uint32_t k = 0; k < count; ++k) {
          if (partitions.insert(names[k]).second) last_change = std::chrono::steady_clock::now();
          dds_free(names[k]);
        }
        dds_free(names);
      }
    }
    if (n > 0) (void)dds_return_loan(reader.handle(), samples.data(), n);
    const auto now = std::chrono::steady_clock::now();
    if (now - start >= timeout) break;
    if (!partitions.empty() && now - last_change >= settle) break;
    if (n <= 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return {partitions.begin(), partitions.end()};
}

}  // namespace cdpr::runtime::dds
