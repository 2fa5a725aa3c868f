#include "cdpr/trajectory/s_curve.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {
namespace {

bool finite(double x) { return std::isfinite(x); }

// The deceleration half (v_c, 0) -> (v1, a1), built as the time reverse of (-v1, a1) -> (-v_c, 0).
VelocityChange reverse_change(double v_c, double v1, double a1, double a_max, double j_max) {
  const VelocityChange r = velocity_change(-v1, a1, -v_c, a_max, j_max);
  VelocityChange f;
  for (int k = 0; k < 3; ++k) {
    f.duration[k] = r.duration[2 - k];
    f.jerk[k] = -r.jerk[2 - k];
  }
  return f;
}

struct Halves {
  VelocityChange acc;
  VelocityChange dec;
  double distance = 0.0;  // [m] of both halves, without cruise
  double time = 0.0;      // [s]
};

Halves halves(double v0, double a0, double v_c, double v1, double a1, double a_max, double j_max) {
  Halves h;
  h.acc = velocity_change(v0, a0, v_c, a_max, j_max);
  h.dec = reverse_change(v_c, v1, a1, a_max, j_max);
  const SCurveState s_acc = integrate_velocity_change(h.acc, 0.0, v0, a0);
  const SCurveState s_dec = integrate_velocity_change(h.dec, 0.0, v_c, 0.0);
  h.distance = s_acc.p + s_dec.p;
  h.time = h.acc.total() + h.dec.total();
  return h;
}

// Closed-form peak velocity of a rest-to-rest profile over `distance` without cruise.
double rest_to_rest_peak(double distance, double v_max, double a_max, double j_max) {
  const double v_full_a = a_max * a_max / j_max;  // [m/s] smallest change that reaches a_max
  const double d_at_vmax = v_max >= v_full_a ? v_max * (v_max / a_max + a_max / j_max)
                                             : 2.0 * v_max * std::sqrt(v_max / j_max);
  if (d_at_vmax <= distance) {
    return v_max;
  }
  const double q = a_max / j_max;
  const double v_a = 0.5 * a_max * (-q + std::sqrt(q * q + 4.0 * distance / a_max));
  if (v_a >= v_full_a) {
    return std::min(v_a, v_max);
  }
  return std::min(std::cbrt(distance * distance * j_max / 4.0), v_max);
}

}  // namespace

const char* to_string(SCurveResult result) {
  switch (result) {
    case SCurveResult::kOk: return "ok";
    case SCurveResult::kInvalidInput: return "invalid input";
    case SCurveResult::kDurationTooShort: return "prescribed duration below the minimum duration";
    case SCurveResult::kUnreachable: return "prescribed duration unreachable";
  }
  return "unknown";
}

VelocityChange velocity_change(double v0, double a0, double v1, double a_max, double j_max) {
  VelocityChange c;
  const double v_stop = v0 + a0 * std::abs(a0) / (2.0 * j_max);
  const double s = v1 >= v_stop ? 1.0 : -1.0;
  // Mirrored so that the change is an acceleration (peak acceleration >= 0).
  const double a = s * a0;
  const double dv = s * (v1 - v0);
  const double dv_full = (2.0 * a_max * a_max - a * a) / (2.0 * j_max);
  double a_p = 0.0;
  double t2 = 0.0;
  if (dv >= dv_full) {
    a_p = a_max;
    t2 = (dv - dv_full) / a_max;
  } else {
    a_p = std::sqrt(std::max(0.0, (2.0 * j_max * dv + a * a) / 2.0));
    a_p = std::max(a_p, a);  // rounding: never below the start acceleration
  }
  c.duration = {std::max(0.0, (a_p - a) / j_max), t2, a_p / j_max};
  c.jerk = {s * j_max, 0.0, -s * j_max};
  return c;
}

SCurveState integrate_velocity_change(const VelocityChange& change, double p0, double v0,
                                      double a0) {
  SCurveState s{p0, v0, a0, 0.0};
  for (int k = 0; k < 3; ++k) {
    s = propagate(s, change.jerk[k], change.duration[k]);
  }
  return s;
}

double velocity_change_distance(double v0, double v1, double a_max, double j_max) {
  const double dv = std::abs(v1 - v0);
  const double t = dv >= a_max * a_max / j_max ? dv / a_max + a_max / j_max
                                               : 2.0 * std::sqrt(dv / j_max);
  return 0.5 * (v0 + v1) * t;
}

