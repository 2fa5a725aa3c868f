#include "cdpr/runtime/service/service_host.hpp"

#include "cdpr/runtime/dds/dds_error.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "cdpr/runtime/service/monotonic_clock.hpp"

#ifndef CDPR_VERSION
#define CDPR_VERSION "unknown"
#endif

namespace cdpr::runtime {
namespace {

constexpr std::chrono::milliseconds kFinalStatusDelivery{500};

cdpr_LifecycleState to_dds(LifecycleState state) noexcept {
  switch (state) {
    case LifecycleState::configuring: return cdpr_LIFECYCLE_CONFIGURING;
    case LifecycleState::ready: return cdpr_LIFECYCLE_READY;
    case LifecycleState::active: return cdpr_LIFECYCLE_ACTIVE;
    case LifecycleState::stopping: return cdpr_LIFECYCLE_STOPPING;
    case LifecycleState::finished: return cdpr_LIFECYCLE_FINISHED;
    case LifecycleState::fault: return cdpr_LIFECYCLE_FAULT;
  }
  return cdpr_LIFECYCLE_FAULT;
}

dds::DomainConfig domain_of(const ServiceHostSettings& settings) {
  if (settings.domain) return *settings.domain;
  return dds::resolve_domain_config(settings.options.domain_id);
}

ServiceHostSettings validated(ServiceHostSettings settings) {
  if (settings.name.empty()) throw std::invalid_argument("ServiceHost: name is empty");
  if (settings.version.empty()) settings.version = CDPR_VERSION;
  (void)dds::cycles_to_duration(1, settings.rate_hz);  // throws for a bad rate
  if (settings.status_period <= std::chrono::nanoseconds::zero()) {
    throw std::invalid_argument("ServiceHost: status_period must be > 0");
  }
  return settings;
}

// --rt-priority: SCHED_FIFO for the calling thread before the participant exists, so that every
// thread created afterwards (Cyclone's receive and event threads, the status thread) inherits it;
// memory locked so that no page fault stalls a cycle. Without the privilege: a warning, normal
// scheduling (the service still works; it is only more exposed to the rest of the machine).
const ServiceHostSettings& apply_scheduling(const ServiceHostSettings& settings) {
  const int priority = settings.options.rt_priority;
  if (priority <= 0) return settings;
  sched_param parameters{};
  parameters.sched_priority = std::min(priority, sched_get_priority_max(SCHED_FIFO));
  if (sched_setscheduler(0, SCHED_FIFO, &parameters) != 0) {
    spdlog::warn("{}: --rt-priority {}: SCHED_FIFO refused ({}); running with the normal scheduler", settings.name,
                 priority, std::strerror(errno));
    return settings;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    spdlog::warn("{}: --rt-priority {}: memory not locked ({})", settings.name, priority, std::strerror(errno));
  }
  spdlog::info("{}: SCHED_FIFO priority {}", settings.name, parameters.sched_priority);
  return settings;
}

// sd_notify, when the process runs under a service manager that listens (NOTIFY_SOCKET).
void notify(const std::string& name, const std::string& text) {
  const int result = sd_notify(0, text.c_str());
  if (result < 0) spdlog::warn("{}: sd_notify failed: {}", name, std::strerror(-result));
}

}  // namespace

ServiceHost::ServiceHost(ServiceHostSettings settings)
    : settings_(apply_scheduling(validated(std::move(settings)))),
      partition_(resolve_partition(settings_.options, settings_.cell_name)),
      start_ns_(monotonic_now_ns()),
      participant_(domain_of(settings_), settings_.name),
      publisher_(participant_, partition_),
      subscriber_(participant_, partition_),
      stop_guard_(participant_),
      status_writer_(publisher_, dds::qos_for(dds::TopicKind::service_status, settings_.rate_hz)) {
  if (settings_.publish_log) {
    // The log lines on DDS are for viewers (Foxglove, recordings); a cell whose DDS Security
    // permissions predate LogLine runs without them rather than not at all.
    try {
      log_sink_ = std::make_shared<DdsLogSink>(publisher_, DdsLogSinkOptions{.name = settings_.name});
      spdlog::default_logger()->sinks().push_back(log_sink_);
    } catch (const dds::DdsError& error) {
      spdlog::warn("{}: log lines not published on DDS (LogLine): {}", settings_.name, error.what());
    }
  }
  spdlog::info("{} {} starting: pid {}, DDS domain {}, partition \"{}\", {} Hz", settings_.name, settings_.version,
               ::getpid(), participant_.domain_id(), partition_, settings_.rate_hz);
  const char* socket = std::getenv("NOTIFY_SOCKET");
  notify_ = socket != nullptr && *socket != '\0';
  std::uint64_t watchdog_usec = 0;
  if (notify_ && sd_watchdog_enabled(0, &watchdog_usec) > 0) watchdog_usec_ = watchdog_usec;
  if (watchdog_usec_ > 0) {
    spdlog::info("{}: systemd watchdog every {} ms, fed by the service's cycle", settings_.name, watchdog_usec_ / 1000);
  }
  watchdog_last_ping_ns_ = monotonic_now_ns();
  status_thread_ = std::thread([this] { status_loop(); });
  if (settings_.handle_signals) {
    signals_ = std::make_unique<SignalHandler>([this](int signal_number) {
      spdlog::info("{}: signal {} received, stopping", settings_.name, signal_number);
      request_stop();
    });
  }
}

ServiceHost::~ServiceHost() {
  try {
    (void)finish();
  } catch (const std::exception& error) {
    spdlog::error("{}: finishing failed: {}", settings_.name, error.what());
  }
}

void ServiceHost::set_state(LifecycleState next, std::string message) {
  {
    const std::lock_guard lock(mutex_);
    const LifecycleState current = state_.load();
    if (stop_requested_.load() && (next == LifecycleState::ready || next == LifecycleState::active)) {
      return;  // a stop request wins over a concurrent READY/ACTIVE
    }
    if (!is_allowed_transition(current, next)) {
      throw std::logic_error("service " + settings_.name + ": lifecycle transition " + std::string(to_string(current)) +
                             " -> " + std::string(to_string(next)) + " is not allowed");
    }
    if (current == next && message.empty()) return;
    state_.store(next);
    if (next == LifecycleState::fault) was_fault_.store(true);
    if (!message.empty() || next != LifecycleState::stopping) message_ = std::move(message);
    publish_now_ = true;
    notify_state(next);
    if (next == LifecycleState::fault) {
      SPDLOG_ERROR("{}: {} -> {}: {}", settings_.name, to_string(current), to_string(next), message_);
    } else {
      SPDLOG_INFO("{}: {} -> {}", settings_.name, to_string(current), to_string(next));
    }
  }
  wake_.notify_all();
}

void ServiceHost::request_stop() noexcept {
  stop_requested_.store(true);
  stop_guard_.trigger();
  try {
    const LifecycleState current = state_.load();
    if (current != LifecycleState::finished && current != LifecycleState::stopping) {
      set_state(LifecycleState::stopping);
    }
  } catch (const std::exception& error) {
    spdlog::error("{}: {}", settings_.name, error.what());
  }
  wake_.notify_all();
}

bool ServiceHost::wait_for_stop(std::chrono::nanoseconds timeout) const {
  std::unique_lock lock(mutex_);
  return wake_.wait_for(lock, timeout, [this] { return stop_requested_.load(); });
}

void ServiceHost::set_pacing(const PacingStatus& pacing) noexcept {
  pacing_realtime_factor_.store(pacing.realtime_factor, std::memory_order_relaxed);
  pacing_longest_stall_ns_.store(pacing.longest_stall_ns, std::memory_order_relaxed);
  pacing_stalls_.store(pacing.stalls, std::memory_order_relaxed);
}

void ServiceHost::publish_status() {
  std::string message;
  {
    const std::lock_guard lock(mutex_);
    message = message_;
  }
  const CycleStatisticsSnapshot stats = statistics_.snapshot();
  cdpr_ServiceStatus status{};
  // dds_write only reads the strings: pointing at our std::strings is safe for the call.
  status.name = const_cast<char*>(settings_.name.c_str());
  status.state = to_dds(state_.load());
  status.message = const_cast<char*>(message.c_str());
  status.version = const_cast<char*>(settings_.version.c_str());
  status.pid = static_cast<int32_t>(::getpid());
  status.uptime_ns = monotonic_now_ns() - start_ns_;
  status.last_cycle = last_cycle_.load(std::memory_order_relaxed);
  status.cycles = stats.cycles;
  status.missed_deadlines = stats.missed_deadlines;
  status.compute_p50_ns = stats.p50_ns;
  status.compute_p99_ns = stats.p99_ns;
  status.compute_max_ns = stats.max_ns;
  status.realtime_factor = pacing_realtime_factor_.load(std::memory_order_relaxed);
  status.longest_stall_ns = pacing_longest_stall_ns_.load(std::memory_order_relaxed);
  status.stalls = pacing_stalls_.load(std::memory_order_relaxed);
  if (status_writer_.write(status) != dds::WriteResult::ok) {
    spdlog::warn("{}: writing ServiceStatus failed", settings_.name);
  }
}

// Called with mutex_ held.
void ServiceHost::notify_state(LifecycleState state) {
  if (!notify_) return;
  std::string text = "STATUS=" + std::string(to_string(state));
  if (!message_.empty()) text += ": " + message_;
  if (!ready_notified_ && (state == LifecycleState::ready || state == LifecycleState::active)) {
    text = "READY=1\n" + text;
    ready_notified_ = true;
  }
  if (state == LifecycleState::stopping) text = "STOPPING=1\n" + text;
  notify(settings_.name, text);
}

// Status thread: a ping at most every quarter of the watchdog period. ACTIVE: only when the cycle
// reported progress since the previous ping (a hung cycle lets systemd's watchdog fire).
void ServiceHost::feed_watchdog() {
  if (watchdog_usec_ == 0) return;
  const std::int64_t now = monotonic_now_ns();
  const auto quarter_ns = static_cast<std::int64_t>(watchdog_usec_) * 1000 / 4;
  if (now - watchdog_last_ping_ns_ < quarter_ns) return;
  const std::uint64_t marks = cycle_marks_.load(std::memory_order_relaxed);
  const bool cycled = marks != watchdog_marks_seen_;
  const LifecycleState state = state_.load();
  if (state == LifecycleState::active && !cycled) return;
  watchdog_marks_seen_ = marks;
  watchdog_last_ping_ns_ = now;
  notify(settings_.name, "WATCHDOG=1");
}

void ServiceHost::status_loop() {
  // ServiceStatus every status_period (and at once on a change); with a watchdog the thread also
  // wakes at an eighth of the watchdog period (a ping is due every quarter).
  std::chrono::nanoseconds wake_period = settings_.status_period;
  if (watchdog_usec_ > 0) {
    wake_period = std::min(wake_period, std::chrono::nanoseconds(static_cast<std::int64_t>(watchdog_usec_) * 125));
  }
  std::int64_t next_publish_ns = 0;
  std::unique_lock lock(mutex_);
  while (!stop_thread_) {
    const bool publish_now = publish_now_ || monotonic_now_ns() >= next_publish_ns;
    publish_now_ = false;
    lock.unlock();
    if (publish_now) {
      publish_status();
      next_publish_ns = monotonic_now_ns() + settings_.status_period.count();
    }
    feed_watchdog();
    lock.lock();
    wake_.wait_for(lock, wake_period, [this] { return stop_thread_ || publish_now_; });
  }
}

int ServiceHost::finish() {
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return was_fault_.load() ? 1 : 0;
  }
  stop_requested_.store(true);
  stop_guard_.trigger();
  if (state_.load() != LifecycleState::stopping) set_state(LifecycleState::stopping);
  set_state(LifecycleState::finished);
  {
    const std::lock_guard lock(mutex_);
    stop_thread_ = true;
    finished_ = true;
  }
  wake_.notify_all();
  if (status_thread_.joinable()) status_thread_.join();
  publish_status();  // the final FINISHED, whatever the thread managed to send
  if (!status_writer_.wait_for_acknowledgments(kFinalStatusDelivery)) {
    spdlog::debug("{}: final ServiceStatus not acknowledged by every reader", settings_.name);
  }
  SPDLOG_INFO("{}: finished", settings_.name);
  if (log_sink_) log_sink_->stop();
  return was_fault_.load() ? 1 : 0;
}

}  // namespace cdpr::runtime
