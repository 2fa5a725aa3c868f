// ControlCycle: each architecture's torque equals the sum of its named terms, the feedforward
// holds the platform (equilibrium), q_d and qdot_d agree with the IGM by finite differences, PCE's
// correction is the elastic elongation, TC1/TC2 distribute within the bounds, bumpless reset,
// torque limits, and a cycle runs without any heap allocation.
#ifndef EIGEN_RUNTIME_NO_MALLOC  // services/core defines it for every user of the core
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include "cdpr/control/control_cycle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/tda/tension_distributor.hpp"
#include "cdpr/test/test_cells.hpp"

// Counts every malloc of the process while armed: the Eigen guard above only sees code inlined
// into this file, the interposed malloc sees the libraries too (std containers, new, Eigen).
extern "C" void* __libc_malloc(std::size_t size);
namespace {
std::atomic<bool> g_count_mallocs{false};
std::atomic<int> g_mallocs{0};
}  // namespace
extern "C" void* malloc(std::size_t size) {
  if (g_count_mallocs.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1);
  return __libc_malloc(size);
}

namespace cdpr {
namespace {

const Architecture kAll[] = {Architecture::kPC1, Architecture::kPC2, Architecture::kPC2Plus,
                             Architecture::kPC3, Architecture::kPCE, Architecture::kTC1,
                             Architecture::kTC2};

ControlCycleOptions options_for(Architecture a, ControllerKind c) {
  ControlCycleOptions o;
  o.architecture = a;
  o.controller = c;
  return o;
}

// A measured state near the setpoint, with force-sensor tensions near the static ones.
ControlInput input_near(const ControlCycle& cycle, const Pose& setpoint, std::mt19937& rng) {
  const CellModel& cell = cycle.cell();
  std::normal_distribution<double> n(0.0, 1.0);
  ControlInput in;
  in.cycle = 17;
  in.setpoint_pose = setpoint;
  in.setpoint_twist << 0.05, -0.02, 0.01, 0.0, 0.01, 0.0;
  in.setpoint_acceleration << 0.1, 0.0, -0.05, 0.01, 0.0, 0.0;
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), setpoint, g), GeometryStatus::kOk);
  in.q = motor_angles_from_lengths(cell, g.length, cycle.home_lengths());
  for (int i = 0; i < 8; ++i) in.q(i) += 0.02 * n(rng);
  in.qdot = motor_speeds_from_twist(cell, g, in.setpoint_twist);
  for (int i = 0; i < 8; ++i) in.qdot(i) += 0.05 * n(rng);
  CableVector t = CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max)) * 0.3;
  for (int i = 0; i < 8; ++i) t(i) += 5.0 * n(rng);
  in.measured_tensions = t;
  in.payload = PayloadState{cell.platform.mass * 1.2, Vec3(0.05, 0.0, 0.0), true};
  MassProperties known = cell.platform;
  known.mass *= 1.1;
  in.known_mass = known;
  return in;
}