double reachable_velocity(double v0, double distance, double v_cap, double a_max, double j_max) {
  if (v_cap <= v0) {
    return v_cap;
  }
  if (velocity_change_distance(v0, v_cap, a_max, j_max) <= distance) {
    return v_cap;
  }
  double lo = v0;
  double hi = v_cap;
  for (int it = 0; it < 100 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (velocity_change_distance(v0, mid, a_max, j_max) <= distance) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

void SCurveProfile::integrate(double p0, double v0, double a0) {
  SCurveState s{p0, v0, a0, 0.0};
  double t = 0.0;
  for (int k = 0; k < kPhases; ++k) {
    phase_start[k] = t;
    s.j = phase_jerk[k];
    phase_state[k] = s;
    s = propagate(s, phase_jerk[k], phase_duration[k]);
    t += phase_duration[k];
  }
  s.j = 0.0;
  phase_start[kPhases] = t;
  phase_state[kPhases] = s;
  duration = t;
}

SCurveState SCurveProfile::sample(double t) const {
  if (!(t < duration)) {
    return end;
  }
  if (t <= 0.0) {
    return phase_state[0];
  }
  int k = 0;
  while (k < kPhases - 1 && t >= phase_start[k + 1]) {
    ++k;
  }
  return propagate(phase_state[k], phase_jerk[k], t - phase_start[k]);
}

SCurveResult plan_s_curve(const SCurveInput& in, SCurveProfile& profile) {
  profile = SCurveProfile{};
  const double tol_a = 1e-9 * in.a_max;
  if (!finite(in.p0) || !finite(in.v0) || !finite(in.a0) || !finite(in.p1) || !finite(in.v1) ||
      !finite(in.a1) || !finite(in.v_max) || !finite(in.a_max) || !finite(in.j_max) ||
      in.v_max <= 0.0 || in.a_max <= 0.0 || in.j_max <= 0.0 || std::abs(in.a0) > in.a_max + tol_a ||
      std::abs(in.a1) > in.a_max + tol_a || (in.duration && !(finite(*in.duration) && *in.duration >= 0.0))) {
    return SCurveResult::kInvalidInput;
  }
  // Mirror so that the displacement is non-negative.
  const double sgn = in.p1 >= in.p0 ? 1.0 : -1.0;
  const double distance = std::abs(in.p1 - in.p0);
  const double v0 = sgn * in.v0;
  const double a0 = std::clamp(sgn * in.a0, -in.a_max, in.a_max);
  const double v1 = sgn * in.v1;
  const double a1 = std::clamp(sgn * in.a1, -in.a_max, in.a_max);
  const double vm = in.v_max;
  const double am = in.a_max;
  const double jm = in.j_max;
  const bool rest_to_rest = v0 == 0.0 && a0 == 0.0 && v1 == 0.0 && a1 == 0.0;

  // 1. The minimum-time (rest-to-rest) / limit-respecting (general) cruise velocity.
  double v_c = 0.0;
  if (rest_to_rest) {
    v_c = rest_to_rest_peak(distance, vm, am, jm);
  } else if (halves(v0, a0, vm, v1, a1, am, jm).distance <= distance) {
    v_c = vm;
  } else if (halves(v0, a0, -vm, v1, a1, am, jm).distance > distance) {
    v_c = -vm;
  } else {
    double lo = -vm;
    double hi = vm;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * vm; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (halves(v0, a0, mid, v1, a1, am, jm).distance <= distance) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    v_c = lo;
  }
  Halves h = halves(v0, a0, v_c, v1, a1, am, jm);
  auto cruise_time = [&](const Halves& hh, double vc) {
    const double rest = distance - hh.distance;
    return std::abs(vc) > 1e-300 ? std::max(0.0, rest / vc) : 0.0;
  };
  double t_cruise = cruise_time(h, v_c);

  // 2. Prescribed duration: lower the cruise velocity.
  if (in.duration) {
    const double target = *in.duration;
    const double t_min = h.time + t_cruise;
    const double eps = 1e-12 * std::max(1.0, target);
    if (target < t_min - eps) {
      return SCurveResult::kDurationTooShort;
    }
    if (target > t_min + eps) {
      const Halves h0 = halves(v0, a0, 0.0, v1, a1, am, jm);
      if (rest_to_rest && distance <= 1e-15) {
        // Nothing to travel: hold at rest for the whole duration.
        v_c = 0.0;
        h = h0;
        t_cruise = target;
      } else {
        if (v_c <= 0.0) {
          return SCurveResult::kUnreachable;
        }
        auto total_time = [&](double vc) {
          const Halves hh = halves(v0, a0, vc, v1, a1, am, jm);
          const double rest = distance - hh.distance;
          if (rest < -1e-12 * std::max(1.0, distance)) {
            return -1.0;  // this cruise velocity overshoots: treated as "too fast"
          }
          return hh.time + std::max(0.0, rest) / vc;
        };
        const double v_top = v_c;
        double lo = 0.0;
        double hi = v_top;
        for (int it = 0; it < 200 && hi - lo > 1e-15 * v_top; ++it) {
          const double mid = 0.5 * (lo + hi);
          if (total_time(mid) > target) {
            lo = mid;
          } else {
            hi = mid;
          }
        }
        v_c = hi;
        h = halves(v0, a0, v_c, v1, a1, am, jm);
        t_cruise = cruise_time(h, v_c);
        const double achieved = h.time + t_cruise;
        if (std::abs(achieved - target) > 1e-6 * std::max(1.0, target)) {
          return SCurveResult::kUnreachable;
        }
      }
    }
  }

  // 3. The seven phases, mirrored back.
  for (int k = 0; k < 3; ++k) {
    profile.phase_duration[k] = h.acc.duration[k];
    profile.phase_jerk[k] = sgn * h.acc.jerk[k];
    profile.phase_duration[4 + k] = h.dec.duration[k];
    profile.phase_jerk[4 + k] = sgn * h.dec.jerk[k];
  }
  profile.phase_duration[3] = t_cruise;
  profile.phase_jerk[3] = 0.0;
  profile.cruise_velocity = sgn * v_c;
  profile.integrate(in.p0, in.v0, std::clamp(in.a0, -am, am));
  profile.end = SCurveState{in.p1, in.v1, in.a1, 0.0};
  return SCurveResult::kOk;
}

}  // namespace cdpr
