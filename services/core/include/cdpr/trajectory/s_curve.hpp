#pragma once
// Seven-phase jerk-limited ("s-curve") profiles of one scalar, in the spirit of Ruckig's
// InputParameter / OutputParameter (docs/design/control.md "Trajectories").
//
// Phases: [+j, 0, -j] (velocity change to the cruise velocity v_c), cruise, [-j, 0, +j] (velocity
// change to the end state); the signs flip when a change is a deceleration. Every phase has a
// constant jerk, so p, v and a are continuous and the profile is exact (piecewise cubic).
//
// Phase times are analytic given v_c:
//   velocity change (v, a) -> (v_c, 0) with sign s: peak a_p = s a_max when
//   |v_c - v| >= (2 a_max^2 - a^2) / (2 j_max) (constant-acceleration phase present), otherwise
//   a_p = s sqrt((2 j |dv| + a^2) / 2) (that phase vanishes); t1 = |a_p - a| / j, t3 = |a_p| / j.
// v_c itself is closed-form for rest-to-rest profiles (v_c = v_max with cruise; otherwise the
// quadratic (a_max reached) or the cube root (triangular acceleration) of the distance), and for
// general boundary states the root of the monotone distance D(v_c) = p1 - p0 (bracketed bisection
// to 1e-15 relative; the cruise time is then exact). Rest-to-rest profiles are time-optimal.
// Prescribed duration: the cruise velocity is lowered (bisection on v_c) until the duration is met,
// keeping a_max and j_max in the velocity changes.
// The end state is returned exactly by sample(t >= duration).

#include <array>
#include <optional>

namespace cdpr {

struct SCurveState {
  double p = 0.0;  // [m] (or the scalar's unit)
  double v = 0.0;  // [m/s]
  double a = 0.0;  // [m/s^2]
  double j = 0.0;  // [m/s^3]
};

struct SCurveInput {
  double p0 = 0.0;  // [m] start position
  double v0 = 0.0;  // [m/s] start velocity
  double a0 = 0.0;  // [m/s^2] start acceleration, |a0| <= a_max
  double p1 = 0.0;  // [m] end position
  double v1 = 0.0;  // [m/s] end velocity
  double a1 = 0.0;  // [m/s^2] end acceleration, |a1| <= a_max
  double v_max = 0.0;  // [m/s] > 0
  double a_max = 0.0;  // [m/s^2] > 0
  double j_max = 0.0;  // [m/s^3] > 0
  std::optional<double> duration;  // [s] prescribed duration (>= the minimum one)
};

enum class [[nodiscard]] SCurveResult {
  kOk,
  kInvalidInput,      // non-finite input, limits <= 0, |a0| or |a1| > a_max
  kDurationTooShort,  // the prescribed duration is below the minimum duration
  kUnreachable,       // no profile of this structure meets the prescribed duration
};

[[nodiscard]] const char* to_string(SCurveResult result);

class SCurveProfile {
 public:
  static constexpr int kPhases = 7;

  std::array<double, kPhases> phase_duration{};  // [s]
  std::array<double, kPhases> phase_jerk{};      // [m/s^3]
  std::array<double, kPhases + 1> phase_start{};  // [s] start time of each phase; [7] = duration
  std::array<SCurveState, kPhases + 1> phase_state{};  // state at each phase start; [7] = end
  double duration = 0.0;      // [s]
  double cruise_velocity = 0.0;  // [m/s] v_c
  SCurveState end{};          // exact end state (p1, v1, a1, 0)

  // State at time t [s], clamped to [0, duration]. Allocation-free, no branches beyond the phase
  // search.
  [[nodiscard]] SCurveState sample(double t) const;
  // Rebuilds phase_start / phase_state from p0, v0, a0 and the phases (used by the planners).
  void integrate(double p0, double v0, double a0);
};

// Time-optimal (rest-to-rest) or limit-respecting (general) profile, or the prescribed-duration
// variant when input.duration is set.
[[nodiscard]] SCurveResult plan_s_curve(const SCurveInput& input, SCurveProfile& profile);

// Three-phase time-optimal velocity change (v0, a0) -> (v1, 0) under a_max, j_max: the building
// block of the profiles, of teleoperation and of the time-optimal stop.
struct VelocityChange {
  std::array<double, 3> duration{};  // [s]
  std::array<double, 3> jerk{};      // [m/s^3]
  [[nodiscard]] double total() const { return duration[0] + duration[1] + duration[2]; }
};
[[nodiscard]] VelocityChange velocity_change(double v0, double a0, double v1, double a_max,
                                             double j_max);
// Integrates `change` from (p, v, a) and returns the end state (p, v, a).
[[nodiscard]] SCurveState integrate_velocity_change(const VelocityChange& change, double p0,
                                                    double v0, double a0);

// [m] distance of the time-optimal change v0 -> v1 with zero acceleration at both ends.
[[nodiscard]] double velocity_change_distance(double v0, double v1, double a_max, double j_max);
// [m/s] the largest v1 in [v0, v_cap] reachable from v0 within `distance` (zero acceleration at
// both ends): the look-ahead's reachability bound.
[[nodiscard]] double reachable_velocity(double v0, double distance, double v_cap, double a_max,
                                        double j_max);

// Exact constant-jerk propagation of a state over dt with jerk j.
[[nodiscard]] inline SCurveState propagate(const SCurveState& s, double jerk, double dt) {
  return {s.p + dt * (s.v + dt * (0.5 * s.a + dt * jerk / 6.0)), s.v + dt * (s.a + 0.5 * dt * jerk),
          s.a + dt * jerk, jerk};
}

}  // namespace cdpr
