// ControlCycle in closed loop with the plant (cdpr/plant/plant.hpp), without processes: the same
// chain as cdpr-control + cdpr-sim in lockstep (the cycle answers the encoders of cycle k, the plant
// steps one period with that torque). ROWC holding its home pose:
//  - TC2-PD with SOTDA nu = 0.9 (the cell's architecture) keeps every cable taut. Before the fix the
//    start step of the distribution (calibration tensions -> SOTDA: -63 N on cables 2, 3, 6, 7) ran
//    through the undamped internal-tension modes and cables 2, 3, 6, 7 fell to 0 N after 100 ms,
//    and the PD error of 21 deg that the TDA's internal tensions leave on those motors became a
//    platform wrench (the platform rose 0.4-0.6 mm);
//  - PC2-PD and TC1-PD (the references of the bug report: lowest tensions 13 N and 37 N) too;
//  - TC2 with the water jet's 30 N reaction on from the start.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cdpr/control/control_cycle.hpp"
#include "cdpr/plant/plant.hpp"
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
  if (jet) in.external_wrench = cell.water_jet.reaction;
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

}  // namespace
}  // namespace cdpr
