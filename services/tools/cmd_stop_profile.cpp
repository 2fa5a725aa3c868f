// cdpr stop-profile: the soft-stop deceleration from a speed (docs/design/control.md "Stops").
//   cdpr stop-profile --v0 m/s [--a0 m/s^2] (--window s | --jmax j --amax a) [--json]
// Fixed window: two constant-jerk phases of T/2; time-optimal: under j_max and a_max.

#include <cstdio>
#include <optional>

#include "cdpr/trajectory/stop_profile.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct StopCliOptions {
  std::optional<double> v0;
  double a0 = 0.0;
  std::optional<double> window;
  std::optional<double> jmax;
  std::optional<double> amax;
  bool json = false;
};

void run(const StopCliOptions& o) {
  if (!o.v0) throw CommandFailure("--v0 is required", 2);
  const bool window = o.window.has_value();
  const bool optimal = o.jmax.has_value() || o.amax.has_value();
  if (window == optimal) {
    throw CommandFailure("give either --window s or both --jmax and --amax", 2);
  }
  StopProfile p;
  StopStatus status = StopStatus::kOk;
  if (window) {
    if (!(*o.window > 0.0)) {
      throw CommandFailure("--window: " + std::to_string(*o.window) + " s, expected > 0", 2);
    }
    status = fixed_window_stop(*o.v0, o.a0, *o.window, p, o.jmax.value_or(0.0), o.amax.value_or(0.0));
  } else {
    if (!o.jmax || !o.amax) throw CommandFailure("--jmax and --amax go together", 2);
    if (!(*o.jmax > 0.0)) throw CommandFailure("--jmax: expected > 0 m/s^3", 2);
    if (!(*o.amax > 0.0)) throw CommandFailure("--amax: expected > 0 m/s^2", 2);
    status = time_optimal_stop(*o.v0, o.a0, *o.jmax, *o.amax, p);
  }
  if (status == StopStatus::kInvalidInput) throw CommandFailure("invalid stop input", 2);
  if (o.json) {
    print_json({{"method", window ? "fixed_window" : "time_optimal"},
                {"duration", p.total},
                {"distance", p.distance},
                {"peak_deceleration", p.peak_deceleration},
                {"peak_jerk", p.peak_jerk},
                {"status", to_string(status)}});
    return;
  }
  std::printf("method        %s\n", window ? "fixed window" : "time-optimal");
  std::printf("duration      %.4f s\n", p.total);
  std::printf("distance      %.4f m\n", p.distance);
  std::printf("peak decel.   %.4f m/s^2\n", p.peak_deceleration);
  std::printf("peak jerk     %.4f m/s^3\n", p.peak_jerk);
  if (status != StopStatus::kOk) std::printf("status        %s\n", to_string(status));
}

void setup(CLI::App& cmd) {
  auto o = std::make_shared<StopCliOptions>();
  cmd.add_option("--v0", o->v0, "speed at the stop request [m/s]")->required();
  cmd.add_option("--a0", o->a0, "acceleration along the motion at the request [m/s^2]");
  cmd.add_option("--window", o->window, "fixed stop window [s]");
  cmd.add_option("--jmax", o->jmax, "jerk limit [m/s^3] (time-optimal)");
  cmd.add_option("--amax", o->amax, "deceleration limit [m/s^2] (time-optimal)");
  cmd.add_flag("--json", o->json, "one JSON object on standard output");
  cmd.callback([o] { run(*o); });
}

const CommandRegistration registration{"stop-profile", "Soft-stop deceleration: duration and travel",
                                       &setup};

}  // namespace
}  // namespace cdpr::tools
