// SML controller: adaptation law bounds, twisting limit, and the closed-loop sign proof on one
// ROMP motor driving a cable that holds a hanging mass through an elastic cable.
#include "cdpr/control/sml_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "cdpr/control/pd_controller.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(SmlController, AlphaStaysInUnitInterval) {
  const SmlGains g = test::cell("romp").control.sml;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int k = 0; k < 10000; ++k) {
    const double s = u(rng) * std::pow(10.0, -4.0 * (k % 3));
    const double sd = u(rng) * std::pow(10.0, -4.0 * (k % 5 == 0));
    const double a = SmlController::adaptation(g, s, sd);
    ASSERT_GE(a, 0.0);
    ASSERT_LE(a, 1.0);
  }
  EXPECT_DOUBLE_EQ(SmlController::adaptation(g, 0.0, 0.0), 1.0);  // at rest: linear law
  EXPECT_DOUBLE_EQ(SmlController::adaptation(g, 1e6, 1e6), 0.0);  // far away: twisting
}

TEST(SmlController, AlphaInClosedLoopStaysInUnitInterval) {
  const CellModel& cell = test::cell("romp");
  SmlController sml(cell.control.sml, 0.002, CableVector::Constant(30.0));
  SmlOutput out;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.5);
  for (int k = 0; k < 2000; ++k) {
    CableVector e, ed;
    for (int i = 0; i < kCableCount; ++i) {
      e(i) = n(rng);
      ed(i) = 10.0 * n(rng);
    }
    (void)sml.update(e, ed, out);
    ASSERT_TRUE((out.alpha.array() >= 0.0).all() && (out.alpha.array() <= 1.0).all());
  }
}

TEST(SmlController, ZeroEpsilonReducesToTwisting) {
  SmlGains g = test::cell("romp").control.sml;
  g.eps_sigma = 0.0;
  g.eps_sigma_dot = 0.0;
  g.sigma_dot_filter_hz = 0.0;
  const double T = 0.002;
  SmlController sml(g, T, CableVector::Constant(30.0));
  CableVector e = CableVector::LinSpaced(-0.4, 0.3);  // [rad]
  CableVector ed = CableVector::LinSpaced(0.5, -0.2); // [rad/s]
  sml.reset(e, ed, CableVector::Zero());
  SmlOutput out;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (int k = 0; k < 50; ++k) {
    const CableVector e_prev = e, ed_prev = ed;
    const CableVector tau_prev = sml.tau_c();
    for (int i = 0; i < kCableCount; ++i) {
      e(i) += u(rng);
      ed(i) += u(rng);
    }
    (void)sml.update(e, ed, out);
    for (int i = 0; i < kCableCount; ++i) {
      const double s = (ed(i) + g.lambda * e(i)) / kDeg;
      const double s_prev = (ed_prev(i) + g.lambda * e_prev(i)) / kDeg;
      const double sd = (s - s_prev) / T;
      auto sgn = [](double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); };
      ASSERT_EQ(out.alpha(i), 0.0);
      const double expected = g.k1 * sgn(s) + g.k2 * sgn(sd);  // twisting algorithm
      ASSERT_NEAR(out.tau_c_dot(i), expected, 1e-12);
      ASSERT_NEAR(out.tau_c(i), tau_prev(i) + T * expected, 1e-12);
    }
  }
}

TEST(SmlController, UnitAlphaIsTheLinearLaw) {
  // beta = 0 forces alpha = 1: tau_c = K2 sigma + K1 int sigma (degrees), checked after N steps.
  SmlGains g = test::cell("romp").control.sml;
  g.beta = 0.0;
  g.sigma_dot_filter_hz = 0.0;
  const double T = 0.002;
  SmlController sml(g, T, CableVector::Constant(1e6));
  CableVector e = CableVector::Constant(0.01), ed = CableVector::Constant(0.0);
  sml.reset(e, ed, CableVector::Zero());
  const double s0 = (g.lambda * 0.01) / kDeg;
  double integral = 0.0, s = s0;
  SmlOutput out;
  for (int k = 1; k <= 100; ++k) {
    e.setConstant(0.01 + 1e-4 * k);
    ed.setConstant(0.05);
    s = (0.05 + g.lambda * e(0)) / kDeg;
    integral += T * s;
    (void)sml.update(e, ed, out);
  }
  EXPECT_NEAR(out.tau_c(0), g.k2 * (s - s0) + g.k1 * integral, 1e-9);
  EXPECT_DOUBLE_EQ(out.alpha(0), 1.0);
}

