#pragma once
// ServiceHost: what every cdpr service process embeds. It owns the DDS participant, the
// publisher and subscriber of the cell's partition, the stop flag (SIGINT/SIGTERM), the lifecycle
// state (lifecycle.hpp) and the ServiceStatus writer, and publishes the status every
// kServiceStatusPeriod (and at once on every state change) from a background thread.
//
//   ServiceOptions options;  CLI::App app{"cdpr-control"};
//   add_service_options(app, options);  CLI11_PARSE(app, argc, argv);
//   setup_logging(logging_options("control", options));
//   const auto cell = load_cell(options.cell_file);             // runtime_config, the caller's job
//   ServiceHost host({.name = "control", .options = options, .cell_name = cell.name, .rate_hz = 500});
//   auto states = host.make_reader<cdpr_DriveState>();
//   auto commands = host.make_writer<cdpr_DriveCommand>();
//   host.set_state(LifecycleState::ready);
//   while (!host.stop_requested()) { ... host.statistics().record(...); }
//   return host.finish();
//
// Log lines: the host installs a DdsLogSink (dds_log_sink.hpp) on spdlog's default logger, so
// that every line of the service at info and above goes out on LogLine too (rate limited, never
// blocking the caller); finish() stops it. Set up the logging (setup_logging) before the host.
//
// Thread-safety: set_state, request_stop, statistics().record and the getters may be called from
// any thread.
//
// Under systemd (Type=notify units, see docs/install.md) the host also speaks the service manager's
// notify protocol (sd_notify), only when NOTIFY_SOCKET is set:
//   - READY=1 when the service first becomes READY (or ACTIVE), STATUS=<state> on every change,
//     STOPPING=1 when it stops;
//   - with WATCHDOG_USEC set (WatchdogSec=), WATCHDOG=1 from the status thread at a quarter of the
//     watchdog period, fed by the service's cycle: while ACTIVE, a ping is sent only if a cycle
//     was reported (set_last_cycle) since the previous ping, so a service whose cycle hangs is
//     killed and restarted by systemd. Before ACTIVE (CONFIGURING, READY: waiting for its inputs)
//     the host's own liveness feeds the watchdog.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/guard_condition.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "cdpr/runtime/service/cycle_statistics.hpp"
#include "cdpr/runtime/service/dds_log_sink.hpp"
#include "cdpr/runtime/service/lifecycle.hpp"
#include "cdpr/runtime/service/service_options.hpp"
#include "cdpr/runtime/service/signal_handler.hpp"

namespace cdpr::runtime {

// How the drive clock keeps up with the wall clock (cdpr-sim's paced mode; see ServiceStatus).
struct PacingStatus {
  double realtime_factor{0.0};        // drive time / wall time over the last window
  std::int64_t longest_stall_ns{0};   // [ns] longest lateness of a cycle start
  std::uint64_t stalls{0};            // cycles that started later than the catch-up limit
};

struct ServiceHostSettings {
  std::string name;                    // service name, the ServiceStatus key ("control")
  std::string version{};               // empty: the project version
  ServiceOptions options{};            // parsed command line
  std::string cell_name{};             // name of the loaded cell: the default partition
  double rate_hz{500.0};               // [Hz] drive cycle rate of the cell (QoS deadlines)
  std::chrono::nanoseconds status_period{dds::kServiceStatusPeriod};
  bool handle_signals{true};           // install SIGINT/SIGTERM handling (one host per process)
  bool publish_log{true};              // publish the default logger's lines on LogLine
  // DDS configuration; default: resolved from the options and the environment (domain_config.hpp).
  std::optional<dds::DomainConfig> domain{};
};

class ServiceHost {
 public:
  // Creates the DDS entities and starts publishing CONFIGURING. Throws on configuration errors.
  explicit ServiceHost(ServiceHostSettings settings);
  // finish()es if not done yet.
  ~ServiceHost();
  ServiceHost(const ServiceHost&) = delete;
  ServiceHost& operator=(const ServiceHost&) = delete;

  [[nodiscard]] const std::string& name() const noexcept { return settings_.name; }
  [[nodiscard]] const std::string& partition() const noexcept { return partition_; }
  [[nodiscard]] double rate_hz() const noexcept { return settings_.rate_hz; }
  [[nodiscard]] const dds::Participant& participant() const noexcept { return participant_; }
  [[nodiscard]] const dds::Publisher& publisher() const noexcept { return publisher_; }
  [[nodiscard]] const dds::Subscriber& subscriber() const noexcept { return subscriber_; }