TEST(ControlCycle, EachArchitectureSendsTheSumOfItsNamedTerms) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    for (Architecture a : kAll) {
      for (ControllerKind c : {ControllerKind::kPD, ControllerKind::kSML}) {
        ControlCycle cycle(cell, options_for(a, c));
        std::mt19937 rng(21);
        const Pose setpoint = test::random_pose(cell, rng, 0.3, 0.05);
        ControlInput in = input_near(cycle, setpoint, rng);
        cycle.reset(in);
        ControlOutput out;
        for (int k = 0; k < 3; ++k) {
          const ControlStatus status = cycle.update(in, out);
          SCOPED_TRACE(std::string(name) + " " + architecture_name(a) +
                       (c == ControllerKind::kPD ? "-PD" : "-SML") + " " + to_string(status));
          ASSERT_TRUE(status == ControlStatus::kOk) << to_string(status);
          CableVector expected;
          switch (a) {
            case Architecture::kPC1:
              expected = out.tau_c;
              EXPECT_EQ(out.tau_da.norm() + out.tau_fc.norm() + out.tau_tension.norm(), 0.0);
              break;
            case Architecture::kTC2:
              expected = out.tau_tension + out.tau_fc;
              EXPECT_EQ(out.tau_da.norm(), 0.0);
              break;
            default:
              expected = out.tau_c + out.tau_da + out.tau_fc;
              EXPECT_EQ(out.tau_tension.norm(), 0.0);
          }
          EXPECT_LE((out.tau_unlimited - expected).cwiseAbs().maxCoeff(), 1e-12);
          const CableVector limit = CableVector::Constant(cell.drives[0].torque_limit);
          EXPECT_LE((out.tau - out.tau_unlimited.cwiseMax(-limit).cwiseMin(limit)).norm(), 0.0);
          EXPECT_LE((out.q_d - (out.e_q + in.q)).cwiseAbs().maxCoeff(), 1e-12);
          EXPECT_LE((out.qdot_d - (out.e_qdot + in.qdot)).cwiseAbs().maxCoeff(), 1e-12);
          if (c == ControllerKind::kPD) {
            const PdController pd(PdControllerGains::uniform(cell.control.pd));
            EXPECT_LE((out.tau_c - pd.update(out.e_q, out.e_qdot)).norm(), 1e-12);
            EXPECT_EQ(out.alpha, CableVector::Ones());
          } else {
            EXPECT_TRUE((out.alpha.array() >= 0.0).all() && (out.alpha.array() <= 1.0).all());
          }
          if (a != Architecture::kPC1) {
            const CableVector tau_fc =
                CableVector::NullaryExpr([&](Eigen::Index i) {
                  const DriveParameters& d = cell.drives[static_cast<std::size_t>(i)];
                  const double v = out.qdot_d(i);
                  return d.coulomb_friction * std::tanh(v / cell.control.friction_sign_speed) +
                         d.viscous_friction * v;
                });
            EXPECT_LE((out.tau_fc - tau_fc).cwiseAbs().maxCoeff(), 1e-12);
          }
        }
      }
    }
  }
}

TEST(ControlCycle, FeedforwardHoldsThePlatformAtRest) {
  // Equilibrium: the cable wrench of the feedforward tensions (N/r_w) tau_da balances gravity.
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    for (Architecture a : {Architecture::kPC2, Architecture::kTC1, Architecture::kTC2}) {
      ControlCycle cycle(cell, options_for(a, ControllerKind::kPD));
      ControlInput in;
      in.setpoint_pose = cell.home;
      CableGeometry g;
      g.reset(cell);
      ASSERT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), cell.home, g), GeometryStatus::kOk);
      in.q = cell.home_motor_angles;
      in.measured_tensions = cell.calibration_tensions;  // TC1's outer loop needs them
      cycle.reset(in);
      ControlOutput out;
      ASSERT_EQ(cycle.update(in, out), ControlStatus::kOk) << name << " " << architecture_name(a);
      const CableVector tau_load = a == Architecture::kTC2 ? out.tau_tension : out.tau_da;
      const Wrench w = g.W * tensions_from_torques(cell, tau_load);
      Wrench expected = Wrench::Zero();
      expected(2) = cell.platform.mass * 9.81;  // -m g; centre of mass at P: no moment
      EXPECT_LE((w - expected).norm(), 1e-6 * expected.norm()) << name << " " << architecture_name(a);
      EXPECT_LE((out.e_q - out.delta_q_t).norm(), 1e-12);  // at home, q_d = q_home (+ TC1 loop)
      if (a != Architecture::kPC2) {
        EXPECT_TRUE(out.tda_used);
        EXPECT_GE(out.t_desired.minCoeff(), cell.tension.min - 1e-6);
        EXPECT_LE(out.t_desired.maxCoeff(), cell.tension.max + 1e-6);
      }
    }
  }
}