TEST(SmlController, AntiWindupClampsToTheTorqueLimit) {
  const SmlGains g = test::cell("romp").control.sml;
  SmlController sml(g, 0.002, CableVector::Constant(3.0));
  SmlOutput out;
  SmlStatus status = SmlStatus::kOk;
  for (int k = 0; k < 5000; ++k) {
    status = sml.update(CableVector::Constant(1.0), CableVector::Zero(), out);
  }
  EXPECT_EQ(status, SmlStatus::kSaturated);
  EXPECT_DOUBLE_EQ(out.tau_c.maxCoeff(), 3.0);
  // Reversing the error unwinds immediately (no stored excess).
  (void)sml.update(CableVector::Constant(-1.0), CableVector::Zero(), out);
  EXPECT_LT(out.tau_c.maxCoeff(), 3.0);
}

TEST(SmlController, RejectsInvalidGains) {
  SmlGains g = test::cell("romp").control.sml;
  g.beta = -1.0;
  EXPECT_THROW(SmlController(g, 0.002, CableVector::Constant(30.0)), std::invalid_argument);
  g = test::cell("romp").control.sml;
  EXPECT_THROW(SmlController(g, 0.0, CableVector::Constant(30.0)), std::invalid_argument);
}

// One ROMP drive: motor I_q q'' = tau - (r_w/N) t - F_v q' - F_c sign(q'), winding a steel cable
// (stiffness E S / (l + L_WA)) that holds a hanging mass m (one eighth of MP): m y'' = t - m g0,
// t = max(0, t0 + k ((r_w/N) q - y) + c ((r_w/N) q' - y')).  Integrated at 10 substeps per
// control period (semi-implicit Euler); the controller runs at the cell rate.
struct SingleMotorPlant {
  double inertia, rho, fc, fv, k, c, m, g0 = 9.81;
  double q = 0, qdot = 0, y = 0, ydot = 0;
  double t0;
  explicit SingleMotorPlant(const CellModel& cell) {
    const DriveParameters& d = cell.drives[0];
    inertia = d.inertia;
    rho = d.length_per_radian();
    fc = d.coulomb_friction;
    fv = d.viscous_friction;
    m = cell.platform.mass / 8.0;
    k = cell.cables[0].axial_stiffness() / (3.0 + cell.cables[0].dead_length);
    c = 2.0 * 0.05 * std::sqrt(k * m);  // 5 % structural damping of the cable-mass mode
    t0 = m * g0;
  }
  double tension() const {
    return std::max(0.0, t0 + k * (rho * q - y) + c * (rho * qdot - ydot));
  }
  void step(double tau, double period) {
    const int n = 10;
    const double h = period / n;
    for (int s = 0; s < n; ++s) {
      const double t = tension();
      // Coulomb friction with sticking: at rest the motor stays put while the driving torque is
      // inside the friction band; a speed that would cross zero within a substep stops at zero.
      const double drive = tau - rho * t - fv * qdot;
      if (qdot == 0.0 && std::abs(drive) <= fc) {
        // stuck
      } else {
        const double dir = qdot != 0.0 ? (qdot > 0 ? 1.0 : -1.0) : (drive > 0 ? 1.0 : -1.0);
        const double next = qdot + h * (drive - fc * dir) / inertia;
        qdot = (qdot != 0.0 && next * qdot < 0.0) ? 0.0 : next;
      }
      ydot += h * (t - m * g0) / m;
      q += h * qdot;
      y += h * ydot;
    }
  }
};

struct LoopResult {
  double final_error;      // [rad] |q_d - q| at the end
  double max_error;        // [rad] max |q_d - q| during the run
  double max_late_error;   // [rad] max |q_d - q| over the last third of the run
  double final_speed;      // [rad/s]
};

// sigma_dot cut-off used for the convergence proof. The seed gives lambda, beta, eps, K1, K2
// (table 4.2) but no cut-off; 10 Hz is our design value. With 20 Hz (the current romp.textproto
// assumption) or more the sampled loop ends in a stick-slip limit cycle of about 1-1.5 degrees
// against the Coulomb friction instead of converging (see StaysBoundedWhateverTheSigmaDotFilter).
constexpr double kDesignSigmaDotFilter = 10.0;  // [Hz]

SmlGains seed_romp_gains(double sigma_dot_filter_hz) {
  SmlGains g = test::cell("romp").control.sml;  // lambda, beta, eps, K1, K2 of the seed
  g.sigma_dot_filter_hz = sigma_dot_filter_hz;
  return g;
}

