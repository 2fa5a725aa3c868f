// ControlCycle in closed loop with the plant (cdpr/plant/plant.hpp), without processes: the same
// chain as cdpr-control + cdpr-sim in lockstep (the cycle answers the encoders of cycle k, the plant
// steps one period with that torque). ROWC holding its home pose:
//  - TC2-PD with SOTDA nu = 0.9 (the cell's architecture) keeps every cable taut. Before the fix the
//    start step of the distribution (calibration tensions -> SOTDA: -63 N on cables 2, 3, 6, 7) ran
//    through the undamped internal-tension modes and cables 2, 3, 6, 7 fell to 0 N after 100 ms,
//    and the PD error of 21 deg that the TDA's internal tensions leave on those motors became a
//    platform wrench (the platform rose 0.4-0.6 mm);
//  - PC2-PD and TC1-PD (the references of the bug report: lowest tensions 13 N and 37 N) too;
//  - TC2 with the water jet's 30 N reaction on from the start;
//  - TC2 along a fast move (the machine's limits, 0.5 m/s^2): every cable stays at t_min or above
//    with the winches' inertia in the torque (tau_J); without it the lowest true tension is lower
//    by the inertia's share (measured: 21.5 N with tau_J, 19.1 N without).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

#include "cdpr/control/control_cycle.hpp"
#include "cdpr/model/water_jet_ramp.hpp"
#include "cdpr/plant/plant.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"
#include "cdpr/trajectory/s_curve.hpp"
#include "cdpr/trajectory/trajectory.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct HoldResult {
  CableVector tension_min = CableVector::Constant(1e300);  // [N] true, every cycle
  CableVector tension_max = CableVector::Constant(-1e300); // [N]
  double excursion = 0.0;                                   // [m] max |p - p0|
  double late_joint_error = 0.0;                            // [deg] max |e_q| over the second half
  bool tda_feasible = true;
};

HoldResult hold(const CellModel& cell, Architecture architecture, int cycles, bool jet) {
  ControlCycleOptions options;
  options.architecture = architecture;
  ControlCycle control(cell, options);
  Plant plant(cell);  // at home, static equilibrium near the calibration tensions, brakes on
  const Vec3 p0 = plant.pose().position;
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = plant.motor_angles();
  WaterJetRamp jet_ramp(cell.water_jet);  // the control's model of the plant's build-up
  control.reset(in);
  PlantInput drive;
  drive.enable = true;
  drive.io.water_jet = jet;
  PlantOutput measured;
  ControlOutput out;
  HoldResult r;
  for (int k = 0; k < cycles; ++k) {
    in.cycle = static_cast<std::uint64_t>(k);
    in.q = k == 0 ? plant.motor_angles() : measured.q;
    in.qdot = k == 0 ? plant.motor_speeds() : measured.qdot;
    in.external_wrench = jet_ramp.update(jet, plant.period());
    if (control.update(in, out) == ControlStatus::kTdaInfeasible) r.tda_feasible = false;
    drive.torque = out.tau;
    EXPECT_EQ(plant.step(drive, measured), StepResult::kOk);
    r.tension_min = r.tension_min.cwiseMin(measured.truth.tension);
    r.tension_max = r.tension_max.cwiseMax(measured.truth.tension);
    r.excursion = std::max(r.excursion, (measured.truth.pose.position - p0).norm());
    if (k >= cycles / 2) r.late_joint_error = std::max(r.late_joint_error, out.e_q.cwiseAbs().maxCoeff() * kDeg);
  }
  return r;
}

TEST(ControlCycleClosedLoop, RowcTc2SotdaHoldsWithEveryCableTaut) {
  const CellModel& cell = test::cell("rowc");
  ASSERT_EQ(cell.control.architecture, Architecture::kTC2);
  ASSERT_EQ(cell.control.tda.method, TdaMethod::kStiffnessOriented);
  const HoldResult r = hold(cell, Architecture::kTC2, 1000, false);  // 2 s
  EXPECT_TRUE(r.tda_feasible);
  // Measured after the fix: lowest 26.6 N (cables 2, 3), highest 71 N; before: 0 N.
  EXPECT_GE(r.tension_min.minCoeff(), cell.tension.min) << r.tension_min.transpose();
  EXPECT_LE(r.tension_max.maxCoeff(), cell.tension.max) << r.tension_max.transpose();
  // Within the friction band of the motors (0.05 N·m = 6.25 N of cable): 0.45 mm measured.
  EXPECT_LT(r.excursion, 0.6e-3);
  // q_d carries the elastic elongation of t_d: the PD error no longer holds 21 deg (4.4 measured).
  EXPECT_LT(r.late_joint_error, 8.0);
}