TEST(ControlCycle, DesiredJointMotionMatchesTheIgmByFiniteDifferences) {
  const CellModel& cell = test::cell("romp");
  ControlCycle cycle(cell, options_for(Architecture::kPC2, ControllerKind::kPD));
  std::mt19937 rng(5);
  const Pose x = test::random_pose(cell, rng, 0.3, 0.1);
  Twist v;
  v << 0.2, -0.1, 0.3, 0.05, -0.02, 0.04;
  const double h = 1e-6;
  ControlInput in;
  ControlOutput plus, minus, mid;
  in.setpoint_pose = apply_increment(x, h * v);
  (void)cycle.update(in, plus);
  in.setpoint_pose = apply_increment(x, -h * v);
  (void)cycle.update(in, minus);
  in.setpoint_pose = x;
  in.setpoint_twist = v;
  (void)cycle.update(in, mid);
  const CableVector fd = (plus.q_d - minus.q_d) / (2 * h);
  EXPECT_LE((fd - mid.qdot_d).cwiseAbs().maxCoeff(), 1e-5 * mid.qdot_d.cwiseAbs().maxCoeff());
  // Raising the platform shortens every cable: every motor winds in (q increases).
  in.setpoint_pose.position.z() += 0.01;
  in.setpoint_twist.setZero();
  ControlOutput up;
  (void)cycle.update(in, up);
  EXPECT_GT((up.q_d - mid.q_d).minCoeff(), 0.0);
}

