#pragma once
// The one convention of every cdpr subcommand that talks to a running cell (safety, motion,
// service-status, calibrate manual):
//
//   --cell NAME|FILE   the cell: a reference cell name (romp, rowc) or a cell file; default
//                      $CDPR_CELL, else the one cell running in the domain (found by discovery:
//                      the partitions in which services publish ServiceStatus), else romp
//   --partition NAME   DDS partition (default: the cell's name)
//   --domain N         DDS domain (default: $CDPR_DOMAIN, else 0)
//
// Several cells running with no --cell is an error naming them.

#include <cstdint>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace cdpr::tools {

inline constexpr const char* kLiveCellHelp =
    "cell file or reference cell name (default: $CDPR_CELL, else the one cell running in the domain, else romp)";

struct LiveCellChoice {
  std::string cell;   // argument for load_cell_argument
  std::string how;    // "--cell", "$CDPR_CELL", "running", "default"
};

// Resolves the cell of a cell-facing subcommand. `partition` (--partition) skips discovery: a
// partition that names a reference cell selects it. Throws CommandFailure (exit 2) when several
// cells run and none is named.
[[nodiscard]] LiveCellChoice resolve_live_cell(const std::string& cell_option, const std::string& partition,
                                               std::optional<std::uint32_t> domain_id);

}  // namespace cdpr::tools
