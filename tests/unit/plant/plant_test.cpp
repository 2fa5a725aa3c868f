// The plant simulator (plant.hpp): equilibria, drives, brakes, STO, friction, cables, sensors,
// faults, plates, peripherals, integrator stability and order, determinism, allocation freedom.
#include "cdpr/plant/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "cdpr/model/cartesian_stiffness.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "plant_test_cells.hpp"

namespace cdpr {
namespace {

using plant_test::plant_cell;

// A plant at rest at `pose` in equilibrium for platform + `payload`, tensions closest to the
// calibration tensions, brakes engaged.
struct Rig {
  std::unique_ptr<Plant> plant;
  EquilibriumState eq;
  PlantInput hold;  // drives enabled with the holding torques, brakes released
};

Rig make_rig(const CellModel& cell, const Pose& pose, const MassProperties& payload = {},
             const PlantOptions& options = {}) {
  Rig rig;
  rig.plant = std::make_unique<Plant>(cell, options);
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, rig.plant->physics_model(), pose, g), GeometryStatus::kOk);
  CableVector t;
  EXPECT_EQ(minimum_norm_tensions(g, pose, combine(cell.platform, payload),
                                  cell.calibration_tensions, t),
            EquilibriumStatus::kOk);
  EXPECT_EQ(rig.plant->equilibrium(pose, payload, t, rig.eq), EquilibriumStatus::kOk);
  rig.plant->reset(initial_state(rig.eq, payload, true));
  rig.hold.enable = true;
  rig.hold.torque = rig.eq.holding_torque;
  return rig;
}

Pose at(double x, double y, double z) {
  Pose p;
  p.position = Vec3(x, y, z);
  return p;
}

Pose centre(const CellModel& cell) { return at(0.5 * (cell.workspace.min + cell.workspace.max).x(),
                                               0.5 * (cell.workspace.min + cell.workspace.max).y(),
                                               0.5 * (cell.workspace.min + cell.workspace.max).z()); }

PlantInput braked() {
  PlantInput in;  // enable = false: no torque, brakes engaged
  return in;
}

// Runs `cycles` periods with `input`; returns the last output.
PlantOutput run(Plant& plant, const PlantInput& input, int cycles) {
  PlantOutput out;
  for (int k = 0; k < cycles; ++k) {
    EXPECT_EQ(plant.step(input, out), StepResult::kOk);
  }
  return out;
}

CellModel lossless(CellModel cell) {
  for (auto& c : cell.cables) {
    c.damping = 0.0;
  }
  for (auto& d : cell.drives) {
    d.coulomb_friction = 0.0;
    d.viscous_friction = 0.0;
  }
  return cell;
}

double max_abs(const CableVector& v) { return v.cwiseAbs().maxCoeff(); }

class PlantCells : public ::testing::TestWithParam<const char*> {};

// ---------------------------------------------------------------------------------------------
// Equilibrium

TEST_P(PlantCells, StaysPutWithinMicrometresAtAnEquilibriumHeldByBrakes) {
  const CellModel& cell = plant_cell(GetParam());
  Rig rig = make_rig(cell, centre(cell));
  const Pose start = rig.plant->pose();
  double drift = 0.0;
  PlantOutput out;
  for (int k = 0; k < 5 * 500; ++k) {  // 5 s
    ASSERT_EQ(rig.plant->step(braked(), out), StepResult::kOk);
    drift = std::max(drift, pose_difference(out.truth.pose, start).norm());
  }
  std::printf("[plant] %s: max pose drift over 5 s held by brakes: %.3g (m, rad)\n", cell.name.c_str(),
              drift);
  EXPECT_LT(drift, 1e-6);
  EXPECT_LT(max_abs(out.truth.tension - rig.eq.tension), 1e-3);
  for (bool b : out.brake_engaged) {
    EXPECT_TRUE(b);
  }
}

TEST_P(PlantCells, StaysPutWithDrivesHoldingTheEquilibriumTorques) {
  const CellModel& cell = plant_cell(GetParam());
  Rig rig = make_rig(cell, centre(cell));
  const Pose start = rig.plant->pose();
  const PlantOutput out = run(*rig.plant, rig.hold, 2 * 500);
  EXPECT_LT(pose_difference(out.truth.pose, start).norm(), 1e-6);
  for (bool b : out.brake_engaged) {
    EXPECT_FALSE(b);  // released: the drives hold it (static friction keeps the motors at rest)
  }
  EXPECT_LT(max_abs(out.qdot), 1e-9);
}