TEST(ControlCycle, PceCorrectionEqualsTheElasticElongationOfTheFeedforwardTensions) {
  const CellModel& cell = test::cell("romp");
  ControlCycle pce(cell, options_for(Architecture::kPCE, ControllerKind::kPD));
  ControlCycle pc2p(cell, options_for(Architecture::kPC2Plus, ControllerKind::kPD));
  std::mt19937 rng(8);
  ControlInput in = input_near(pce, test::random_pose(cell, rng, 0.3, 0.05), rng);
  in.measured_tensions.reset();  // not needed: the elongation of t_d = W+ w_ff
  pce.reset(in);
  pc2p.reset(in);
  ControlOutput a, b;
  ASSERT_EQ(pce.update(in, a), ControlStatus::kOk);
  ASSERT_EQ(pc2p.update(in, b), ControlStatus::kOk);
  // The feedforward tensions carry the platform: W t_d = w_ff.
  ASSERT_GT(a.t_desired.norm(), 0.0);
  const CableVector dl = elastic_elongations(cell, a.l_d, a.t_desired, cell.calibration_tensions);
  EXPECT_LE((a.delta_l_E - dl).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((a.delta_q_E - dl.cwiseQuotient(length_per_radian(cell))).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((a.q_d - b.q_d - a.delta_q_E).cwiseAbs().maxCoeff(), 1e-9);
  // Hand computation for cable 1: (l + L_WA)(t - t_cal) / (E S).
  const double dl1 = (a.l_d(0) + cell.cables[0].dead_length) * (a.t_desired(0) - cell.calibration_tensions(0)) /
                     (cell.cables[0].young_modulus * cell.cables[0].cross_section);
  EXPECT_NEAR(a.delta_l_E(0), dl1, 1e-15);
  // A heavier known mass stretches the cables more: the motors wind in further on the whole.
  MassProperties heavier = cell.platform;
  heavier.mass *= 1.5;
  heavier.inertia_at_com *= 1.5;
  in.known_mass = heavier;
  ControlOutput c;
  ASSERT_EQ(pce.update(in, c), ControlStatus::kOk);
  EXPECT_GT(c.t_desired.sum(), a.t_desired.sum());
  EXPECT_GT(c.delta_l_E.sum(), a.delta_l_E.sum());
}

TEST(ControlCycle, PceOnMeasuredTensionsUsesTheFilteredTensions) {
  const CellModel& cell = test::cell("romp");
  ControlCycleOptions options = options_for(Architecture::kPCE, ControllerKind::kPD);
  options.pce_tensions = PceTensions::kMeasured;
  ControlCycle pce(cell, options);
  std::mt19937 rng(8);
  ControlInput in = input_near(pce, test::random_pose(cell, rng, 0.3, 0.05), rng);
  CableVector t;
  t << 900, 1200, 700, 1500, 1000, 800, 1300, 1100;  // heavier than at calibration
  in.measured_tensions = t;
  pce.reset(in);
  ControlOutput a;
  ASSERT_EQ(pce.update(in, a), ControlStatus::kOk);
  const CableVector dl = elastic_elongations(cell, a.l_d, t, cell.calibration_tensions);
  EXPECT_LE((a.delta_l_E - dl).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(a.delta_q_E.minCoeff(), 0.0);  // stretched cables: wind in more
  // Without tensions the correction is zero and the cycle says why.
  in.measured_tensions.reset();
  EXPECT_EQ(pce.update(in, a), ControlStatus::kMissingTensions);
}

TEST(ControlCycle, Pc3UsesTheEstimateAndHoldsTheLastValidOne) {
  const CellModel& cell = test::cell("romp");
  ControlCycle cycle(cell, options_for(Architecture::kPC3, ControllerKind::kPD));
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = cell.home_motor_angles;
  cycle.reset(in);
  ControlOutput out;
  (void)cycle.update(in, out);
  EXPECT_EQ(out.mass_used, MassUsed::kPlatform);
  EXPECT_DOUBLE_EQ(out.mass, cell.platform.mass);
  in.payload = PayloadState{615.0, Vec3(0.09, 0.01, 0.0), true};
  (void)cycle.update(in, out);
  EXPECT_EQ(out.mass_used, MassUsed::kEstimate);
  EXPECT_DOUBLE_EQ(out.mass, 615.0);
  const double tau_sum = out.tau_da.sum();
  in.payload = PayloadState{100.0, Vec3::Zero(), false};
  (void)cycle.update(in, out);
  EXPECT_EQ(out.mass_used, MassUsed::kLastValidEstimate);
  EXPECT_DOUBLE_EQ(out.mass, 615.0);
  EXPECT_NEAR(out.tau_da.sum(), tau_sum, 1e-9);
  // The moment of the off-centre mass appears in the feedforward wrench: M_y = -m g0 s_x.
  EXPECT_NEAR(out.wrench_feedforward(4), -615.0 * 9.81 * 0.09, 1e-6);
}

TEST(ControlCycle, Tc1CorrectionIsTheSaturatedTensionError) {
  const CellModel& cell = test::cell("romp");
  ControlCycle cycle(cell, options_for(Architecture::kTC1, ControllerKind::kPD));
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = cell.home_motor_angles;
  CableVector t = CableVector::Constant(400.0);
  t(3) = 5000.0;  // far above t_d: saturated correction
  in.measured_tensions = t;
  cycle.reset(in);
  ControlOutput out;
  ASSERT_EQ(cycle.update(in, out), ControlStatus::kOk);
  const double k = cell.control.tension_loop_gain, lim = cell.control.tension_loop_limit;
  for (int i = 0; i < 8; ++i) {
    const double expected = std::clamp(k * (out.t_desired(i) - t(i)), -lim, lim);
    EXPECT_NEAR(out.delta_q_t(i), expected, 1e-12);
  }
  EXPECT_DOUBLE_EQ(out.delta_q_t(3), -lim);
  EXPECT_LE((out.tau_da - torques_from_tensions(cell, out.t_desired)).norm(), 1e-12);
}

TEST(ControlCycle, Tc2DistributesTheControllerWrenchWithinTheBounds) {
  const CellModel& cell = test::cell("rowc");
  ControlCycle cycle(cell);  // the cell's own architecture: TC2-PD with SOTDA
  ASSERT_EQ(cycle.architecture(), Architecture::kTC2);
  std::mt19937 rng(2);
  ControlInput in = input_near(cycle, cell.home, rng);
  in.external_wrench << 0.0, 30.0, 0.0, 0.0, 0.0, 0.0;  // water jet
  cycle.reset(in);
  ControlOutput out;
  ASSERT_EQ(cycle.update(in, out), ControlStatus::kOk);
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), in.setpoint_pose, g), GeometryStatus::kOk);
  EXPECT_LE((g.W * out.t_desired - out.wrench_total).norm(), 1e-6);
  EXPECT_LE((out.wrench_controller - g.W * tensions_from_torques(cell, out.tau_c)).norm(), 1e-9);
  EXPECT_LE((out.wrench_total - out.wrench_feedforward - out.wrench_controller).norm(), 1e-12);
  EXPECT_GE(out.t_desired.minCoeff(), cell.tension.min - 1e-6);
  EXPECT_LE(out.t_desired.maxCoeff(), cell.tension.max + 1e-6);
  EXPECT_EQ(out.tda.method, TdaMethod::kStiffnessOriented);
  // An overwhelming lateral force makes the distribution infeasible: a safety event.
  in.external_wrench << 0.0, -5000.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(cycle.update(in, out), ControlStatus::kTdaInfeasible);
  EXPECT_TRUE(out.tau.allFinite());
}