  // A writer / reader of topic type T with the product's QoS profile at this cell's rate.
  template <dds::TopicType T>
  [[nodiscard]] dds::Writer<T> make_writer(dds::WriterCallbacks callbacks = {}) const {
    return dds::Writer<T>(publisher_, dds::qos_for(dds::TopicTraits<T>::kind, settings_.rate_hz),
                          std::move(callbacks));
  }
  template <dds::TopicType T>
  [[nodiscard]] dds::Reader<T> make_reader(dds::ReaderCallbacks callbacks = {}) const {
    return dds::Reader<T>(subscriber_, dds::qos_for(dds::TopicTraits<T>::kind, settings_.rate_hz),
                          std::move(callbacks));
  }

  [[nodiscard]] LifecycleState state() const noexcept { return state_.load(); }
  // Changes the state and publishes it at once. `message` goes to ServiceStatus.message (say why
  // for FAULT). Throws std::logic_error for a transition lifecycle.hpp does not allow.
  void set_state(LifecycleState next, std::string message = {});

  // Stop requested by a signal or request_stop(). The stop guard is triggered at the same time
  // (attach it to the service's WaitSet to wake up at once).
  [[nodiscard]] bool stop_requested() const noexcept { return stop_requested_.load(); }
  void request_stop() noexcept;
  [[nodiscard]] const dds::GuardCondition& stop_guard() const noexcept { return stop_guard_; }
  // Blocks until a stop is requested or `timeout` elapsed; true if requested.
  [[nodiscard]] bool wait_for_stop(std::chrono::nanoseconds timeout) const;

  [[nodiscard]] CycleStatistics& statistics() noexcept { return statistics_; }
  // Last drive cycle processed, reported in ServiceStatus.last_cycle.
  // Also the cycle's heartbeat of the systemd watchdog (allocation-free, lock-free).
  void set_last_cycle(std::uint64_t cycle) noexcept {
    last_cycle_.store(cycle, std::memory_order_relaxed);
    cycle_marks_.fetch_add(1, std::memory_order_relaxed);
  }

  // [us] systemd watchdog period of this process (WATCHDOG_USEC); 0 when there is none.
  [[nodiscard]] std::uint64_t watchdog_usec() const noexcept { return watchdog_usec_; }
  // Pacing figures reported in ServiceStatus (the simulated drives only). Lock- and allocation-free.
  void set_pacing(const PacingStatus& pacing) noexcept;

  // Ends the service: STOPPING (unless FAULT) then FINISHED, published and delivered (bounded
  // wait), then stops the status thread. Returns the process exit code: 0, or 1 after a FAULT.
  // Idempotent.
  int finish();

 private:
  void publish_status();
  void status_loop();
  void notify_state(LifecycleState state);  // sd_notify READY / STATUS / STOPPING
  void feed_watchdog();                     // sd_notify WATCHDOG=1 when the cycle went on

  ServiceHostSettings settings_;
  std::string partition_;
  std::int64_t start_ns_;
  std::atomic<LifecycleState> state_{LifecycleState::configuring};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> was_fault_{false};
  std::atomic<std::uint64_t> last_cycle_{0};
  std::atomic<std::uint64_t> cycle_marks_{0};  // set_last_cycle calls (the watchdog's heartbeat)
  // PacingStatus, one atomic per figure: set from the paced cycle loop without a lock (a status
  // may combine figures of two adjacent updates; each figure is whole).
  std::atomic<double> pacing_realtime_factor_{0.0};
  std::atomic<std::int64_t> pacing_longest_stall_ns_{0};
  std::atomic<std::uint64_t> pacing_stalls_{0};
  bool notify_{false};                         // NOTIFY_SOCKET is set
  bool ready_notified_{false};                 // READY=1 sent (guarded by mutex_)
  std::uint64_t watchdog_usec_{0};             // [us] WATCHDOG_USEC for this process, 0: none
  std::uint64_t watchdog_marks_seen_{0};       // cycle_marks_ at the previous ping (status thread)
  std::int64_t watchdog_last_ping_ns_{0};      // [ns] monotonic time of the previous ping
  CycleStatistics statistics_;

  dds::Participant participant_;  // first: deleted last
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
  dds::GuardCondition stop_guard_;
  dds::Writer<cdpr_ServiceStatus> status_writer_;
  std::shared_ptr<DdsLogSink> log_sink_;  // also held by the default logger; stopped by finish()

  mutable std::mutex mutex_;              // guards message_, publish_now_, finished_, thread wake-ups
  mutable std::condition_variable wake_;  // status thread and wait_for_stop
  std::string message_;
  bool publish_now_{false};
  bool finished_{false};
  bool stop_thread_{false};
  std::thread status_thread_;
  std::unique_ptr<SignalHandler> signals_;  // last: stopped first
};

}  // namespace cdpr::runtime