TEST(Plant, ResetAtHomeIsAnEquilibriumNearTheCalibrationTensions) {
  const CellModel& cell = plant_cell("romp");
  Plant plant(cell);
  ASSERT_EQ(plant.reset_at_home(), EquilibriumStatus::kOk);
  // The measured calibration tensions do not balance the model exactly; the reset uses the
  // balanced distribution closest to them.
  std::printf("[plant] romp: home equilibrium tensions differ from the calibration tensions by up "
              "to %.0f N\n", max_abs(plant.tensions() - cell.calibration_tensions));
  EXPECT_GT(plant.tensions().minCoeff(), cell.tension.min);
  const PlantOutput out = run(plant, braked(), 500);
  EXPECT_LT(pose_difference(out.truth.pose, cell.home).norm(), 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Cables

TEST_P(PlantCells, DetectsSlackWhenTheUnstrainedLengthExceedsTheGeometricLength) {
  const CellModel& cell = plant_cell(GetParam());
  Rig rig = make_rig(cell, centre(cell));
  PlantInitialState init = initial_state(rig.eq);
  const double rho = cell.drives[2].length_per_radian();
  init.motor_angles(2) -= 0.05 / rho;  // pay out 50 mm: far more than the elastic elongation
  rig.plant->reset(init);
  PlantOutput out;
  ASSERT_EQ(rig.plant->step(braked(), out), StepResult::kOk);
  EXPECT_TRUE(out.truth.slack[2]);
  EXPECT_EQ(out.truth.tension(2), 0.0);
  EXPECT_GT(out.truth.unstrained_length(2), out.truth.length(2) + cell.cables[2].dead_length);
  for (int i = 0; i < kCableCount; ++i) {
    if (i != 2) {
      EXPECT_FALSE(out.truth.slack[static_cast<std::size_t>(i)]) << i;
    }
  }
}

TEST(Plant, ACableBreakZeroesItsTensionAndTheOthersRedistribute) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = braked();
  in.faults.cable_break[0] = true;
  PlantOutput out = run(*rig.plant, in, 250);
  EXPECT_EQ(out.truth.tension(0), 0.0);
  EXPECT_TRUE(out.truth.broken[0]);
  EXPECT_TRUE(out.truth.slack[0]);
  const CableVector change = out.truth.tension - rig.eq.tension;
  std::printf("[plant] romp: cable 1 broken, tension changes (N): %.0f %.0f %.0f %.0f %.0f %.0f %.0f\n",
              change(1), change(2), change(3), change(4), change(5), change(6), change(7));
  EXPECT_GT(change.tail<7>().cwiseAbs().maxCoeff(), 50.0);
  // The fault is latched: clearing the request does not repair the cable.
  in.faults.cable_break[0] = false;
  out = run(*rig.plant, in, 10);
  EXPECT_TRUE(out.truth.broken[0]);
  EXPECT_EQ(out.truth.tension(0), 0.0);
  rig.plant->reset(initial_state(rig.eq));
  out = run(*rig.plant, braked(), 1);
  EXPECT_FALSE(out.truth.broken[0]);
  EXPECT_GT(out.truth.tension(0), 100.0);
}

TEST(Plant, HundredKilogramsOfPayloadSinkRompByAboutTenMillimetres) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  MassProperties payload;
  payload.mass = 100.0;  // [kg] at P
  const double z0 = rig.plant->pose().position.z();
  rig.plant->reset(initial_state(rig.eq, payload, true));  // same motor angles, brakes locked
  PlantOutput out;
  double z_sum = 0.0;
  int n = 0;
  for (int k = 0; k < 8 * 500; ++k) {
    ASSERT_EQ(rig.plant->step(braked(), out), StepResult::kOk);
    if (k >= 6 * 500) {
      z_sum += out.truth.pose.position.z();
      ++n;
    }
  }
  const double sink = z0 - z_sum / n;  // [m]
  // Cross-check with the small-displacement stiffness K = K_p + K_a at the MP equilibrium.
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, rig.plant->physics_model(), rig.eq.pose, g),
            GeometryStatus::kOk);
  CartesianStiffness k;
  compute_cartesian_stiffness(cell, g, rig.eq.tension, k);
  Wrench dw = Wrench::Zero();
  dw(2) = -100.0 * 9.81;
  const Vec6 dx = k.K.fullPivLu().solve(dw);  // delta X = K^-1 delta w (docs/design/model.md "Cartesian stiffness")
  std::printf("[plant] romp: +100 kg at the workspace centre sinks the platform by %.2f mm "
              "(linear stiffness prediction %.2f mm; seed: about 10 mm per 100 kg)\n",
              1e3 * sink, -1e3 * dx(2));
  EXPECT_GT(sink, 0.005);
  EXPECT_LT(sink, 0.020);
  EXPECT_NEAR(sink, -dx(2), 0.15 * sink);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 466.0);
  EXPECT_DOUBLE_EQ(out.truth.payload_mass, 100.0);
}

// ---------------------------------------------------------------------------------------------
// Drives

TEST(Plant, BrakesHoldTheMotorAnglesAgainstTorque) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.brake = true;
  in.torque(0) += 10.0;
  const CableVector q0 = rig.plant->motor_angles();
  const PlantOutput out = run(*rig.plant, in, 500);
  EXPECT_EQ(rig.plant->motor_angles(), q0);
  EXPECT_EQ(out.qdot, CableVector::Zero());
  EXPECT_TRUE(out.brake_engaged[0]);
  // Released at once when enabled without a brake request: motor 1 then winds in.
  in.brake = false;
  const PlantOutput released = run(*rig.plant, in, 50);
  EXPECT_FALSE(released.brake_engaged[0]);
  EXPECT_GT(rig.plant->motor_angles()(0), q0(0) + 0.1);
}

TEST(Plant, StoRemovesTorqueAtOnceAndEngagesTheBrakesAfterTheDelay) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  run(*rig.plant, rig.hold, 10);
  PlantInput in = rig.hold;
  in.sto = true;
  const int delay_cycles = static_cast<int>(std::lround(cell.stop.brake_delay / rig.plant->period()));
  PlantOutput out;
  for (int k = 1; k <= delay_cycles + 2; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    EXPECT_TRUE(out.sto);
    EXPECT_EQ(out.truth.motor_torque, CableVector::Zero());
    EXPECT_LT(max_abs(out.measured_torque), 6.0 * cell.simulation.torque_noise_sigma + 1e-12);
    if (k < delay_cycles) {
      EXPECT_FALSE(out.brake_engaged[0]) << "cycle " << k;
    }
    if (k > delay_cycles) {
      EXPECT_TRUE(out.brake_engaged[0]) << "cycle " << k;
    }
  }
  // Without torque the motors slipped during the delay; once braked, q stays fixed.
  const CableVector q = rig.plant->motor_angles();
  run(*rig.plant, in, 100);
  EXPECT_EQ(rig.plant->motor_angles(), q);
}

// ROWC under a 60 N side push held by the drives (torques of the pushed equilibrium), then an
// STO: torque off at once lets the free motors pay out cable during the brake delay (cables go
// slack, the braked platform is thrown); with torque_until_braked each drive keeps its last
// torque until its brake holds, the cables stay taut and the platform stays within millimetres.
struct PushedStop {
  double min_tension = 1e300;  // [N] during the stop and 1 s after
  double travel = 0.0;         // [m] from the pose at the STO
  double end_speed = 0.0;      // [m/s] 1 s after the STO
  bool torque_during_delay = false;
};

