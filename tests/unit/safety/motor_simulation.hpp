#pragma once
// One winch motor of a cell, integrated finely (docs/design/model.md "Motors, winches, cables", the plant's friction
// model): I_q qddot = tau - (r_w/N) t - F_v qdot - F_c sign(qdot), with stiction at rest
// (|tau - (r_w/N) t| <= F_c keeps a motor at rest). The drive torque is held over each control
// period (zero-order hold) and the cable tension t is prescribed (the platform side), so a test
// knows the true tension exactly. sample() gives what a DriveState carries: the torque applied
// over the period and qdot at its end.
#include <cmath>
#include <cstdint>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::test {

struct MotorSimulation {
  MotorSimulation(const CellModel& cell, int cable, double qdot0 = 0.0)
      : drive(cell.drives[static_cast<std::size_t>(cable)]),
        period(1.0 / cell.control.rate),
        period_ns(static_cast<std::int64_t>(std::llround(1e9 / cell.control.rate))),
        qdot(qdot0) {}

  // [N·m] torque that holds qdot constant against tension t (what a perfect feedforward sends).
  [[nodiscard]] double steady_torque(double t) const {
    const double s = qdot > 0.0 ? 1.0 : (qdot < 0.0 ? -1.0 : 0.0);
    return drive.length_per_radian() * t + drive.viscous_friction * qdot + drive.coulomb_friction * s;
  }

  // One control period with torque tau [N·m] and cable tension t [N] (both constant over it).
  void step(double tau_applied, double t) {
    constexpr int kSubsteps = 400;
    const double h = period / kSubsteps;
    const double rho = drive.length_per_radian();
    for (int n = 0; n < kSubsteps; ++n) {
      const double net = tau_applied - rho * t;  // [N·m] before friction
      if (qdot == 0.0 && std::abs(net) <= drive.coulomb_friction) {
        continue;  // sticks
      }
      const double s = qdot != 0.0 ? (qdot > 0.0 ? 1.0 : -1.0) : (net > 0.0 ? 1.0 : -1.0);
      const double next = qdot + h * (net - drive.viscous_friction * qdot - drive.coulomb_friction * s) / drive.inertia;
      qdot = (next * qdot < 0.0) ? 0.0 : next;  // friction stops a motor, it does not reverse it
    }
    tau = tau_applied;
    stamp_ns += period_ns;
  }

  DriveParameters drive;
  double period;            // [s]
  std::int64_t period_ns;   // [ns]
  double qdot = 0.0;        // [rad/s] at the end of the last period
  double tau = 0.0;         // [N·m] applied over the last period
  std::int64_t stamp_ns = 1'000'000'000;  // [ns] of the last sample
};

}  // namespace cdpr::test
