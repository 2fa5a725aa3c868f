// The pure logic of cdpr-sim without processes: the drive supervisor (enable / watchdog / STO),
// the fault injector's mapping of SimCommand, the start state (loads, equilibrium) and the command
// latency log of the latency benchmark.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/sim/command_latency_log.hpp"
#include "cdpr/sim/drive_supervisor.hpp"
#include "cdpr/sim/fault_injector.hpp"
#include "cdpr/sim/sim_options.hpp"
#include "cdpr/sim/sim_setup.hpp"
#include "cdpr/test/test_cells.hpp"
#include "idl/dds/drive.h"

namespace cdpr::sim {
namespace {

constexpr std::int64_t kMs = 1'000'000;

DriveSupervisorInput at(std::uint64_t cycle, std::optional<CommandSample> command = {},
                        std::optional<SafetySample> safety = {}) {
  DriveSupervisorInput input;
  input.cycle = cycle;
  input.now_ns = static_cast<std::int64_t>(cycle) * 2 * kMs;
  input.command = command;
  input.safety = safety;
  return input;
}

TEST(DriveSupervisor, StartsDisabledAndEnablesOnAFreshEnableCommand) {
  DriveSupervisor supervisor;
  auto out = supervisor.update(at(0));
  EXPECT_EQ(out.mode, DriveMode::kDisabled);
  EXPECT_FALSE(out.enable);
  EXPECT_FALSE(out.sto);
  EXPECT_EQ(out.fault_bits, 0U);
  for (std::uint64_t k = 1; k < 100; ++k) EXPECT_FALSE(supervisor.update(at(k)).sto) << "not armed before a command";
  out = supervisor.update(at(100, CommandSample{100, true}));
  EXPECT_EQ(out.mode, DriveMode::kEnabled);
  EXPECT_TRUE(out.enable);
  EXPECT_TRUE(out.command_fresh);
}

TEST(DriveSupervisor, CommandWatchdogTripsAfterFiveUnansweredCyclesAndLatches) {
  DriveSupervisor supervisor;
  (void)supervisor.update(at(10, CommandSample{10, true}));
  // Cycles 11..14 unanswered: the held command still drives.
  for (std::uint64_t k = 11; k <= 14; ++k) EXPECT_TRUE(supervisor.update(at(k, CommandSample{10, true})).enable) << k;
  const auto out = supervisor.update(at(15, CommandSample{10, true}));
  EXPECT_EQ(out.mode, DriveMode::kTripped);
  EXPECT_TRUE(out.tripped_now);
  EXPECT_TRUE(out.sto);
  EXPECT_FALSE(out.enable);
  EXPECT_EQ(out.cause, TripCause::kCommandWatchdog);
  EXPECT_NE(out.fault_bits & cdpr_DRIVE_FAULT_COMMAND_WATCHDOG, 0U);
  // Fresh commands with enable = true do not re-enable: an enable edge is needed.
  EXPECT_TRUE(supervisor.update(at(16, CommandSample{16, true})).sto);
  auto reset = supervisor.update(at(17, CommandSample{17, false}));
  EXPECT_EQ(reset.mode, DriveMode::kDisabled);
  EXPECT_FALSE(reset.sto);
  EXPECT_EQ(reset.fault_bits, 0U);
  EXPECT_TRUE(supervisor.update(at(18, CommandSample{18, true})).enable);
  EXPECT_EQ(supervisor.trips(), 1U);
}

TEST(DriveSupervisor, SafetyStopAndStaleSafetyTripOnlyOnceSafetyWasSeen) {
  DriveSupervisor supervisor;
  const SafetySample normal{SafetyPermission::kNormal, 0, 0};
  (void)supervisor.update(at(1, CommandSample{1, true}, normal));
  EXPECT_TRUE(supervisor.output().enable);
  // SafetyState STOPPED: STO.
  auto out = supervisor.update(at(2, CommandSample{2, true}, SafetySample{SafetyPermission::kStop, 4 * kMs, 2}));
  EXPECT_EQ(out.cause, TripCause::kSafetyStop);
  EXPECT_TRUE(out.sto);

  // Stale on both clocks (> 100 ms and > 50 cycles) trips; stale on one clock only does not.
  DriveSupervisor other;
  (void)other.update(at(1, CommandSample{1, true}, normal));
  DriveSupervisorInput only_wall = at(40, CommandSample{40, true}, normal);
  only_wall.now_ns = 500 * kMs;
  EXPECT_TRUE(other.update(only_wall).enable) << "lockstep faster than real time";
  DriveSupervisorInput both = at(60, CommandSample{60, true}, normal);
  both.now_ns = 500 * kMs;
  out = other.update(both);
  EXPECT_EQ(out.cause, TripCause::kSafetyWatchdog);
  EXPECT_NE(out.fault_bits & cdpr_DRIVE_FAULT_SAFETY_WATCHDOG, 0U);
}

TEST(DriveSupervisor, RequireSafetyBlocksEnableUntilASafetyStateAllowsIt) {
  DriveSupervisor supervisor(DriveSupervisorOptions{.require_safety = true});
  auto out = supervisor.update(at(1, CommandSample{1, true}));
  EXPECT_FALSE(out.enable);
  EXPECT_TRUE(out.sto);
  out = supervisor.update(at(2, CommandSample{2, true}, SafetySample{SafetyPermission::kNormal, 4 * kMs, 2}));
  EXPECT_TRUE(out.enable);
  EXPECT_FALSE(out.sto);
  out = supervisor.update(at(3, CommandSample{3, true}, SafetySample{SafetyPermission::kStopping, 6 * kMs, 3}));
  EXPECT_TRUE(out.enable) << "SS1 needs torque";
}

TEST(FaultInjector, MapsRequestsAndExpiresDurationsOnTheDriveClock) {
  FaultInjector injector(0.002);
  cdpr_SimCommand command{};
  command.fault = cdpr_SIM_FAULT_STUCK_SENSOR;
  command.index = 3;
  command.duration = 0.1;  // 50 cycles
  EXPECT_TRUE(injector.apply(command, 100).accepted);
  EXPECT_TRUE(injector.faults().stuck_sensor[3]);
  injector.update(149);
  EXPECT_TRUE(injector.faults().stuck_sensor[3]);
  injector.update(150);
  EXPECT_FALSE(injector.faults().stuck_sensor[3]);

  command = {};
  command.fault = cdpr_SIM_FAULT_CABLE_BREAK;
  command.index = -1;
  EXPECT_FALSE(injector.apply(command, 0).accepted);
  command.index = 9;
  EXPECT_FALSE(injector.apply(command, 0).accepted);

  command = {};
  command.fault = cdpr_SIM_FAULT_PUSH_WRENCH_RAMP;
  command.wrench[0] = 100.0;
  command.wrench[5] = 20.0;  // moment perpendicular to the force: reproduced by the point
  command.ramp_rate = 0.5;
  EXPECT_TRUE(injector.apply(command, 0).accepted);
  const PushFault& push = injector.faults().push;
  EXPECT_TRUE(push.active);
  EXPECT_NEAR(push.max_force, 100.0, 1e-12);
  EXPECT_NEAR(push.ramp_rate, 50.0, 1e-12);
  const Vec3 moment = push.point_platform.cross(100.0 * push.direction);
  EXPECT_NEAR(moment.z(), 20.0, 1e-9);
  command.wrench[0] = 0.0;
  EXPECT_FALSE(injector.apply(command, 0).accepted) << "pure moment";

  command = {};
  command.fault = cdpr_SIM_FAULT_CLEAR;
  command.index = -1;
  EXPECT_TRUE(injector.apply(command, 0).accepted);
  EXPECT_FALSE(injector.faults().push.active);
}

TEST(CommandLatencyLog, KeepsTheFirstAnswerOfEachSentCycle) {
  CommandLatencyLog log(100);
  log.sent(7, 1'000'000);
  log.arrived(6, 1'050'000);  // answers a cycle never sent: ignored
  log.arrived(7, 1'080'000);
  log.arrived(7, 1'500'000);  // a second command for cycle 7: the first one counts
  log.sent(8, 3'000'000);
  log.arrived(9, 3'010'000);  // a cycle not sent yet
  log.arrived(8, 3'120'000);
  const auto samples = log.samples();
  ASSERT_EQ(samples.size(), 2U);
  EXPECT_EQ(samples[0].cycle, 7U);
  EXPECT_EQ(samples[0].latency_ns, 80'000);
  EXPECT_EQ(samples[1].cycle, 8U);
  EXPECT_EQ(samples[1].latency_ns, 120'000);
  EXPECT_EQ(log.dropped(), 0U);
}

TEST(CommandLatencyLog, ACommandOlderThanTheWindowIsIgnoredAndTheCapacityIsKept) {
  CommandLatencyLog log(2);
  for (std::uint64_t k = 0; k <= CommandLatencyLog::kWindow; ++k) log.sent(k, static_cast<std::int64_t>(k) * 2 * kMs);
  log.arrived(0, 0);  // slot of cycle 0 now holds cycle kWindow
  EXPECT_TRUE(log.samples().empty());
  log.arrived(CommandLatencyLog::kWindow, static_cast<std::int64_t>(CommandLatencyLog::kWindow) * 2 * kMs + 5);
  log.arrived(CommandLatencyLog::kWindow - 1, static_cast<std::int64_t>(CommandLatencyLog::kWindow) * 2 * kMs);
  log.arrived(CommandLatencyLog::kWindow - 2, static_cast<std::int64_t>(CommandLatencyLog::kWindow) * 2 * kMs);
  ASSERT_EQ(log.samples().size(), 2U);
  EXPECT_EQ(log.samples()[0].latency_ns, 5);
  EXPECT_EQ(log.samples()[1].latency_ns, 2 * kMs);
  EXPECT_EQ(log.dropped(), 1U) << "the third answer is beyond the capacity of 2";

  const auto file = std::filesystem::temp_directory_path() / ("cdpr-latency-log-" + std::to_string(::getpid()) + ".txt");
  log.write(file);
  std::ifstream in(file);
  std::string header, first, second, extra;
  std::getline(in, header);
  std::getline(in, first);
  std::getline(in, second);
  EXPECT_EQ(header, "# cycle latency_ns (dropped 1)");
  EXPECT_EQ(first, std::to_string(CommandLatencyLog::kWindow) + " 5");
  EXPECT_EQ(second, std::to_string(CommandLatencyLog::kWindow - 1) + " 2000000");
  EXPECT_FALSE(std::getline(in, extra));
  std::filesystem::remove(file);
  EXPECT_THROW(log.write("/nonexistent-directory/latency.txt"), std::runtime_error);
}

TEST(SimSetup, LoadsResolveToPlatesAndNamedLoads) {
  const CellModel& cell = test::cell("romp");
  EXPECT_EQ(resolve_load(cell, "").payload.mass, 0.0);
  EXPECT_EQ(resolve_load(cell, "M0").payload.mass, 0.0);
  const StartLoad m2 = resolve_load(cell, "M2");
  EXPECT_EQ(m2.plate_id, "M2");
  EXPECT_NEAR(m2.payload.mass, 249.0, 1e-12);
  const StartLoad mpm2 = resolve_load(cell, "MPM2");
  EXPECT_EQ(mpm2.plate_id, "M2");
  // seed: MP + M2 has its centre of mass about 9 cm along x_p and 1 cm along y_p.
  const MassProperties total = combine(cell.platform, mpm2.payload);
  EXPECT_NEAR(total.center_of_mass.x(), 0.09, 0.005);
  EXPECT_NEAR(total.center_of_mass.y(), 0.01, 0.002);
  const StartLoad mpnc = resolve_load(cell, "MPNC");
  EXPECT_NEAR(cell.platform.mass + mpnc.payload.mass, 266.0, 1e-9);
  EXPECT_THROW((void)resolve_load(cell, "M7"), std::invalid_argument);
}

TEST(SimSetup, StartStateIsAStaticEquilibriumWithBrakesEngaged) {
  const CellModel& cell = test::cell("romp");
  Plant plant(cell);
  const StartLoad load = resolve_load(cell, "MPM2");
  const StartState start = start_state(plant, load, cell.home);
  EXPECT_TRUE(start.initial.brakes_engaged);
  EXPECT_GT(start.tensions.minCoeff(), 0.0);
  // W t + w_g = 0 for platform + plate (independent check with the IGM).
  CableGeometry geometry;
  geometry.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, plant.physics_model(), cell.home, geometry), GeometryStatus::kOk);
  const MassProperties body = combine(cell.platform, load.payload);
  const Vec3 weight = body.mass * CellModel::gravity();
  const Wrench w = geometry.W * start.tensions;
  EXPECT_NEAR((w.head<3>() + weight).norm(), 0.0, 1e-6);
  EXPECT_NEAR((w.tail<3>() + (cell.home.rotation * body.center_of_mass).cross(weight)).norm(), 0.0, 1e-6);
  // The plant started there stays there with its brakes on.
  plant.reset(start.initial);
  PlantInput input;
  PlantOutput output;
  for (int k = 0; k < 100; ++k) ASSERT_EQ(plant.step(input, output), StepResult::kOk);
  EXPECT_LT((plant.pose().position - cell.home.position).norm(), 1e-5);
  EXPECT_THROW((void)start_state(plant, load, pose_from_xyz_rpy((Vec6() << 0, 0, 5.0, 0, 0, 0).finished())),
               std::invalid_argument);
}

TEST(SimSetup, RigidStartMotorsHoldTheRigidCableAnglesAndThePlatformSags) {
  // --start-motors rigid: the motors where a controller without elastic compensation holds them
  // for the start pose, the loaded platform below it on its stretched cables; the elastic start
  // (default) has the platform exactly at the pose on other motor angles.
  const CellModel& cell = test::cell("romp");
  Plant plant(cell);
  const StartLoad load = resolve_load(cell, "MPM2");
  const Pose a = pose_from_xyz_rpy((Vec6() << -0.3, -1.4, 1.0, 0, 0, 0).finished());
  const StartState elastic = start_state(plant, load, a);
  const StartState rigid = start_state(plant, load, a, StartMotors::kRigid);
  const CableVector q_rigid = rigid_motor_angles(cell, plant.physics_model(), a);
  EXPECT_LT((rigid.initial.motor_angles - q_rigid).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((elastic.initial.pose.position - a.position).norm(), 1e-12);
  // MP+M2 at A: M1's stand lies under A, so the sagging platform sits down on M1, level, its
  // magnet faces on the plate's top face; the plate carries what the cables do not.
  EXPECT_EQ(rigid.support_plate, "M1");
  double lowest = 1e9;
  for (const Magnet& magnet : cell.magnets) {
    lowest = std::min(lowest, (rigid.initial.pose.position + rigid.initial.pose.rotation * magnet.position_platform).z());
  }
  EXPECT_NEAR(lowest, cell.plates[0].position.z(), 1e-4) << "[m] magnet faces on M1's top face";
  EXPECT_GT(rigid.support_force, 100.0) << "[N]";
  const double weight = combine(cell.platform, load.payload).mass * 9.81;
  EXPECT_LT(rigid.support_force, weight);
  // MP+M1 (M1 under the magnets, stand 1 empty): nothing under the platform, it hangs sagged.
  const StartState rigid_m1 = start_state(plant, resolve_load(cell, "MPM1"), a, StartMotors::kRigid);
  EXPECT_TRUE(rigid_m1.support_plate.empty());
  EXPECT_EQ(rigid_m1.initial.absent_plates, 1u) << "M1 is under the magnets, not on its stand";
  EXPECT_EQ(elastic.initial.absent_plates, 2u) << "M2 is under the magnets, not on its stand";
  EXPECT_EQ(start_state(plant, load, a, StartMotors::kRigid, true).initial.absent_plates, 3u) << "empty stands";
  EXPECT_LT(rigid_m1.initial.pose.position.z(), a.position.z() - 0.005) << "[m] the platform sags";
  // The motors of the elastic start wind in more than the rigid angles (they hold the stretch).
  EXPECT_GT((elastic.initial.motor_angles - q_rigid).maxCoeff(), 1.0) << "[rad]";
  EXPECT_TRUE(rigid.initial.brakes_engaged);
  EXPECT_GT(rigid.tensions.minCoeff(), 0.0);
  plant.reset(rigid.initial);
  PlantInput input;
  PlantOutput output;
  for (int k = 0; k < 100; ++k) ASSERT_EQ(plant.step(input, output), StepResult::kOk);
  EXPECT_LT((plant.pose().position - rigid.initial.pose.position).norm(), 1e-4) << "[m] not at rest";
  plant.reset(rigid_m1.initial);
  EXPECT_TRUE(plant.plates()[0].absent);
  EXPECT_FALSE(plant.plates()[1].absent);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(plant.step(input, output), StepResult::kOk);
  EXPECT_LT((plant.pose().position - rigid_m1.initial.pose.position).norm(), 1e-5) << "[m] not at rest";
  // MPNC (266 kg, lighter than the calibration state): it sits down on M1 tilted, on part of its
  // magnets; also at rest.
  const StartState rigid_nc = start_state(plant, resolve_load(cell, "MPNC"), a, StartMotors::kRigid);
  EXPECT_EQ(rigid_nc.support_plate, "M1");
  plant.reset(rigid_nc.initial);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(plant.step(input, output), StepResult::kOk);
  EXPECT_LT((plant.pose().position - rigid_nc.initial.pose.position).norm(), 1e-4) << "[m] not at rest";
  EXPECT_STREQ(to_string(StartMotors::kRigid), "rigid");
}

TEST(SimOptions, StartPoseIsMetresAndDegrees) {
  const Vec6 pose = parse_start_pose("0.1, -0.2,1.5,0,0,90");
  EXPECT_NEAR(pose(2), 1.5, 1e-12);
  EXPECT_NEAR(pose(5), M_PI / 2, 1e-12);
  EXPECT_THROW((void)parse_start_pose("1,2,3"), std::invalid_argument);
  EXPECT_THROW((void)parse_start_pose("1,2,3,4,5,x"), std::invalid_argument);
}

TEST(SimOptions, LockstepFollowersAreAListOfKnownServices) {
  EXPECT_TRUE(parse_lockstep_followers("").empty());
  const std::vector<LockstepFollower> all = parse_lockstep_followers("safety,setpoint,payload,safety");
  ASSERT_EQ(all.size(), 3u);  // duplicates collapse, order kept
  EXPECT_EQ(all[0], LockstepFollower::kSafety);
  EXPECT_EQ(all[1], LockstepFollower::kSetpoint);
  EXPECT_EQ(all[2], LockstepFollower::kPayload);
  try {
    (void)parse_lockstep_followers("setpoint,control");
    ADD_FAILURE() << "an unknown follower was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"control\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cdpr::sim
