#include "cdpr/runtime/service/dds_log_sink.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "cdpr/runtime/dds/qos_profiles.hpp"

namespace cdpr::runtime {

struct DdsLogSink::Slot {
  std::int64_t stamp_ns{0};
  cdpr_LogLevel level{cdpr_LOG_LEVEL_INFO};
  std::uint32_t line{0};
  std::uint32_t dropped_before{0};
  char file[cdpr_LOG_FILE_LENGTH + 1]{};
  char message[cdpr_LOG_MESSAGE_LENGTH + 1]{};
};

namespace {

constexpr std::chrono::milliseconds kStopDelivery{500};

cdpr_LogLevel to_dds(spdlog::level::level_enum level) noexcept {
  switch (level) {
    case spdlog::level::trace: return cdpr_LOG_LEVEL_TRACE;
    case spdlog::level::debug: return cdpr_LOG_LEVEL_DEBUG;
    case spdlog::level::info: return cdpr_LOG_LEVEL_INFO;
    case spdlog::level::warn: return cdpr_LOG_LEVEL_WARN;
    case spdlog::level::err: return cdpr_LOG_LEVEL_ERROR;
    case spdlog::level::critical:
    case spdlog::level::off:
    case spdlog::level::n_levels: break;
  }
  return cdpr_LOG_LEVEL_CRITICAL;
}

template <std::size_t N>
void copy_cut(char (&out)[N], std::string_view text) noexcept {
  const std::size_t n = std::min(text.size(), N - 1);
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

// The file name without its folders ("service_host.cpp").
std::string_view base_name(const char* path) noexcept {
  if (path == nullptr) return {};
  const std::string_view text(path);
  const auto slash = text.find_last_of('/');
  return slash == std::string_view::npos ? text : text.substr(slash + 1);
}

const DdsLogSinkOptions& validated(const DdsLogSinkOptions& options) {
  if (!std::isfinite(options.rate) || options.rate <= 0.0) {
    throw std::invalid_argument("log sink: rate = " + std::to_string(options.rate) + " lines/s, expected > 0");
  }
  if (!std::isfinite(options.burst) || options.burst < 1.0) {
    throw std::invalid_argument("log sink: burst = " + std::to_string(options.burst) + " lines, expected >= 1");
  }
  if (options.queue_slots == 0) throw std::invalid_argument("log sink: queue_slots = 0, expected >= 1");
  if (options.flush_period <= std::chrono::milliseconds::zero()) {
    throw std::invalid_argument("log sink: flush_period = " + std::to_string(options.flush_period.count()) +
                                " ms, expected > 0");
  }
  return options;
}

}  // namespace

std::string_view log_level_name(cdpr_LogLevel level) noexcept {
  switch (level) {
    case cdpr_LOG_LEVEL_TRACE: return "trace";
    case cdpr_LOG_LEVEL_DEBUG: return "debug";
    case cdpr_LOG_LEVEL_INFO: return "info";
    case cdpr_LOG_LEVEL_WARN: return "warn";
    case cdpr_LOG_LEVEL_ERROR: return "error";
    case cdpr_LOG_LEVEL_CRITICAL: break;
  }
  return "critical";
}

DdsLogSink::DdsLogSink(const dds::Publisher& publisher, DdsLogSinkOptions options)
    : options_(validated(options)),
      writer_(std::in_place, publisher, dds::qos_for(dds::TopicKind::log_line, 500.0)),
      slots_(options_.queue_slots),
      tokens_(options_.burst) {
  set_level(options_.level);
  copy_cut(sample_.name, options_.name);
  sample_.pid = static_cast<std::int32_t>(::getpid());
  thread_ = std::thread([this] { publisher_loop(); });
}

DdsLogSink::~DdsLogSink() { stop(); }

void DdsLogSink::log(const spdlog::details::log_msg& message) {
  if (!should_log(message.level)) return;
  const std::int64_t stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(message.time.time_since_epoch()).count();
  bool queued = false;
  {
    const std::lock_guard lock(mutex_);
    if (stopping_) return;
    // Token bucket on the records' own time: no clock read here.
    if (bucket_stamp_ns_ != 0 && stamp_ns > bucket_stamp_ns_) {
      tokens_ = std::min(options_.burst, tokens_ + 1e-9 * static_cast<double>(stamp_ns - bucket_stamp_ns_) * options_.rate);
    }
    bucket_stamp_ns_ = std::max(bucket_stamp_ns_, stamp_ns);
    if (tokens_ < 1.0 || count_ == slots_.size()) {
      ++dropped_since_published_;
      ++counters_.dropped;
      return;
    }
    tokens_ -= 1.0;
    Slot& slot = slots_[(head_ + count_) % slots_.size()];
    slot.stamp_ns = stamp_ns;
    slot.level = to_dds(message.level);
    slot.line = message.source.line > 0 ? static_cast<std::uint32_t>(message.source.line) : 0U;
    slot.dropped_before = dropped_since_published_;
    dropped_since_published_ = 0;
    copy_cut(slot.file, base_name(message.source.filename));
    copy_cut(slot.message, std::string_view(message.payload.data(), message.payload.size()));
    ++count_;
    queued = true;
  }
  if (queued) wake_.notify_one();
}

void DdsLogSink::flush() {}

void DdsLogSink::publish_queued() {
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (count_ == 0) return;
      const Slot& slot = slots_[head_];
      sample_.stamp_ns = slot.stamp_ns;
      sample_.level = slot.level;
      sample_.line = slot.line;
      sample_.dropped_before = slot.dropped_before;
      std::memcpy(sample_.file, slot.file, sizeof sample_.file);
      std::memcpy(sample_.message, slot.message, sizeof sample_.message);
      head_ = (head_ + 1) % slots_.size();
      --count_;
    }
    // Never logs from here: a failed write is counted and said on the next line that gets out.
    const bool written = writer_ && writer_->write(sample_, sample_.stamp_ns) == dds::WriteResult::ok;
    const std::lock_guard lock(mutex_);
    if (written) {
      ++counters_.published;
    } else {
      ++counters_.dropped;
      ++dropped_since_published_;
    }
  }
}

void DdsLogSink::publisher_loop() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, options_.flush_period, [this] { return stopping_ || count_ > 0; });
    lock.unlock();
    publish_queued();
    lock.lock();
  }
}

void DdsLogSink::stop() {
  {
    const std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  publish_queued();  // the lines logged before stop()
  if (writer_) {
    (void)writer_->wait_for_acknowledgments(kStopDelivery);
    writer_.reset();
  }
  // The sink stays installed on its logger (removing it would race with other threads' log
  // calls): it keeps no ring once stopped.
  const std::lock_guard lock(mutex_);
  std::vector<Slot>().swap(slots_);
  head_ = 0;
  count_ = 0;
}

DdsLogSinkCounters DdsLogSink::counters() const {
  const std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace cdpr::runtime
