#pragma once
// Which DDS domain a process joins and with which Cyclone DDS configuration.
//
// Domain id: `--domain N`, else the environment variable CDPR_DOMAIN, else 0.
// Configuration (first match wins):
//   1. CYCLONEDDS_URI set and non-empty: Cyclone DDS reads it itself (the user's choice).
//   2. CDPR_CYCLONEDDS_CONFIG=<file>: that file (it must exist).
//   3. The checked-in deploy/cyclonedds/local.xml (loopback only), looked up next to the
//      executable (<exe dir>/cyclonedds/local.xml, <exe dir>/../share/cdpr/cyclonedds/local.xml)
//      and then in the source tree the binary was built from.
//   4. Cyclone DDS defaults (a warning is logged).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace cdpr::runtime::dds {

// Highest domain id whose RTPS ports (7400 + 250 * id + ...) stay below 65536.
inline constexpr std::uint32_t kMaxDomainId = 232;

struct DomainConfig {
  std::uint32_t domain_id{0};
  // Cyclone configuration string handed to dds_create_domain ("file://..." or XML). Empty: let
  // Cyclone DDS configure itself (CYCLONEDDS_URI or its defaults).
  std::string config;
  // Human-readable origin of the configuration, for the start-up log.
  std::string origin;
};

// Domain id from the command line, else CDPR_DOMAIN, else 0. Throws std::invalid_argument for a
// malformed or out-of-range value (naming the variable and the allowed range).
[[nodiscard]] std::uint32_t resolve_domain_id(std::optional<std::uint32_t> from_command_line);

// The configuration as described at the top of this header.
[[nodiscard]] DomainConfig resolve_domain_config(std::optional<std::uint32_t> from_command_line);

// The configuration of an explicit XML file (tests, tools). Throws if the file does not exist.
[[nodiscard]] DomainConfig domain_config_from_file(std::uint32_t domain_id,
                                                   const std::filesystem::path& xml_file);

// The checked-in local.xml found as in step 3, if any.
[[nodiscard]] std::optional<std::filesystem::path> find_local_config();

}  // namespace cdpr::runtime::dds