// The setpoint drawn away from the platform along y until the PD's wrench has no distribution
// within the bounds: TC2 then applies the largest share of the controller wrench that has one, so
// the tensions stay within the bounds and change little at the edge (no jump).
TEST(ControlCycle, Tc2SaturatesTheControllerWrenchWhereTheDistributionEnds) {
  const CellModel& cell = test::cell("rowc");
  ControlCycle cycle(cell);
  ASSERT_EQ(cycle.architecture(), Architecture::kTC2);
  CableGeometry g;
  g.reset(cell);
  ControlInput in;
  in.setpoint_pose = cell.home;
  ASSERT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), cell.home, g), GeometryStatus::kOk);
  in.q = motor_angles_from_lengths(cell, g.length, cycle.home_lengths());  // the platform at home
  cycle.reset(in);
  ControlOutput out;
  CableVector previous = CableVector::Zero();
  bool was_feasible = true;
  int infeasible = 0;
  double edge_step = 0.0;  // [N] largest tension change at a feasible -> infeasible transition
  double worst_step = 0.0;  // [N] over the whole sweep
  for (int k = 0; k <= 4000; ++k) {
    in.cycle = static_cast<std::uint64_t>(k);
    in.setpoint_pose.position = cell.home.position + Vec3(0.0, -2e-5 * k, 0.0);  // [m] 0 .. 80 mm
    const ControlStatus st = cycle.update(in, out);
    ASSERT_TRUE(st == ControlStatus::kOk || st == ControlStatus::kTdaInfeasible) << k << ": " << to_string(st);
    const bool feasible = st == ControlStatus::kOk;
    ASSERT_GE(out.t_desired.minCoeff(), cell.tension.distribution_min() - 1e-6) << k;
    ASSERT_LE(out.t_desired.maxCoeff(), cell.tension.distribution_max() + 1e-6) << k;
    ASSERT_TRUE(out.tau.allFinite()) << k;
    ASSERT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), in.setpoint_pose, g), GeometryStatus::kOk);
    EXPECT_LE((g.W * out.t_desired - out.wrench_total).norm(), 1e-6) << k << ": the applied wrench is distributed";
    if (!feasible) {
      ++infeasible;
      // w_total = w_ff + lambda w_c with 0 <= lambda < 1.
      const Wrench applied = out.wrench_total - out.wrench_feedforward;
      const double lambda = applied.dot(out.wrench_controller) / out.wrench_controller.squaredNorm();
      EXPECT_GE(lambda, 0.0) << k;
      EXPECT_LT(lambda, 1.0) << k;
      EXPECT_LE((applied - lambda * out.wrench_controller).norm(), 1e-9 * out.wrench_controller.norm()) << k;
    }
    if (k > 0) {
      const double step = (out.t_desired - previous).cwiseAbs().maxCoeff();
      worst_step = std::max(worst_step, step);
      if (was_feasible && !feasible) edge_step = std::max(edge_step, step);
    }
    previous = out.t_desired;
    was_feasible = feasible;
  }
  std::printf("[control] rowc TC2 setpoint drawn 80 mm along -y: %d infeasible cycles, tension step at the edge "
              "%.2f N, largest step %.2f N\n",
              infeasible, edge_step, worst_step);
  EXPECT_GT(infeasible, 100) << "the sweep must reach beyond the feasible set";
  EXPECT_LT(edge_step, 5.0) << "[N]";
}