// Step of q_d by `step` [rad] from rest; `sign` = +1: the law of docs/design/control.md "Controllers", -1: the seed's printed
// signs (the errors enter negated, which is the same as flipping both signs of the law).
LoopResult run_sml(const SmlGains& gains, double step, double sign, double duration) {
  const CellModel& cell = test::cell("romp");
  const double T = 1.0 / cell.control.rate;
  SingleMotorPlant plant(cell);
  SmlController sml(gains, T, CableVector::Constant(cell.drives[0].torque_limit));
  // Bumpless start: the integrator holds the static load.
  sml.reset(CableVector::Zero(), CableVector::Zero(), CableVector::Constant(plant.rho * plant.t0));
  SmlOutput out;
  LoopResult r{0, 0, 0, 0};
  const int cycles = static_cast<int>(duration / T);
  for (int k = 0; k < cycles; ++k) {
    const double e = step - plant.q;
    const double ed = -plant.qdot;
    (void)sml.update(CableVector::Constant(sign * e), CableVector::Constant(sign * ed), out);
    r.max_error = std::max(r.max_error, std::abs(e));
    if (3 * k >= 2 * cycles) r.max_late_error = std::max(r.max_late_error, std::abs(e));
    plant.step(out.tau_c(0), T);
    if (!std::isfinite(plant.q) || std::abs(plant.q) > 1e4) break;
  }
  r.final_error = std::abs(step - plant.q);
  r.final_speed = std::abs(plant.qdot);
  return r;
}

TEST(SmlClosedLoop, ConvergesFromAStepWithTheSeedRompGains) {
  const double step = 20.0 * kDeg;
  const LoopResult r = run_sml(seed_romp_gains(kDesignSigmaDotFilter), step, +1.0, 60.0);
  // sigma = e_dot + 0.15 e slides to zero, then e decays as exp(-0.15 t): 20 deg -> ~0.005 deg.
  EXPECT_LT(r.final_error, 0.2 * kDeg) << "final error " << r.final_error / kDeg << " deg";
  EXPECT_LT(r.final_speed, 0.5 * kDeg);
  EXPECT_LT(r.max_error, 1.5 * step);  // no large overshoot
}

TEST(SmlClosedLoop, StaysBoundedWhateverTheSigmaDotFilter) {
  const double step = 20.0 * kDeg;
  for (double hz : {0.0, test::cell("romp").control.sml.sigma_dot_filter_hz, 50.0, 100.0}) {
    const LoopResult r = run_sml(seed_romp_gains(hz), step, +1.0, 60.0);
    EXPECT_LT(r.max_late_error, 3.0 * kDeg) << hz << " Hz: " << r.max_late_error / kDeg << " deg";
    EXPECT_LT(r.max_error, 1.5 * step) << hz << " Hz";
  }
}

TEST(SmlClosedLoop, TheSeedsPrintedSignDiverges) {
  const double step = 20.0 * kDeg;
  const LoopResult r = run_sml(seed_romp_gains(kDesignSigmaDotFilter), step, -1.0, 20.0);
  EXPECT_GT(r.max_error, 50.0 * step) << "max error " << r.max_error / kDeg << " deg";
}

TEST(PdClosedLoop, ConvergesToTheStaticLoadErrorWithTheSeedRompGains) {
  const CellModel& cell = test::cell("romp");
  const double T = 1.0 / cell.control.rate;
  SingleMotorPlant plant(cell);
  const PdController pd(PdControllerGains::uniform(cell.control.pd));
  const double step = 20.0 * kDeg;
  for (int k = 0; k < static_cast<int>(10.0 / T); ++k) {
    const CableVector tau = pd.update(CableVector::Constant(step - plant.q),
                                      CableVector::Constant(-plant.qdot));
    plant.step(tau(0), T);
  }
  // Without feedforward the PD holds the load with a static error: K_p e = (r_w/N) t (+ the
  // Coulomb friction band). Cross-check against that equilibrium, not against the controller.
  const double static_error = plant.rho * plant.tension() / cell.control.pd.kp;
  const double friction_band = plant.fc / cell.control.pd.kp;
  EXPECT_NEAR(step - plant.q, static_error, friction_band + 1e-6);
  EXPECT_GT(step - plant.q, 0.0);
  EXPECT_LT(std::abs(plant.qdot), 1e-3);
}

TEST(PdClosedLoop, RejectsNegativeGains) {
  EXPECT_THROW((void)PdControllerGains::uniform({-1.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace cdpr
