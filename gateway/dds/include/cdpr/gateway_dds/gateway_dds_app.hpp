#pragma once
// The cdpr-gateway command line with the DDS bridge: the gateway's own options plus
//   --cell FILE        connect to the cell of this cell file over DDS (DdsCellBridge)
//   --no-cell          run without a cell (UnconnectedCellBridge: every command "cell unavailable");
//                      also the mode when --cell is not given
//   --domain N         DDS domain id (default: env CDPR_DOMAIN, else 0)
//   --partition NAME   DDS partition (default: the cell name)
//   --cell-timeout-ms  no DriveState for longer: commands answered "cell unavailable" (default 1000)

namespace cdpr::gateway_dds {

// Runs cdpr-gateway; returns the process exit code (see gateway_app.hpp).
int run_gateway_dds_app(int argc, char** argv);

}  // namespace cdpr::gateway_dds