PushedStop pushed_stop(bool torque_until_braked) {
  CellModel cell = plant_cell("rowc");
  cell.stop.torque_until_braked = torque_until_braked;
  const Pose pose = centre(cell);
  const MassProperties none{};
  auto plant = std::make_unique<Plant>(cell);
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, plant->physics_model(), pose, g), GeometryStatus::kOk);
  const Wrench push = (Wrench() << 0.0, -60.0, 0.0, 0.0, 0.0, 0.0).finished();  // [N] F_b at P
  // Tensions that balance weight and push: the pushed equilibrium, held by the drives.
  CableVector t;
  EXPECT_EQ(minimum_norm_tensions(g, pose, combine(cell.platform, none), cell.calibration_tensions, t, push),
            EquilibriumStatus::kOk);
  EquilibriumState eq;
  EquilibriumOptions balance;
  balance.external = push;
  EXPECT_EQ(plant->equilibrium(pose, none, t, eq, balance), EquilibriumStatus::kOk);
  plant->reset(initial_state(eq, none, false));
  PlantInput in;
  in.enable = true;
  in.torque = eq.holding_torque;
  in.faults.push.active = true;
  in.faults.push.direction = Vec3(0.0, -1.0, 0.0);
  in.faults.push.ramp_rate = 1e6;  // [N/s] at its plateau within the first substep
  in.faults.push.max_force = 60.0;
  PlantOutput out;
  for (int k = 0; k < 100; ++k) EXPECT_EQ(plant->step(in, out), StepResult::kOk);
  const Vec3 p0 = out.truth.pose.position;
  in.sto = true;
  in.enable = false;
  in.torque.setZero();
  PushedStop r;
  const int delay_cycles = static_cast<int>(std::ceil(cell.stop.brake_delay / plant->period()));
  for (int k = 1; k <= 500; ++k) {
    EXPECT_EQ(plant->step(in, out), StepResult::kOk);
    r.min_tension = std::min(r.min_tension, out.truth.tension.minCoeff());
    r.travel = std::max(r.travel, (out.truth.pose.position - p0).norm());
    if (k == delay_cycles - 1) r.torque_during_delay = out.truth.motor_torque.cwiseAbs().minCoeff() > 0.0;
    if (k > delay_cycles + 1) {
      EXPECT_EQ(out.truth.motor_torque, CableVector::Zero()) << "cycle " << k;
    }
  }
  r.end_speed = out.truth.twist.head<3>().norm();
  return r;
}

TEST(Plant, TorqueUntilBrakedKeepsTheCablesTautThroughTheBrakeDelay) {
  const PushedStop off = pushed_stop(false);
  const PushedStop kept = pushed_stop(true);
  std::printf("[plant] rowc, 60 N side push, STO: torque off at once: min tension %.1f N, travel %.1f mm; "
              "torque until braked: min tension %.1f N, travel %.2f mm\n",
              off.min_tension, 1e3 * off.travel, kept.min_tension, 1e3 * kept.travel);
  EXPECT_FALSE(off.torque_during_delay);
  EXPECT_TRUE(kept.torque_during_delay);
  EXPECT_GT(kept.min_tension, 5.0) << "[N] a cable went slack while its brake closed";
  EXPECT_LT(kept.travel, 0.005) << "[m]";
  EXPECT_LT(kept.end_speed, 1e-3) << "[m/s]";
  EXPECT_LT(off.min_tension, 1.0) << "[N] torque off at once: the free motors let a cable go slack";
  EXPECT_GT(off.travel, 5.0 * kept.travel);
}

TEST(Plant, TorqueCommandsAreClampedToTheLimits) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.torque(1) = 100.0;
  in.torque(2) = -100.0;
  const PlantOutput out = run(*rig.plant, in, 1);
  EXPECT_DOUBLE_EQ(out.truth.motor_torque(1), cell.drives[1].torque_limit);
  EXPECT_DOUBLE_EQ(out.truth.motor_torque(2), -cell.drives[2].torque_limit);
  EXPECT_TRUE(out.torque_saturated[1]);
  EXPECT_TRUE(out.torque_saturated[2]);
  EXPECT_FALSE(out.torque_saturated[0]);
  EXPECT_DOUBLE_EQ(out.truth.motor_torque(0), rig.eq.holding_torque(0));
}

TEST(Plant, AMotorFaultRemovesItsTorqueAndIsReported) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.faults.motor_fault[4] = true;
  const PlantOutput out = run(*rig.plant, in, 20);
  EXPECT_EQ(out.truth.motor_torque(4), 0.0);
  EXPECT_TRUE(out.drive_fault[4]);
  EXPECT_FALSE(out.drive_fault[3]);
  EXPECT_LT(rig.plant->motor_speeds()(4), -1e-3);  // cable 5 unwinds under its tension
}

TEST(Plant, CoulombFrictionKeepsAMotorAtRestBelowItsThresholdAndBreaksAwayAbove) {
  const CellModel& cell = plant_cell("romp");
  for (const double fraction : {0.8, 1.5}) {
    Rig rig = make_rig(cell, centre(cell));
    PlantInput in = rig.hold;
    in.torque(0) += fraction * cell.drives[0].coulomb_friction;
    const double q0 = rig.plant->motor_angles()(0);
    PlantOutput out;
    int speed_sign_changes = 0;
    double previous = 0.0;
    for (int k = 0; k < 500; ++k) {
      ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
      if (out.qdot(0) * previous < 0.0) {
        ++speed_sign_changes;
      }
      if (out.qdot(0) != 0.0) {
        previous = out.qdot(0);
      }
    }
    const double moved = rig.plant->motor_angles()(0) - q0;
    if (fraction < 1.0) {
      EXPECT_EQ(moved, 0.0);
      EXPECT_EQ(out.qdot(0), 0.0);
    } else {
      EXPECT_GT(moved, 1e-3);  // breaks away and winds in
    }
    EXPECT_EQ(speed_sign_changes, 0) << "chattering at fraction " << fraction;
  }
}

TEST(Plant, EncodersAreQuantisedToTheResolution) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.torque(0) += 2.0;
  const PlantOutput out = run(*rig.plant, in, 100);
  const double res = cell.simulation.encoder_resolution;
  ASSERT_GT(res, 0.0);
  for (int i = 0; i < kCableCount; ++i) {
    const double counts = out.q(i) / res;
    EXPECT_NEAR(counts, std::round(counts), 1e-6);
    EXPECT_LE(std::abs(out.q(i) - out.truth.motor_angle(i)), 0.5 * res + 1e-15);
  }
  EXPECT_NE(out.q(0), out.truth.motor_angle(0));
}

