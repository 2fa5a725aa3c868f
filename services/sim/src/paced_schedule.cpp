#include "cdpr/sim/paced_schedule.hpp"

#include <algorithm>

namespace cdpr::sim {

PacedSchedule::PacedSchedule(const PacedScheduleOptions& options, std::int64_t start_ns) noexcept
    : period_ns_(options.period_ns > 0 ? options.period_ns : PacedScheduleOptions{}.period_ns),
      catch_up_limit_ns_(options.catch_up_limit_ns >= 0 ? options.catch_up_limit_ns : 2 * period_ns_),
      window_ns_(options.window_ns > 0 ? options.window_ns : PacedScheduleOptions{}.window_ns),
      due_ns_(start_ns),
      start_ns_(start_ns),
      window_start_ns_(start_ns) {}

void PacedSchedule::restart(std::int64_t now_ns) noexcept {
  due_ns_ = now_ns;
  start_ns_ = now_ns;
  start_cycles_ = figures_.cycles;
  window_start_ns_ = now_ns;
  window_cycles_ = 0;
}

PacedStart PacedSchedule::start_cycle(std::int64_t now_ns) noexcept {
  PacedStart start;
  start.lateness_ns = now_ns - due_ns_;
  if (start.lateness_ns > catch_up_limit_ns_) {
    start.shifted = true;
    ++figures_.stalls;
    figures_.longest_stall_ns = std::max(figures_.longest_stall_ns, start.lateness_ns);
    figures_.stalled_ns += start.lateness_ns;
    due_ns_ = now_ns + period_ns_;
  } else {
    due_ns_ += period_ns_;
  }
  ++figures_.cycles;
  ++window_cycles_;

  // Real-time factor: cycles started per period of wall time.
  const std::int64_t window_wall = now_ns - window_start_ns_;
  if (window_wall >= window_ns_) {
    figures_.realtime_factor =
        static_cast<double>(window_cycles_ - 1) * static_cast<double>(period_ns_) / static_cast<double>(window_wall);
    window_start_ns_ = now_ns;
    window_cycles_ = 1;  // this cycle opens the next window
  }
  const std::int64_t wall = now_ns - start_ns_;
  const std::uint64_t cycles = figures_.cycles - start_cycles_;
  if (wall > 0 && cycles > 1) {
    figures_.overall_realtime_factor =
        static_cast<double>(cycles - 1) * static_cast<double>(period_ns_) / static_cast<double>(wall);
  }
  return start;
}

}  // namespace cdpr::sim