// The first cycle of the sweep above (setpoint drawn along -y from home, 0.02 mm a cycle) whose
// distribution is infeasible, and the wrench [N] applied there; -1 when none within 80 mm.
std::pair<int, Wrench> first_infeasible_cycle(const CellModel& cell, bool stopping = false) {
  ControlCycle cycle(cell);
  CableGeometry g;
  g.reset(cell);
  ControlInput in;
  in.setpoint_pose = cell.home;
  EXPECT_EQ(compute_cable_geometry(cell, cycle.kinematic_model(), cell.home, g), GeometryStatus::kOk);
  in.q = motor_angles_from_lengths(cell, g.length, cycle.home_lengths());
  cycle.reset(in);
  ControlOutput out;
  in.stopping = stopping;
  for (int k = 0; k <= 4000; ++k) {
    in.cycle = static_cast<std::uint64_t>(k);
    in.setpoint_pose.position = cell.home.position + Vec3(0.0, -2e-5 * k, 0.0);
    if (cycle.update(in, out) == ControlStatus::kTdaInfeasible) return {k, out.wrench_total};
  }
  return {-1, Wrench::Zero()};
}

// tension.stop_reserve_n: the distribution works within [min + r, max - r], so it is declared
// infeasible (a stop on ROWC) while a distribution within [min, max] still exists, and the tensions
// held at the stop keep the reserve for what happens until the brakes hold.
TEST(ControlCycle, Tc2DeclaresTheDistributionInfeasibleWithTheStopReserveStillAvailable) {
  const CellModel& rowc = test::cell("rowc");
  ASSERT_GT(rowc.tension.stop_reserve, 0.0);
  CellModel no_reserve = rowc;
  no_reserve.tension.stop_reserve = 0.0;
  const auto [with_k, with_wrench] = first_infeasible_cycle(rowc);
  const auto [without_k, without_wrench] = first_infeasible_cycle(no_reserve);
  ASSERT_GT(with_k, 0);
  ASSERT_GT(without_k, 0);
  std::printf("[control] rowc TC2 sweep: infeasible from %.2f mm with the %.0f N reserve (|f_y| %.1f N), from "
              "%.2f mm without (|f_y| %.1f N)\n",
              0.02 * with_k, rowc.tension.stop_reserve, std::abs(with_wrench(1)), 0.02 * without_k,
              std::abs(without_wrench(1)));
  EXPECT_LT(with_k, without_k) << "the reserve must end the distribution earlier";
  // Where the reserve ends it, the full range [min, max] still distributes the applied wrench.
  CableGeometry g;
  g.reset(rowc);
  Pose at = rowc.home;
  at.position += Vec3(0.0, -2e-5 * with_k, 0.0);
  ASSERT_EQ(compute_cable_geometry(rowc, rowc.kinematic_model, at, g), GeometryStatus::kOk);
  TdaInput tin = make_tda_input(rowc, g, with_wrench);
  EXPECT_DOUBLE_EQ(tin.t_min(0), rowc.tension.min + rowc.tension.stop_reserve);
  tin.t_min.setConstant(rowc.tension.min);
  tin.t_max.setConstant(rowc.tension.max);
  TensionDistributor tda;
  TdaResult tout;
  EXPECT_EQ(tda.solve(tin, tout), TdaStatus::kOk) << "no distribution within [min, max] where the reserve ends";
}

// While a stop is under way (ControlInput::stopping: SafetyState STOPPING) the reserve is the
// stop's: the same sweep distributes within [min, max] up to where the cell without a reserve ends.
TEST(ControlCycle, Tc2DistributesWithinTheWholeRangeWhileStopping) {
  const CellModel& rowc = test::cell("rowc");
  CellModel no_reserve = rowc;
  no_reserve.tension.stop_reserve = 0.0;
  const auto [operating_k, operating_wrench] = first_infeasible_cycle(rowc);
  const auto [stopping_k, stopping_wrench] = first_infeasible_cycle(rowc, true);
  const auto [full_k, full_wrench] = first_infeasible_cycle(no_reserve);
  ASSERT_GT(operating_k, 0);
  EXPECT_GT(stopping_k, operating_k);
  EXPECT_EQ(stopping_k, full_k);
}