TEST(Plant, AnImmediateStopFromMotionShowsTravelAndATensionPeak) {
  // Seed §5.3 (docs/design/reference-results.md "Emergency stop"): STO + brakes while moving at 0.4 m/s along -y. The real cell
  // showed about 7 mm of travel and tension peaks of +66 %; here the brakes engage after the
  // cell's brake delay and hold rigidly, so the figures differ, but both effects must appear.
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, at(0.0, 0.0, 1.0));
  PlantInitialState moving = initial_state(rig.eq, {}, false);
  moving.twist << 0.0, -0.4, 0.0, 0.0, 0.0, 0.0;
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, rig.plant->physics_model(), rig.eq.pose, g),
            GeometryStatus::kOk);
  for (int i = 0; i < kCableCount; ++i) {  // qdot = (N / r_w) W^T v: cables follow the platform
    moving.motor_speeds(i) = g.W.col(i).dot(moving.twist) /
                             cell.drives[static_cast<std::size_t>(i)].length_per_radian();
  }
  rig.plant->reset(moving);
  PlantInput in = rig.hold;
  in.sto = true;
  const double y0 = rig.plant->pose().position.y();
  double travel = 0.0;
  double peak = 0.0;
  double stop_time = -1.0;
  PlantOutput out;
  for (int k = 0; k < 250; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    travel = std::max(travel, y0 - out.truth.pose.position.y());
    peak = std::max(peak, (out.truth.tension.array() / rig.eq.tension.array()).maxCoeff());
    if (stop_time < 0.0 && out.truth.twist(1) >= 0.0) {
      stop_time = out.time;
    }
  }
  std::printf("[plant] romp: STO + brakes (delay %.0f ms) at 0.4 m/s: %.1f mm of travel, stopped "
              "after %.3f s, tension peak %+.0f %%\n",
              1e3 * cell.stop.brake_delay, 1e3 * travel, stop_time, 100.0 * (peak - 1.0));
  EXPECT_GT(travel, 0.005);
  EXPECT_LT(travel, 0.060);
  EXPECT_GT(stop_time, 0.0);
  EXPECT_GT(peak, 1.3);
}

// ---------------------------------------------------------------------------------------------
// Sensors

TEST(Plant, SensorAndTorqueNoiseHaveTheConfiguredSigma) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.faults.sensor_noise_sigma(5) = 50.0;  // noisy sensor 6
  double sum = 0.0, sum2 = 0.0, sum_noisy2 = 0.0, tq = 0.0, tq2 = 0.0;
  int n = 0, n_noisy = 0;
  PlantOutput out;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    ASSERT_TRUE(out.sensor_tension.has_value());
    for (int i = 0; i < kCableCount; ++i) {
      const double e = (*out.sensor_tension)(i) - out.truth.tension(i);
      const double et = out.measured_torque(i) - out.truth.motor_torque(i);
      tq += et;
      tq2 += et * et;
      if (i == 5) {
        sum_noisy2 += e * e;
        ++n_noisy;
      } else {
        sum += e;
        sum2 += e * e;
        ++n;
      }
    }
  }
  const double sigma = std::sqrt(sum2 / n);
  const double sigma_noisy = std::sqrt(sum_noisy2 / n_noisy);
  const double sigma_torque = std::sqrt(tq2 / (8 * 3000));
  std::printf("[plant] romp: sensor sigma %.3f N (cell %.1f), noisy sensor %.2f N (50), torque "
              "%.4f N·m (cell %.3f)\n",
              sigma, cell.force_sensors.noise_sigma, sigma_noisy, sigma_torque,
              cell.simulation.torque_noise_sigma);
  EXPECT_NEAR(sigma, cell.force_sensors.noise_sigma, 0.03 * cell.force_sensors.noise_sigma);
  EXPECT_NEAR(sum / n, 0.0, 0.15);
  EXPECT_NEAR(sigma_noisy, 50.0, 2.5);
  EXPECT_NEAR(sigma_torque, cell.simulation.torque_noise_sigma,
              0.03 * cell.simulation.torque_noise_sigma);
  EXPECT_NEAR(tq / (8 * 3000), 0.0, 0.001);
}

TEST(Plant, AStuckSensorKeepsItsLastReading) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  PlantOutput out = run(*rig.plant, in, 10);
  const double last = (*out.sensor_tension)(2);
  in.faults.stuck_sensor[2] = true;
  in.torque(2) += 3.0;  // the true tension of cable 3 changes
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    EXPECT_EQ((*out.sensor_tension)(2), last);
  }
  EXPECT_GT(std::abs(out.truth.tension(2) - last), 50.0);
  in.faults.stuck_sensor[2] = false;
  out = run(*rig.plant, in, 1);
  EXPECT_NEAR((*out.sensor_tension)(2), out.truth.tension(2), 6.0 * cell.force_sensors.noise_sigma);
}

TEST(Plant, RowcHasNoForceSensors) {
  const CellModel& cell = plant_cell("rowc");
  Rig rig = make_rig(cell, centre(cell));
  const PlantOutput out = run(*rig.plant, braked(), 1);
  EXPECT_FALSE(out.sensor_tension.has_value());
}

// ---------------------------------------------------------------------------------------------
// Determinism

TEST_P(PlantCells, IsDeterministicForAFixedSeed) {
  const CellModel& cell = plant_cell(GetParam());
  Rig a = make_rig(cell, centre(cell));
  Rig b = make_rig(cell, centre(cell));
  PlantInput in = a.hold;
  in.torque(0) += 0.5 * cell.drives[0].torque_limit;
  PlantOutput oa, ob;
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(a.plant->step(in, oa), StepResult::kOk);
    ASSERT_EQ(b.plant->step(in, ob), StepResult::kOk);
  }
  EXPECT_EQ(oa.measured_torque, ob.measured_torque);
  EXPECT_EQ(oa.truth.pose.position, ob.truth.pose.position);
  EXPECT_EQ(oa.sensor_tension, ob.sensor_tension);
  // reset() reseeds: the same run again gives the same numbers.
  a.plant->reset(initial_state(a.eq));
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(a.plant->step(in, oa), StepResult::kOk);
  }
  EXPECT_EQ(oa.measured_torque, ob.measured_torque);
  EXPECT_EQ(oa.truth.pose.position, ob.truth.pose.position);
}

// ---------------------------------------------------------------------------------------------
// Plates and magnets (ROMP)

PlantInput magnets_on(PlantInput in, std::initializer_list<int> which) {
  for (int k : which) {
    in.io.magnets[static_cast<std::size_t>(k)] = true;
  }
  return in;
}

// ROMP with the magnet faces `gap` [m] above plate `plate`, centred over it.
Rig rig_over_plate(int plate, double gap, const MassProperties& payload = {}) {
  const CellModel& cell = plant_cell("romp");
  const Plate& p = cell.plates[static_cast<std::size_t>(plate)];
  const double face = -cell.magnets[0].position_platform.z();
  return make_rig(cell, at(p.position.x(), p.position.y(), p.position.z() + face + gap), payload);
}

