#pragma once
// Time scaling of a planned trajectory for pause / resume / abort along the path: the program time
// advances at a rate r(t) that moves from `from` to `to` over `duration` with a smoothstep
//   r = from + (to - from) h(u), h = 3u^2 - 2u^3, u = (t - start) / duration,
// so dr/dt is zero at both ends and the commanded acceleration a = a_path r^2 + v_path dr/dt stays
// continuous. Allocation-free, no state beyond the five numbers.

#include <algorithm>

namespace cdpr::trajectory_service {

struct TimeScale {
  double from = 1.0;      // [-] rate at the start of the ramp
  double to = 1.0;        // [-] rate at the end
  double start = 0.0;     // [s] drive time of the ramp start
  double duration = 0.0;  // [s] ramp duration (0: a step to `to`)

  [[nodiscard]] double progress(double now) const {
    if (!(duration > 0.0)) return 1.0;
    return std::clamp((now - start) / duration, 0.0, 1.0);
  }
  // [-] rate at drive time `now` [s].
  [[nodiscard]] double value(double now) const {
    const double u = progress(now);
    return from + (to - from) * u * u * (3.0 - 2.0 * u);
  }
  // [1/s] dr/dt at `now`.
  [[nodiscard]] double rate(double now) const {
    if (!(duration > 0.0)) return 0.0;
    const double u = progress(now);
    return (to - from) * 6.0 * u * (1.0 - u) / duration;
  }
  [[nodiscard]] bool done(double now) const { return progress(now) >= 1.0; }

  // A ramp from the current value at `now` to `target` over `ramp` [s].
  [[nodiscard]] TimeScale ramp_to(double now, double target, double ramp) const {
    return TimeScale{value(now), target, now, ramp};
  }
};

}  // namespace cdpr::trajectory_service
