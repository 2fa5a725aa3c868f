#pragma once
// Communication statuses delivered to the listeners (copies of the Cyclone status structs).

#include <cstdint>

namespace cdpr::runtime::dds {

// Requested (reader) or offered (writer) deadline missed.
struct DeadlineMissedStatus {
  std::uint32_t total_count{0};        // misses since the entity was created
  std::int32_t total_count_change{0};  // since the last callback
  std::uint64_t last_instance{0};
};

// Reader side: the number of live writers changed.
struct LivelinessChangedStatus {
  std::uint32_t alive_count{0};
  std::uint32_t not_alive_count{0};
  std::int32_t alive_count_change{0};
  std::int32_t not_alive_count_change{0};
  std::uint64_t last_publication{0};   // writer whose liveliness changed
};

// Writer side: this writer failed to assert its liveliness within its lease.
struct LivelinessLostStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
};

// Publication matched (writer side) or subscription matched (reader side).
struct MatchedStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
  std::uint32_t current_count{0};      // peers matched now
  std::int32_t current_count_change{0};
  std::uint64_t last_handle{0};
};

// A peer was found with incompatible QoS (a configuration error worth logging).
struct IncompatibleQosStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
  std::uint32_t last_policy_id{0};     // DDS QoS policy id
};

}  // namespace cdpr::runtime::dds