// Vertical cable force [N] (F_b z of W t) of the true tensions at the true pose.
double cable_lift(const CellModel& cell, const Plant& plant, const PlantOutput& out) {
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, plant.physics_model(), out.truth.pose, g), GeometryStatus::kOk);
  return (g.W * out.truth.tension)(2);
}

// A plate picked on its stand stays on it until the platform lifts (the stand, not the cables,
// carries it: equilibrium of the braked platform), moves rigidly with the platform once lifted,
// and is released where it is.
TEST(Plant, PickingAndDroppingAPlateChangesThePayload) {
  const CellModel& cell = plant_cell("romp");
  const double g = -CellModel::gravity().z();  // [m/s^2]
  Rig rig = rig_over_plate(0, 0.002);
  PlantOutput out = run(*rig.plant, braked(), 1);
  EXPECT_EQ(out.truth.attached_plate, -1);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 366.0);

  PlantInput in = magnets_on(braked(), {0, 1, 2, 3, 4});
  out = run(*rig.plant, in, 1);
  EXPECT_EQ(out.truth.plate_event, PlateEvent::kPicked);
  EXPECT_EQ(out.truth.event_plate, 0);
  out = run(*rig.plant, in, 2 * 500);
  EXPECT_EQ(out.truth.attached_plate, 0);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 488.0);
  EXPECT_DOUBLE_EQ(out.truth.payload_mass, 122.0);
  // Braked on its stand: the platform stays (no 122 kg of sink) and the cables still carry the
  // empty platform only; the stand carries the plate.
  EXPECT_NEAR(out.truth.pose.position.z(), rig.eq.pose.position.z(), 5e-4);
  EXPECT_NEAR(cable_lift(cell, *rig.plant, out), 366.0 * g, 0.01 * 366.0 * g) << "[N]";
  const double z_pick = out.truth.pose.position.z();

  // Lifted (the holding torques of the empty platform, 40 % more): the cables take the plate's
  // weight, the platform rises off the stand (to where the commanded tensions balance) and the
  // plate comes with it.
  PlantInput lift = rig.hold;
  lift.io = in.io;
  lift.torque *= 1.4;
  out = run(*rig.plant, lift, 750);  // 1.5 s
  const double z_lifted = out.truth.pose.position.z();
  EXPECT_GT(z_lifted, z_pick + 0.001) << "[m] the platform lifts the plate off its stand";
  EXPECT_NEAR(cable_lift(cell, *rig.plant, out), 488.0 * g, 0.03 * 488.0 * g) << "[N] the cables carry the plate";
  const PlateState& carried = rig.plant->plates()[0];
  EXPECT_TRUE(carried.carried);
  EXPECT_NEAR(carried.pose.position.z() - cell.plates[0].position.z(), z_lifted - z_pick, 2e-4);

  lift.io.magnets = {};
  out = run(*rig.plant, lift, 1);
  EXPECT_EQ(out.truth.plate_event, PlateEvent::kReleased);
  EXPECT_EQ(out.truth.attached_plate, -1);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 366.0);
  EXPECT_EQ(out.truth.last_placed_plate, 0);
  EXPECT_NEAR(out.truth.last_place_pose.position.z(), carried.pose.position.z(), 1e-9);
  EXPECT_FALSE(rig.plant->plates()[0].carried);
}

TEST(Plant, APlateHeavierThanTheMagnetCapacityIsNotLifted) {
  Rig rig = rig_over_plate(1, 0.002);  // M2, 249 kg; one magnet holds 147 kg
  PlantOutput out = run(*rig.plant, magnets_on(braked(), {0}), 10);
  EXPECT_EQ(out.truth.plate_event, PlateEvent::kTooHeavy);
  EXPECT_EQ(out.truth.event_plate, 1);
  EXPECT_EQ(out.truth.attached_plate, -1);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 366.0);
  // Two magnets (294 kg) lift it; the centre of mass of MP + M2 is off the axis (docs/design/cells.md "ROMP").
  out = run(*rig.plant, magnets_on(braked(), {0, 1}), 1);
  EXPECT_EQ(out.truth.attached_plate, 1);
  EXPECT_DOUBLE_EQ(out.truth.body.mass, 615.0);
  EXPECT_NEAR(out.truth.body.center_of_mass.x(), 0.09, 1e-3);
  EXPECT_NEAR(out.truth.body.center_of_mass.y(), 0.01, 1e-3);
}

TEST(Plant, APlateIsOnlyPickedWithinTheContactTolerance) {
  Rig rig = rig_over_plate(0, 0.02);  // 20 mm above: out of reach
  PlantOutput out = run(*rig.plant, magnets_on(braked(), {0, 1, 2, 3, 4}), 10);
  EXPECT_EQ(out.truth.attached_plate, -1);
  EXPECT_EQ(out.truth.plate_event, PlateEvent::kNone);
}

TEST(Plant, ThePlateDropFaultReleasesTheCarriedPlate) {
  Rig rig = rig_over_plate(0, 0.001);
  PlantInput in = magnets_on(braked(), {0, 1, 2, 3, 4});
  PlantOutput out = run(*rig.plant, in, 10);
  ASSERT_EQ(out.truth.attached_plate, 0);
  in.faults.plate_drop = true;
  out = run(*rig.plant, in, 1);
  EXPECT_EQ(out.truth.plate_event, PlateEvent::kDropped);
  EXPECT_EQ(out.truth.attached_plate, -1);
  EXPECT_DOUBLE_EQ(out.truth.payload_mass, 0.0);
  out = run(*rig.plant, in, 10);  // no pick while the fault lasts
  EXPECT_EQ(out.truth.attached_plate, -1);
}

TEST(Plant, ThePlatformRestsOnAPlateInsteadOfPassingThroughIt) {
  const CellModel& cell = plant_cell("romp");
  Rig rig = rig_over_plate(0, 0.001);
  PlantInput in = rig.hold;
  in.torque = 0.3 * rig.eq.holding_torque;  // the drives let the platform down
  const double top = cell.plates[0].position.z();
  const double face = cell.magnets[0].position_platform.z();
  double lowest = 1e9;
  PlantOutput out;
  for (int k = 0; k < 2 * 500; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    lowest = std::min(lowest, out.truth.pose.position.z() + face - top);
  }
  std::printf("[plant] romp: lowest magnet face relative to the plate top: %.3f mm\n", 1e3 * lowest);
  EXPECT_TRUE(out.truth.plate_contact);
  EXPECT_GT(lowest, -0.5e-3);
  EXPECT_LT(out.truth.pose.position.z() + face - top, 0.1e-3);
  EXPECT_GT(out.truth.external(2), 0.2 * 366.0 * 9.81);  // the plate carries part of the weight
  // Resting on the plate, the magnets pick it.
  out = run(*rig.plant, magnets_on(in, {0, 1, 2, 3, 4}), 1);
  EXPECT_EQ(out.truth.attached_plate, 0);
}

