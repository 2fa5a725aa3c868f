#include "cdpr/sim/command_latency_log.hpp"

#include <fstream>
#include <stdexcept>

namespace cdpr::sim {

CommandLatencyLog::CommandLatencyLog(std::size_t capacity) : window_(kWindow) { samples_.reserve(capacity); }

void CommandLatencyLog::sent(std::uint64_t cycle, std::int64_t now_ns) noexcept {
  const std::lock_guard lock(mutex_);
  Slot& slot = window_[cycle % kWindow];
  slot = Slot{.cycle = cycle, .sent_ns = now_ns, .answered = false};
}

void CommandLatencyLog::arrived(std::uint64_t cycle, std::int64_t now_ns) noexcept {
  const std::lock_guard lock(mutex_);
  Slot& slot = window_[cycle % kWindow];
  if (slot.cycle != cycle || slot.answered) return;  // not sent (yet), too old, or answered before
  slot.answered = true;
  if (samples_.size() == samples_.capacity()) {
    ++dropped_;
    return;
  }
  samples_.push_back(Sample{cycle, now_ns - slot.sent_ns});
}

std::vector<CommandLatencyLog::Sample> CommandLatencyLog::samples() const {
  const std::lock_guard lock(mutex_);
  return samples_;
}

std::uint64_t CommandLatencyLog::dropped() const {
  const std::lock_guard lock(mutex_);
  return dropped_;
}

void CommandLatencyLog::write(const std::filesystem::path& file) const {
  const std::vector<Sample> copy = samples();
  std::ofstream out(file);
  if (!out) throw std::runtime_error("command latency log: cannot write " + file.string());
  out << "# cycle latency_ns (dropped " << dropped() << ")\n";
  for (const Sample& s : copy) out << s.cycle << ' ' << s.latency_ns << '\n';
  if (!out) throw std::runtime_error("command latency log: write failed: " + file.string());
}

}  // namespace cdpr::sim