TEST(ControlCycleClosedLoop, RowcTc2HoldsAgainstTheWaterJet) {
  const CellModel& cell = test::cell("rowc");
  ASSERT_TRUE(cell.water_jet.present);
  const HoldResult r = hold(cell, Architecture::kTC2, 1000, true);
  EXPECT_TRUE(r.tda_feasible);
  EXPECT_GE(r.tension_min.minCoeff(), cell.tension.min) << r.tension_min.transpose();
  EXPECT_LE(r.tension_max.maxCoeff(), cell.tension.max) << r.tension_max.transpose();
  // The jet's 30 N step at start excites the soft lateral mode (3.3 Hz) while the motors stick:
  // 3.7 mm peak measured, tensions 10.7 .. 91 N (before the fix: 11.6 mm and slack cables 3, 6).
  EXPECT_LT(r.excursion, 5e-3);
}

TEST(ControlCycleClosedLoop, RowcPc2AndTc1HoldAsBefore) {
  const CellModel& cell = test::cell("rowc");
  // Lowest tensions of the bug report (13 N, 37 N): the TC2 change leaves them untouched.
  const HoldResult pc2 = hold(cell, Architecture::kPC2, 1000, false);
  EXPECT_GE(pc2.tension_min.minCoeff(), cell.tension.min) << pc2.tension_min.transpose();
  const HoldResult tc1 = hold(cell, Architecture::kTC1, 1000, false);
  EXPECT_GE(tc1.tension_min.minCoeff(), 30.0) << tc1.tension_min.transpose();
}

// ROWC TC2 along x and back (0.5 m each way) at the machine limits (0.9 m/s, 0.5 m/s^2, 1 m/s^3),
// the plant stepping with the torques. Returns the lowest true tension of each cable [N].
struct MoveResult {
  CableVector tension_min = CableVector::Constant(1e300);  // [N]
  double inertia_torque_max = 0.0;                         // [N·m] max |tau_J|
  double tracking_max = 0.0;                               // [m] max |p - p_d|
};

MoveResult move_and_back(const CellModel& cell, bool inertia_feedforward) {
  ControlCycleOptions options;
  options.architecture = Architecture::kTC2;
  ControlCycle control(cell, options);
  Plant plant(cell);
  const double rate = cell.control.rate;  // [Hz]
  SCurveInput sc;
  sc.p1 = 0.5;
  sc.v_max = cell.motion.linear_speed;
  sc.a_max = cell.motion.linear_acceleration;
  sc.j_max = cell.motion.linear_jerk;
  SCurveProfile profile;
  EXPECT_EQ(plan_s_curve(sc, profile), SCurveResult::kOk);
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = plant.motor_angles();
  control.reset(in);
  PlantInput drive;
  drive.enable = true;
  PlantOutput measured;
  ControlOutput out;
  MoveResult r;
  const int settle = static_cast<int>(rate);  // 1 s at rest first
  const int move = static_cast<int>(std::ceil(profile.duration * rate));
  const int cycles = settle + 2 * move + static_cast<int>(rate);
  for (int k = 0; k < cycles; ++k) {
    SCurveState s{};
    double sign = 1.0;
    if (k >= settle && k < settle + move) {
      s = profile.sample(static_cast<double>(k - settle) / rate);
    } else if (k >= settle + move && k < settle + 2 * move) {
      s = profile.sample(static_cast<double>(k - settle - move) / rate);
      s.p = 0.5 - s.p;
      sign = -1.0;
    } else if (k >= settle + 2 * move) {
      s.p = 0.0;
    }
    in.cycle = static_cast<std::uint64_t>(k);
    in.setpoint_pose = cell.home;
    in.setpoint_pose.position.x() += s.p;
    in.setpoint_twist.setZero();
    in.setpoint_twist(0) = sign * s.v;
    in.setpoint_acceleration.setZero();
    in.setpoint_acceleration(0) = sign * s.a;
    in.q = k == 0 ? plant.motor_angles() : measured.q;
    in.qdot = k == 0 ? plant.motor_speeds() : measured.qdot;
    EXPECT_NE(control.update(in, out), ControlStatus::kTdaInfeasible) << k;
    drive.torque = out.tau;
    if (!inertia_feedforward) drive.torque -= out.tau_inertia;
    EXPECT_EQ(plant.step(drive, measured), StepResult::kOk);
    if (k >= settle) r.tension_min = r.tension_min.cwiseMin(measured.truth.tension);
    r.inertia_torque_max = std::max(r.inertia_torque_max, out.tau_inertia.cwiseAbs().maxCoeff());
    r.tracking_max = std::max(r.tracking_max, (measured.truth.pose.position - in.setpoint_pose.position).norm());
  }
  return r;
}

TEST(ControlCycleClosedLoop, RowcTc2KeepsEveryCableAboveTminAlongAFastMove) {
  const CellModel& cell = test::cell("rowc");
  const MoveResult with = move_and_back(cell, true);
  const MoveResult without = move_and_back(cell, false);
  std::printf("TC2 fast move: lowest true tension %.2f N with tau_J (max %.4f N·m), %.2f N without; tracking %.2f mm\n",
              with.tension_min.minCoeff(), with.inertia_torque_max, without.tension_min.minCoeff(), with.tracking_max * 1e3);
  // The winches' inertia at 0.5 m/s^2 of platform acceleration: I_q a / rho (a few 1e-2 N·m).
  EXPECT_GT(with.inertia_torque_max, 0.01);
  EXPECT_GE(with.tension_min.minCoeff(), cell.tension.min) << with.tension_min.transpose();
  // The same move without tau_J: the winches take part of the tension (up to I_q a / rho^2, ~4 N
  // at 0.5 m/s^2 of cable acceleration).
  EXPECT_LT(without.tension_min.minCoeff(), with.tension_min.minCoeff() - 1.0)
      << "with " << with.tension_min.transpose() << "\nwithout " << without.tension_min.transpose();
  EXPECT_LT(with.tracking_max, 5e-3);
}

