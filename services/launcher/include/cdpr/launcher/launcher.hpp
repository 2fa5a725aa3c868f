#pragma once
// cdpr-launch: runs one cell as native processes (deploy/run).
//
//  1. loads and checks the cell file (a bad file stops here, naming the field);
//  2. creates the run directory (logs of every process, report.json, parts.jsonl, tokens);
//  3. starts the processes of service_plan() in order under a ProcessGroup and waits until each
//     reports READY on ServiceStatus;
//  4. unless --require-reset, resets the power-on interlock of cdpr-safety (operator "deploy/run");
//  5. with --program: loads it (a rejected program prints its errors with line:column and ends the
//     run, exit 4), starts it, and follows MotionStatus until it ends, --duration of drive time
//     passes, a safety stop happens, or Ctrl-C; without a program: runs for --duration or until
//     Ctrl-C (the interactive cell, operated from the HMI);
//  6. stops every process (SIGTERM, then SIGKILL after the grace period: none is left behind, even
//     if the launcher itself is killed, through PR_SET_PDEATHSIG) and writes the report.
//
// Exit codes: 0 run completed (or interactive run ended by Ctrl-C / --duration), 1 the program did
// not complete (safety stop, motion error, a service died), 2 bad command line, 3 configuration or
// start-up failure, 4 program rejected.

#include "cdpr/launcher/launch_options.hpp"

namespace cdpr::launcher {

[[nodiscard]] int run_cell(const LaunchOptions& options);

}  // namespace cdpr::launcher
