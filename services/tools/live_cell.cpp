#include "live_cell.hpp"

#include <array>
#include <chrono>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "cdpr/runtime/dds/discovery.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cli_support.hpp"

namespace cdpr::tools {
namespace {

constexpr std::array<std::string_view, 2> kReferenceCells{"romp", "rowc"};
constexpr std::chrono::milliseconds kDiscoveryTimeout{1500};

bool is_reference_cell(std::string_view name) {
  for (const std::string_view cell : kReferenceCells) {
    if (cell == name) return true;
  }
  return false;
}

}  // namespace

LiveCellChoice resolve_live_cell(const std::string& cell_option, const std::string& partition,
                                 std::optional<std::uint32_t> domain_id) {
  if (!cell_option.empty()) return {cell_option, "--cell"};
  if (const char* env = std::getenv("CDPR_CELL"); env != nullptr && *env != '\0') return {env, "$CDPR_CELL"};
  if (!partition.empty()) return {is_reference_cell(partition) ? partition : std::string("romp"), "--partition"};

  namespace dds = runtime::dds;
  const dds::Participant participant(dds::resolve_domain_config(domain_id), "cdpr-discovery");
  const std::vector<std::string> running = dds::service_status_partitions(participant, kDiscoveryTimeout);
  std::vector<std::string> cells;
  for (const std::string& p : running) {
    if (p != "launcher") cells.push_back(p);
  }
  if (cells.size() == 1) {
    if (is_reference_cell(cells.front())) return {cells.front(), "running"};
    throw CommandFailure("one cell runs in partition \"" + cells.front() +
                             "\", which names no reference cell: give --cell FILE (and --partition " + cells.front() + ")",
                         2);
  }
  if (cells.size() > 1) {
    std::string list;
    for (const std::string& c : cells) list += (list.empty() ? "" : ", ") + c;
    throw CommandFailure("several cells are running (partitions " + list + "): give --cell NAME or set CDPR_CELL", 2);
  }
  return {"romp", "default"};
}

}  // namespace cdpr::tools
