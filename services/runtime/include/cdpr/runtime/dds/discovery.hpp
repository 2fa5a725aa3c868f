#pragma once
// Discovery of the cells running in a domain: the partitions in which some process writes
// ServiceStatus, read from DDS's built-in publication topic (DCPSPublication), so it sees cells on
// other hosts of the domain too. Used by the cdpr tool to find "the one cell running".

#include <chrono>
#include <string>
#include <vector>

#include "cdpr/runtime/dds/participant.hpp"

namespace cdpr::runtime::dds {

// The partitions (sorted, unique) of the ServiceStatus writers discovered by `participant` within
// `timeout` (the wait ends early once the set has been stable for `settle`). Writers of the
// calling process are left out. Throws DdsError when the built-in reader cannot be created.
[[nodiscard]] std::vector<std::string> service_status_partitions(const Participant& participant,
                                                                 std::chrono::milliseconds timeout,
                                                                 std::chrono::milliseconds settle = std::chrono::milliseconds(300));

}  // namespace cdpr::runtime::dds
