#pragma once
// PacedSchedule: the wall-clock floor of cdpr-sim's paced mode (the default of deploy/run), as a
// pure class (no clock of its own, no DDS): the caller passes CLOCK_MONOTONIC readings.
//
// Paced mode keeps lockstep's order (cycle k -> k+1 only once cdpr-control has answered k and the
// followers have published k, each wait bounded) and adds a floor: cycle k+1 starts no earlier
// than its due time. The due time advances by one period per cycle; when a cycle starts later than
// `catch_up_limit` after its due time (the machine or a service stalled), the schedule shifts by
// the lateness instead of catching up in a burst of cycles:
//
//   due(k+1) = due(k) + T                       if start(k) - due(k) <= catch_up_limit
//            = start(k) + T                     otherwise (a stall: counted, its length kept)
//
// so an OS stall slows the simulated cell down for a moment and the drive clock (cycle * T)
// simply runs behind the wall clock by the stall afterwards. The real-time factor is drive time
// over wall time in windows of `window_ns` of wall time (1.0 on a machine that keeps up).
//
//   PacedSchedule schedule({.period_ns = 2'000'000}, now);
//   for (;;) { sleep_until(schedule.due_ns()); ...wait for the answers...; schedule.start_cycle(now()); step(); }

#include <cstdint>

namespace cdpr::sim {

struct PacedScheduleOptions {
  std::int64_t period_ns = 2'000'000;        // [ns] drive period T (> 0)
  std::int64_t catch_up_limit_ns = -1;       // [ns] lateness still caught up (< 0: two periods)
  std::int64_t window_ns = 2'000'000'000;    // [ns] wall time per real-time-factor window (> 0)
};

// What start_cycle() decided for one cycle.
struct PacedStart {
  std::int64_t lateness_ns = 0;  // [ns] start minus due time (>= 0 when the caller slept until due)
  bool shifted = false;          // the schedule shifted by the lateness (a stall)
};

struct PacedFigures {
  std::uint64_t cycles = 0;              // cycles started
  std::uint64_t stalls = 0;              // cycles that started later than catch_up_limit
  std::int64_t longest_stall_ns = 0;     // [ns] largest lateness of a stall
  std::int64_t stalled_ns = 0;           // [ns] total shift of the schedule (drive clock behind wall clock)
  double realtime_factor = 1.0;          // drive time / wall time over the last complete window
  double overall_realtime_factor = 1.0;  // drive time / wall time since the start
};

class PacedSchedule {
 public:
  // The first cycle is due at `start_ns`. Invalid options are replaced by their defaults.
  PacedSchedule(const PacedScheduleOptions& options, std::int64_t start_ns) noexcept;

  // [ns] CLOCK_MONOTONIC time the next cycle is due (the earliest it may start).
  [[nodiscard]] std::int64_t due_ns() const noexcept { return due_ns_; }

  // Cycle started at `now_ns`. noexcept, allocation-free.
  PacedStart start_cycle(std::int64_t now_ns) noexcept;

  // Starts the schedule anew at `now_ns` (after the wait for the first command); figures kept.
  void restart(std::int64_t now_ns) noexcept;

  [[nodiscard]] const PacedFigures& figures() const noexcept { return figures_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t catch_up_limit_ns_;
  std::int64_t window_ns_;
  std::int64_t due_ns_;
  std::int64_t start_ns_;
  std::uint64_t start_cycles_ = 0;    // cycles at start_ns_
  std::int64_t window_start_ns_;
  std::uint64_t window_cycles_ = 0;   // cycles started in the current window
  PacedFigures figures_;
};

}  // namespace cdpr::sim