// The guided manual calibration at the home stops (docs/design/calibration.md "Manual calibration"): from the hanging home
// equilibrium the drives let the platform down onto the stops (torque to zero), then wind the
// cables in with 1 N·m. The stops carry what the cables do not; each motor ends stuck by its
// static friction after winding in, (tau - F_c) / (r_w / N) <= t < tau / (r_w / N): below the
// 667 N of a frictionless drive (the seed measured 438-538 N), without lifting the platform.
TEST(Plant, TheHomeStopsCarryThePlatformWhileACalibrationTorqueWindsTheCablesIn) {
  const CellModel& cell = plant_cell("romp");
  PlantOptions options;
  options.home_stops = true;
  Plant plant(cell, options);
  ASSERT_EQ(plant.reset_at_home(), EquilibriumStatus::kOk);
  const CableVector hold = torques_from_tensions(cell, plant.tensions());
  const double rate = cell.control.rate;
  PlantInput in;
  in.enable = true;
  PlantOutput out;
  double deepest = 0.0;
  double off_centre = 0.0;
  CableVector lowest = CableVector::Constant(1e9);
  const auto phase = [&](double seconds, const CableVector& from, const CableVector& to) {
    const int n = static_cast<int>(seconds * rate);
    for (int k = 0; k < n; ++k) {
      in.torque = from + (to - from) * std::min(1.0, (k + 1.0) / (0.8 * n));
      ASSERT_EQ(plant.step(in, out), StepResult::kOk);
      deepest = std::max(deepest, cell.home.position.z() - out.truth.pose.position.z());
      off_centre = std::max(off_centre, pose_difference(out.truth.pose, cell.home).head<2>().norm());
      lowest = lowest.cwiseMin(out.truth.tension);
    }
  };
  phase(3.0, hold, CableVector::Zero());  // release: the platform settles on the stops
  EXPECT_TRUE(out.truth.home_stop_contact);
  const CableVector released = out.truth.tension;
  phase(4.0, CableVector::Zero(), CableVector::Constant(1.0));  // wind in with 1 N·m
  const CableVector rho = length_per_radian(cell);
  std::printf("[plant] romp home stops: deepest %.3f mm, off centre %.3f mm, released %.0f..%.0f N, "
              "wound in %.0f..%.0f N, stops carry %.0f N\n",
              1e3 * deepest, 1e3 * off_centre, released.minCoeff(), released.maxCoeff(),
              out.truth.tension.minCoeff(), out.truth.tension.maxCoeff(), out.truth.external(2));
  EXPECT_TRUE(out.truth.home_stop_contact);
  EXPECT_LT(deepest, 1e-3);
  EXPECT_LT(off_centre, 1e-3);
  EXPECT_LT(max_abs(out.qdot), 1e-3);
  for (int i = 0; i < kCableCount; ++i) {
    const double fc = cell.drives[static_cast<std::size_t>(i)].coulomb_friction;
    // Released: the motors stop paying out once friction holds the cable (t rho <= F_c).
    EXPECT_LT(released(i), 1.05 * fc / rho(i)) << "cable " << i + 1;
    EXPECT_GT(lowest(i), cell.tension.slack_alarm) << "cable " << i + 1;
    EXPECT_GT(out.truth.tension(i), 0.99 * (1.0 - fc) / rho(i)) << "cable " << i + 1;
    EXPECT_LT(out.truth.tension(i), 1.0 / rho(i)) << "cable " << i + 1;
  }
  // Static equilibrium: cables + stops + gravity.
  const MassProperties& body = out.truth.body;
  const Vec3 weight = body.mass * CellModel::gravity();
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, plant.physics_model(), out.truth.pose, g), GeometryStatus::kOk);
  const Wrench cable = g.W * out.truth.tension;
  EXPECT_LT((cable.head<3>() + out.truth.external.head<3>() + weight).norm(), 2.0);
  EXPECT_GT(out.truth.external(2), 0.02 * body.mass * 9.81);  // the stops carry part of the weight

  // Without the stops the released platform sinks: friction alone cannot hold it.
  Plant free_plant(cell);
  ASSERT_EQ(free_plant.reset_at_home(), EquilibriumStatus::kOk);
  for (int k = 0; k < static_cast<int>(3.0 * rate); ++k) {
    in.torque = hold * std::max(0.0, 1.0 - (k + 1.0) / (0.8 * 3.0 * rate));
    ASSERT_EQ(free_plant.step(in, out), StepResult::kOk);
  }
  EXPECT_GT(cell.home.position.z() - out.truth.pose.position.z(), 0.01);
}

// ---------------------------------------------------------------------------------------------
// Peripherals and external wrenches (ROWC)

TEST(Plant, TheWaterJetPushesTheRowcPlatformAlongItsReaction) {
  const CellModel& cell = plant_cell("rowc");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = braked();
  in.io.water_jet = true;
  double y_sum = 0.0;
  int n = 0;
  PlantOutput out;
  for (int k = 0; k < 3 * 500; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    if (k >= 2 * 500) {
      y_sum += out.truth.pose.position.y();
      ++n;
    }
  }
  EXPECT_TRUE(out.truth.water_jet);
  EXPECT_EQ(out.truth.external, cell.water_jet.reaction);
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, rig.plant->physics_model(), rig.eq.pose, g),
            GeometryStatus::kOk);
  CartesianStiffness k;
  compute_cartesian_stiffness(cell, g, rig.eq.tension, k);
  const Vec6 dx = k.K.fullPivLu().solve(cell.water_jet.reaction);
  const double dy = y_sum / n - rig.eq.pose.position.y();
  std::printf("[plant] rowc: jet displacement %.3f mm (stiffness prediction %.3f mm)\n", 1e3 * dy,
              1e3 * dx(1));
  EXPECT_GT(dy, 0.0);
  EXPECT_NEAR(dy, dx(1), 0.1 * std::abs(dx(1)));
}