// The whole ROWC cleaning raster (built-in rowc-cleaning: strokes at three tool depths, the jet on
// while cleaning) in closed loop with TC2-PD SOTDA, as cdpr-sim + cdpr-control in lockstep
// without DDS: the true tensions stay within [t_min, t_max]. Prints where the lowest tension was
// reached. Measured: 15.7 N (t = 131.4 s, the jet switched on at the start of a vertical stroke)
// to 145.3 N. With the jet's reaction as a 30 N step (water_jet.ramp_s 0) the same raster goes
// down to about 4 N there and above t_max (cdpr-safety's slack alarm stopped the cell).
struct RasterResult {
  CableVector lowest = CableVector::Constant(1e300);    // [N] true tensions
  CableVector highest = CableVector::Constant(-1e300);  // [N]
  double lowest_time = 0.0;                             // [s] program time of the lowest
  int lowest_line = 0;                                  // program line there
  double duration = 0.0;                                // [s] of the program
};

RasterResult clean_raster(const CellModel& cell) {
  RasterResult r;
  const LoadedProgram program = load_builtin_program("rowc-cleaning", cell);
  EXPECT_TRUE(program.ok());
  if (!program.ok()) return r;
  const Trajectory& trajectory = *program.trajectory;
  r.duration = trajectory.duration();
  ControlCycle control(cell, ControlCycleOptions{});
  Plant plant(cell);
  const double rate = cell.control.rate;  // [Hz]
  TrajectoryCursor cursor(trajectory);
  TrajectorySample sp;
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = plant.motor_angles();
  control.reset(in);
  PlantInput drive;
  drive.enable = true;
  PlantOutput measured;
  ControlOutput out;
  WaterJetRamp jet_ramp(cell.water_jet);  // the control's model of the plant's build-up
  const int settle = static_cast<int>(rate);
  const int cycles = settle + static_cast<int>(std::ceil(trajectory.duration() * rate)) + static_cast<int>(rate);
  for (int k = 0; k < cycles; ++k) {
    const double t = static_cast<double>(k - settle) / rate;  // [s] program time
    in.cycle = static_cast<std::uint64_t>(k);
    if (k >= settle) {
      (void)cursor.advance(t, sp);
      in.setpoint_pose = sp.pose;
      in.setpoint_twist = sp.twist;
      in.setpoint_acceleration = sp.acceleration;
      drive.io.water_jet = sp.io.jet;
      drive.io.tool_axis_target = sp.tool_axis;
    }
    in.external_wrench = jet_ramp.update(drive.io.water_jet, plant.period());
    in.q = k == 0 ? plant.motor_angles() : measured.q;
    in.qdot = k == 0 ? plant.motor_speeds() : measured.qdot;
    EXPECT_NE(control.update(in, out), ControlStatus::kTdaInfeasible) << "t = " << t << " s";
    drive.torque = out.tau;
    EXPECT_EQ(plant.step(drive, measured), StepResult::kOk) << "t = " << t << " s";
    if (k < settle) continue;
    if (measured.truth.tension.minCoeff() < r.lowest.minCoeff()) {
      r.lowest_time = t;
      r.lowest_line = sp.line;
    }
    r.lowest = r.lowest.cwiseMin(measured.truth.tension);
    r.highest = r.highest.cwiseMax(measured.truth.tension);
  }
  return r;
}

TEST(ControlCycleClosedLoop, RowcCleaningRasterKeepsEveryCableTaut) {
  const CellModel& cell = test::cell("rowc");
  ASSERT_GT(cell.water_jet.ramp, 0.0);
  const RasterResult ramp = clean_raster(cell);
  CellModel step_cell = cell;
  step_cell.water_jet.ramp = 0.0;  // the jet's reaction as a step
  const RasterResult step = clean_raster(step_cell);
  for (const auto& [name, r] : {std::pair{"ramp", &ramp}, std::pair{"step", &step}}) {
    std::printf("rowc-cleaning (%.1f s), jet %s: lowest true tension %.2f N at t = %.2f s (line %d), highest %.1f N\n",
                r->duration, name, r->lowest.minCoeff(), r->lowest_time, r->lowest_line, r->highest.maxCoeff());
  }
  EXPECT_GE(ramp.lowest.minCoeff(), cell.tension.min) << ramp.lowest.transpose();
  EXPECT_LE(ramp.highest.maxCoeff(), cell.tension.max) << ramp.highest.transpose();
  // The step is what took the cables out of their bounds.
  EXPECT_LT(step.lowest.minCoeff(), ramp.lowest.minCoeff() - 5.0) << step.lowest.transpose();
}

}  // namespace
}  // namespace cdpr
