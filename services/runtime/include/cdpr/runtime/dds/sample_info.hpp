#pragma once
// SampleInfo: what the reader knows about a taken sample besides its value.

#include <cstdint>

namespace cdpr::runtime::dds {

enum class InstanceState : std::uint8_t { alive, not_alive_disposed, not_alive_no_writers };

struct SampleInfo {
  bool valid{false};                      // false: a notification (dispose/unregister), no data
  InstanceState instance_state{InstanceState::alive};
  std::int64_t source_timestamp_ns{0};    // [ns] writer's time stamp (DDS wall clock, not the drive clock)
  std::uint64_t instance_handle{0};
  std::uint64_t publication_handle{0};    // identifies the writer
};

}  // namespace cdpr::runtime::dds