// The jet's reaction builds up over water_jet.ramp_s (ROWC 0.5 s), decays over the same time when
// switched off, and is cut at once by a safe torque off.
TEST(Plant, TheWaterJetRampsUpAndDownAndAStoCutsIt) {
  const CellModel& cell = plant_cell("rowc");
  ASSERT_DOUBLE_EQ(cell.water_jet.ramp, 0.5);
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = braked();
  in.io.water_jet = true;
  PlantOutput out;
  const double full = cell.water_jet.reaction(1);  // [N] along y
  for (int k = 0; k < 125; ++k) ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);  // 0.25 s
  EXPECT_NEAR(out.truth.external(1), 0.5 * full, 1e-9);
  for (int k = 0; k < 200; ++k) ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
  EXPECT_NEAR(out.truth.external(1), full, 1e-9);
  in.io.water_jet = false;
  for (int k = 0; k < 50; ++k) ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);  // 0.1 s
  EXPECT_NEAR(out.truth.external(1), 0.8 * full, 1e-9);
  in.io.water_jet = true;
  for (int k = 0; k < 300; ++k) ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
  in.sto = true;  // still commanded on
  ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
  EXPECT_EQ(out.truth.external(1), 0.0);
  EXPECT_FALSE(out.truth.water_jet);
}

TEST(Plant, TheToolAxisMovesAtItsSpeedLimitWithinItsStroke) {
  const CellModel& cell = plant_cell("rowc");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = braked();
  in.io.tool_axis_target = 0.5;
  PlantOutput out = run(*rig.plant, in, 500);  // 1 s at 0.2 m/s
  EXPECT_NEAR(out.truth.tool_axis_position, cell.tool_axis.speed_limit * 1.0, 1e-9);
  EXPECT_TRUE(out.truth.tool_axis_moving);
  out = run(*rig.plant, in, 1000);
  EXPECT_NEAR(out.truth.tool_axis_position, 0.5, 1e-12);
  EXPECT_FALSE(out.truth.tool_axis_moving);
  in.io.tool_axis_target = 5.0;
  out = run(*rig.plant, in, 2000);
  EXPECT_DOUBLE_EQ(out.truth.tool_axis_position, cell.tool_axis.stroke);
}

TEST(Plant, AnInjectedPushRampsUpAndEndsAfterItsDuration) {
  const CellModel& cell = plant_cell("rowc");
  Rig rig = make_rig(cell, centre(cell));
  PlantInput in = braked();
  in.faults.push.active = true;
  in.faults.push.direction = Vec3(0.0, -2.0, 0.0);
  in.faults.push.ramp_rate = 20.0;  // [N/s]
  in.faults.push.duration = 1.0;    // [s]
  PlantOutput out = run(*rig.plant, in, 250);  // 0.5 s
  EXPECT_NEAR(out.truth.push(1), -10.0, 1e-9);
  EXPECT_NEAR(out.truth.push.norm(), 10.0, 1e-9);
  EXPECT_LT(out.truth.pose.position.y(), rig.eq.pose.position.y());
  out = run(*rig.plant, in, 300);
  EXPECT_EQ(out.truth.push, Wrench::Zero());
}

// ---------------------------------------------------------------------------------------------
// Integrator: stability (energy) and order (convergence)

// A perturbed start: equilibrium with an initial twist.
PlantInitialState kicked(const EquilibriumState& eq, const CellModel& cell, bool brakes) {
  PlantInitialState s = initial_state(eq, {}, brakes);
  const double scale = cell.platform.mass > 100.0 ? 1.0 : 2.0;
  s.twist << 0.02, -0.015, 0.01, 0.02, -0.01, 0.015;
  s.twist *= scale;
  if (!brakes) {
    for (int i = 0; i < kCableCount; ++i) {
      s.motor_speeds(i) = 0.5 * (i % 2 == 0 ? 1.0 : -1.0) / scale / scale;  // [rad/s]
    }
  }
  return s;
}

TEST_P(PlantCells, EnergyIsConservedWithoutDampingAndFrictionWithBrakesHolding) {
  const CellModel cell = lossless(plant_cell(GetParam()));
  Rig rig = make_rig(cell, centre(cell));
  rig.plant->reset(kicked(rig.eq, cell, true));
  const double e0 = rig.plant->energy().total();
  const double kinetic0 = rig.plant->energy().platform_kinetic;
  double worst = 0.0;
  PlantOutput out;
  for (int k = 0; k < 5 * 500; ++k) {  // 5 s at the cell's substep
    ASSERT_EQ(rig.plant->step(braked(), out), StepResult::kOk);
    worst = std::max(worst, std::abs(rig.plant->energy().total() - e0));
    for (bool s : out.truth.slack) {
      ASSERT_FALSE(s);
    }
  }
  std::printf("[plant] %s (brakes): 5 s lossless, initial kinetic energy %.4g J, max |E - E0| = "
              "%.3g J (relative %.2g)\n",
              cell.name.c_str(), kinetic0, worst, worst / kinetic0);
  EXPECT_LT(worst, 1e-7 * kinetic0);
}