TEST(ControlCycle, SmlResetIsBumpless) {
  const CellModel& cell = test::cell("romp");
  ControlCycle cycle(cell, options_for(Architecture::kPC1, ControllerKind::kSML));
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = cell.home_motor_angles;
  in.measured_tensions = cell.calibration_tensions;
  cycle.reset(in);
  ControlOutput out;
  ASSERT_EQ(cycle.update(in, out), ControlStatus::kOk);
  // At rest on the setpoint the first torque holds the measured tensions.
  EXPECT_LE((out.tau - torques_from_tensions(cell, cell.calibration_tensions)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ControlCycle, ClampsToTheTorqueLimit) {
  const CellModel& cell = test::cell("romp");
  ControlCycle cycle(cell, options_for(Architecture::kPC2, ControllerKind::kPD));
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = cell.home_motor_angles;
  in.q(1) -= 10.0;  // 10 rad behind
  cycle.reset(in);
  ControlOutput out;
  ASSERT_EQ(cycle.update(in, out), ControlStatus::kOk);
  EXPECT_EQ(out.saturated, 1u << 1);
  EXPECT_DOUBLE_EQ(out.tau(1), cell.drives[1].torque_limit);
  EXPECT_GT(out.tau_unlimited(1), cell.drives[1].torque_limit);
}

TEST(ControlCycle, HoldsTheDesiredMotionWhenTheIgmFails) {
  const CellModel& cell = test::cell("rowc");
  ControlCycle cycle(cell, options_for(Architecture::kPC2, ControllerKind::kPD));
  ControlInput in;
  in.setpoint_pose = cell.home;
  cycle.reset(in);
  ControlOutput good, bad;
  ASSERT_EQ(cycle.update(in, good), ControlStatus::kOk);
  in.setpoint_pose.position = cell.exit_points.col(0) - cell.anchors_platform.col(0);  // B_1 = A_1
  EXPECT_EQ(cycle.update(in, bad), ControlStatus::kGeometryFailure);
  EXPECT_EQ(bad.q_d, good.q_d);
  EXPECT_TRUE(bad.tau.allFinite());
}

TEST(ControlCycle, RejectsAnUnusableConfiguration) {
  CellModel cell = test::cell("romp");
  cell.control.rate = 0.0;
  EXPECT_THROW(ControlCycle{cell}, std::invalid_argument);
  cell = test::cell("romp");
  cell.drives[2].torque_limit = 0.0;
  EXPECT_THROW(ControlCycle{cell}, std::invalid_argument);
}

// The real-time path allocates nothing: every architecture, both controllers, both cells.
TEST(ControlCycle, UpdateDoesNotAllocate) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    for (Architecture a : kAll) {
      for (ControllerKind c : {ControllerKind::kPD, ControllerKind::kSML}) {
        ControlCycle cycle(cell, options_for(a, c));
        std::mt19937 rng(1);
        ControlInput in = input_near(cycle, test::random_pose(cell, rng, 0.3, 0.05), rng);
        cycle.reset(in);
        ControlOutput out;
        g_mallocs = 0;
        Eigen::internal::set_is_malloc_allowed(false);
        g_count_mallocs = true;
        for (int k = 0; k < 10; ++k) {
          in.cycle += 1;
          in.setpoint_pose.position.x() += 1e-4;
          (void)cycle.update(in, out);
        }
        g_count_mallocs = false;
        Eigen::internal::set_is_malloc_allowed(true);
        EXPECT_EQ(g_mallocs.load(), 0) << name << " " << architecture_name(a);
      }
    }
  }
}

TEST(ControlCycle, MallocCounterWorks) {
  g_mallocs = 0;
  g_count_mallocs = true;
  void* p = std::malloc(64);
  g_count_mallocs = false;
  std::free(p);
  EXPECT_EQ(g_mallocs.load(), 1);
}

}  // namespace
}  // namespace cdpr
