#pragma once
// ProcessGroup: the supervisor of a set of child processes (the services of one cell for a test,
// deploy/run, or a fault scenario).
//
//   ProcessGroup group({.log_directory = dir, .domain = domain, .partition = "romp-test-42"});
//   group.start({.name = "sim", .executable = sim_exe, .arguments = {"--mode", "lockstep", ...}});
//   if (auto ready = group.wait_ready({"sim"}, 10s); !ready) FAIL() << ready.message;
//   group.kill("sim", SIGKILL);          // fault scenario
//   group.restart("sim");                // same command line, new pid
//   group.stop_all();                    // SIGTERM, then SIGKILL after the grace period
//
// Guarantees (no process is left behind):
//  - every child runs in its own process group (setpgid), so signals reach it and its descendants;
//  - every child gets PR_SET_PDEATHSIG (SIGKILL by default): when the supervisor dies, even by
//    SIGKILL, the kernel kills the children. Linux sends it when the *thread* that forked exits:
//    call start() / restart() from a thread that outlives the children (e.g. the test's main thread);
//  - the destructor stops every child (SIGTERM, grace, SIGKILL) and reaps it; it never throws;
//  - process-wide safety nets for paths that skip destructors: an atexit handler and handlers of the
//    fatal signals (SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL) and, when nobody else handles them, of
//    SIGINT, SIGTERM, SIGHUP and SIGQUIT, which SIGKILL every registered child group and then let the
//    signal take its previous course (chained handler or default action).
//
// Output: stdout and stderr of a child go to <log_directory>/<name>.stdout.log / .stderr.log
// (appended across restarts, each start preceded by a "=== start #n pid P ===" line); stdin is
// /dev/null.
//
// Readiness: wait_ready() watches ServiceStatus (cdpr services publish it through ServiceHost) in
// the group's DDS domain and partition; a service is ready when the status with its name and the
// pid of the *current* incarnation is READY or ACTIVE. A child that exits first fails at once.
//
// Thread-safety: one thread at a time (the test's thread); the safety nets are async-signal-safe.

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/service/lifecycle.hpp"

namespace cdpr::runtime::launch {

inline constexpr std::chrono::milliseconds kDefaultGrace{3000};

// One child process.
struct ProcessSpec {
  std::string name;                            // unique in the group; the log file stem
  std::filesystem::path executable;            // absolute or relative path (no PATH search)
  std::vector<std::string> arguments;          // argv[1..]
  std::vector<std::string> environment;        // "NAME=VALUE" set in the child (over the parent's)
  std::vector<std::string> unset_environment;  // variables removed from the child's environment
  std::string status_name;                     // ServiceStatus.name it publishes; empty = name
  int parent_death_signal = SIGKILL;           // PR_SET_PDEATHSIG; 0 = none (not recommended)
};

struct ProcessGroupOptions {
  std::filesystem::path log_directory;         // created if missing; empty = the current directory
  // Domain and partition whose ServiceStatus wait_ready() watches; without a domain wait_ready()
  // only checks that the processes are still running.
  std::optional<dds::DomainConfig> domain;
  std::string partition;
  std::chrono::milliseconds grace{kDefaultGrace};  // SIGTERM -> SIGKILL delay of the destructor
};

// What the supervisor knows about one child.
struct ProcessInfo {
  std::string name;
  pid_t pid = -1;                    // current (or last) pid, also its process group id
  bool running = false;
  std::optional<int> exit_code;      // exited normally with this code
  std::optional<int> term_signal;    // killed by this signal
  int starts = 0;                    // 1 + restarts
  std::filesystem::path stdout_log;
  std::filesystem::path stderr_log;
};

// Last ServiceStatus seen for a name (wait_ready / last_status).
struct ServiceStatusView {
  std::string name;
  LifecycleState state = LifecycleState::configuring;
  std::string message;
  std::int32_t pid = 0;
  std::uint64_t last_cycle = 0;
  std::uint64_t cycles = 0;
  std::int64_t compute_p50_ns = 0;  // ServiceStatus compute-time figures since the service started
  std::int64_t compute_p99_ns = 0;
  std::int64_t compute_max_ns = 0;
};

struct ReadyResult {
  bool ready = false;
  std::vector<std::string> not_ready;  // names not READY/ACTIVE when the wait ended
  std::string message;                 // why not (state seen, exit status, stderr tail, timeout)
  [[nodiscard]] explicit operator bool() const noexcept { return ready; }
};

// True if `pid` exists and is not a zombie (also works for processes that are not our children).
[[nodiscard]] bool process_alive(pid_t pid) noexcept;

class ProcessGroup {
 public:
  explicit ProcessGroup(ProcessGroupOptions options = {});
  // stop_all(options.grace); then SIGKILLs and reaps whatever is left. Never throws.
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Starts a child. Throws std::invalid_argument (empty or duplicate name of a running child,
  // missing executable) or std::system_error (fork, log files, exec failure reported by the
  // child). Starting a name whose previous child has exited replaces it.
  pid_t start(ProcessSpec spec);

  // Waits until every named service is READY or ACTIVE (see above), a child exits, or `timeout`.
  [[nodiscard]] ReadyResult wait_ready(const std::vector<std::string>& names,
                                       std::chrono::nanoseconds timeout);

  // Sends `signal` to the child's process group. False if the child is not running.
  bool kill(const std::string& name, int signal);
  // The child's wait status once it exited within `timeout` (reaped); nullopt if still running.
  std::optional<int> wait_exit(const std::string& name, std::chrono::nanoseconds timeout);
  // SIGTERM, wait up to `grace`, SIGKILL; reaps. True if it ended within the grace period.
  bool stop(const std::string& name, std::chrono::milliseconds grace = kDefaultGrace);
  // stop() and start() with the same spec; returns the new pid.
  pid_t restart(const std::string& name, std::chrono::milliseconds grace = kDefaultGrace);
  // Stops every child at once (SIGTERM to all, one shared grace period, SIGKILL to the rest).
  // Returns the names that needed SIGKILL.
  std::vector<std::string> stop_all(std::chrono::milliseconds grace = kDefaultGrace);

  [[nodiscard]] bool running(const std::string& name);
  [[nodiscard]] pid_t pid(const std::string& name) const;  // -1 if unknown
  [[nodiscard]] ProcessInfo info(const std::string& name);
  [[nodiscard]] std::vector<ProcessInfo> processes();
  // Last ServiceStatus of the service of `name` (its status_name), if any was seen.
  [[nodiscard]] std::optional<ServiceStatusView> last_status(const std::string& name);
  // Last lines of the child's stderr log (diagnostics for failure messages).
  [[nodiscard]] std::string stderr_tail(const std::string& name, std::size_t max_lines = 20) const;

 private:
  struct Child;
  class StatusWatcher;

  Child& child(const std::string& name);
  const Child& child(const std::string& name) const;
  void reap(Child& child, bool block);
  void poll_statuses();

  ProcessGroupOptions options_;
  std::map<std::string, std::unique_ptr<Child>> children_;
  std::unique_ptr<StatusWatcher> watcher_;
  std::map<std::string, ServiceStatusView> statuses_;
};

}  // namespace cdpr::runtime::launch