// Free motors under constant torques (potential -tau . q). The cable model of docs/design/model.md "Elastic cables" (tension
// E S (g - s)/s at the platform, (r_w/N) t on the winch, s = s_home - (r_w/N)(q - q_home)) is
// conservative only to first order in the strain eps = (g - s)/s: exactly,
// dE/dt = sum_i (r_w/N) qdot_i t_i eps_i / 2. The test integrates that power (trapezoid, sampled at
// every substep) and checks the balance E - E0 = W_model.
TEST_P(PlantCells, EnergyBalanceHoldsWithFreeMotorsWithoutDampingAndFriction) {
  CellModel cell = lossless(plant_cell(GetParam()));
  const int substeps = cell.simulation.substeps;
  cell.control.rate *= substeps;  // the same physics step, one output per substep
  cell.simulation.substeps = 1;
  Rig rig = make_rig(cell, centre(cell));
  rig.plant->reset(kicked(rig.eq, cell, false));
  const PlantInput in = rig.hold;
  const auto total = [&] {
    return rig.plant->energy().total() - in.torque.dot(rig.plant->motor_angles());
  };
  const auto model_power = [&](const PlantOutput& o) {
    double p = 0.0;
    for (int i = 0; i < kCableCount; ++i) {
      const double s = o.truth.unstrained_length(i);
      const double g = cell.cables[static_cast<std::size_t>(i)].dead_length + o.truth.length(i);
      const double eps = (g - s) / s;
      p += cell.drives[static_cast<std::size_t>(i)].length_per_radian() * o.qdot(i) *
           o.truth.tension(i) * 0.5 * eps;
    }
    return p;
  };
  const double e0 = total();
  const double kinetic0 = rig.plant->energy().platform_kinetic + rig.plant->energy().motor_kinetic;
  PlantOutput out;  // the state at t = 0 (kicked equilibrium: same pose and motor angles)
  out.qdot = rig.plant->motor_speeds();
  out.truth.tension = rig.plant->tensions();
  out.truth.unstrained_length = rig.eq.unstrained_length;
  out.truth.length = rig.eq.length;
  double previous_power = model_power(out);
  double model_work = 0.0;
  double worst = 0.0;
  double unbalanced = 0.0;
  const double duration = cell.name == "romp" ? 5.0 : 1.0;  // [s]
  const int cycles = static_cast<int>(std::lround(duration / rig.plant->period()));
  int taut_cycles = 0;
  for (int k = 0; k < cycles; ++k) {
    ASSERT_EQ(rig.plant->step(in, out), StepResult::kOk);
    bool slack = false;
    for (bool s : out.truth.slack) {
      slack = slack || s;
    }
    if (slack) {
      break;  // the constant-tension system may be unstable (ROWC): stop at the first slack
    }
    ++taut_cycles;
    const double power = model_power(out);
    model_work += 0.5 * (power + previous_power) * rig.plant->period();
    previous_power = power;
    worst = std::max(worst, std::abs(total() - e0 - model_work));
    unbalanced = std::max(unbalanced, std::abs(total() - e0));
  }
  const double simulated = taut_cycles * rig.plant->period();
  std::printf("[plant] %s (free motors): %.2f s lossless, initial kinetic energy %.4g J, "
              "max |E - E0| = %.3g J, max |E - E0 - W_model| = %.3g J (relative %.2g)\n",
              cell.name.c_str(), simulated, kinetic0, unbalanced, worst, worst / kinetic0);
  EXPECT_GE(simulated, cell.name == "romp" ? 5.0 - 1e-9 : 0.5);
  EXPECT_LT(worst, 1e-4 * kinetic0);
}

TEST_P(PlantCells, EnergyDecaysWithDamping) {
  CellModel cell = plant_cell(GetParam());
  for (auto& d : cell.drives) {  // damping of the cables alone (no stick/slip events)
    d.coulomb_friction = 0.0;
  }
  Rig rig = make_rig(cell, centre(cell));
  const double e_rest = rig.plant->energy().total();
  rig.plant->reset(kicked(rig.eq, cell, true));
  const double e0 = rig.plant->energy().total() - e_rest;
  double previous = e0;
  int increases = 0;
  PlantOutput out;
  for (int k = 0; k < 5 * 500; ++k) {
    ASSERT_EQ(rig.plant->step(braked(), out), StepResult::kOk);
    const double e = rig.plant->energy().total() - e_rest;
    if (e > previous + 1e-9 * e0) {
      ++increases;
    }
    previous = e;
  }
  std::printf("[plant] %s: damped, energy above rest %.4g J -> %.4g J after 5 s\n", cell.name.c_str(),
              e0, previous);
  EXPECT_EQ(increases, 0);
  EXPECT_LT(previous, 0.5 * e0);
}

// Final state after `duration` [s] with `substeps` per period (lossless, free motors).
Plant::StateVector final_state(const CellModel& base, int substeps, double duration) {
  CellModel cell = lossless(base);
  cell.simulation.substeps = substeps;
  Rig rig = make_rig(cell, centre(cell));
  rig.plant->reset(kicked(rig.eq, cell, false));
  const int cycles = static_cast<int>(std::lround(duration / rig.plant->period()));
  run(*rig.plant, rig.hold, cycles);
  Plant::StateVector y;
  y << rig.plant->pose().position, rotation_log(rig.plant->pose().rotation), rig.plant->twist(),
      rig.plant->motor_angles(), rig.plant->motor_speeds();
  return y;
}

TEST_P(PlantCells, Rk4ConvergesWithFourthOrder) {
  const CellModel& cell = plant_cell(GetParam());
  const double duration = 0.2;  // [s]
  const Plant::StateVector reference = final_state(cell, 64, duration);
  const auto error = [&](int n) {
    const Plant::StateVector d = final_state(cell, n, duration) - reference;
    return d.head<12>().norm();  // platform pose and twist
  };
  const double e1 = error(2);
  const double e2 = error(4);
  const double e3 = error(8);
  std::printf("[plant] %s: RK4 errors at 2/4/8 substeps: %.3g %.3g %.3g, ratios %.1f %.1f "
              "(order 4: 16)\n",
              cell.name.c_str(), e1, e2, e3, e1 / e2, e2 / e3);
  EXPECT_GT(e1 / e2, 11.0);
  EXPECT_LT(e1 / e2, 22.0);
  EXPECT_GT(e2 / e3, 11.0);
  EXPECT_LT(e2 / e3, 22.0);
}

// ---------------------------------------------------------------------------------------------
// Allocation freedom

TEST_P(PlantCells, StepDoesNotAllocate) {
  const CellModel& cell = plant_cell(GetParam());
  const bool romp = cell.name == "romp";
  Rig rig = romp ? rig_over_plate(0, 0.002) : make_rig(cell, centre(cell));
  PlantInput in = rig.hold;
  in.torque(0) += 0.3;
  in.io.water_jet = true;
  in.io.tool_axis_target = 0.3;
  in.faults.sensor_noise_sigma(1) = 20.0;
  in.faults.stuck_sensor[2] = true;
  in.faults.push.active = true;
  in.faults.push.ramp_rate = 10.0;
  PlantOutput out;
  Eigen::internal::set_is_malloc_allowed(false);
  StepResult r1 = rig.plant->step(in, out);
  in.io.magnets[0] = in.io.magnets[1] = true;  // pick (ROMP)
  StepResult r2 = rig.plant->step(in, out);
  in.io.magnets = {};
  in.faults.cable_break[3] = true;
  in.sto = true;
  StepResult r3 = StepResult::kOk;
  for (int k = 0; k < 30; ++k) {
    r3 = rig.plant->step(in, out);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(r1, StepResult::kOk);
  EXPECT_EQ(r2, StepResult::kOk);
  EXPECT_EQ(r3, StepResult::kOk);
  if (romp) {
    EXPECT_EQ(out.truth.last_placed_plate, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Cells, PlantCells, ::testing::Values("romp", "rowc"));

}  // namespace
}  // namespace cdpr
