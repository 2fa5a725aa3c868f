// The pure pieces of the DDS bridge: snapshot assembly from DDS samples, the geometry message and
// the planned path of a program. Cross-checks against the core model, not against the code itself.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "cdpr/gateway_dds/cell_messages.hpp"
#include "cdpr/gateway_dds/snapshot_assembler.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"

namespace cdpr::gateway_dds {
namespace {

void set_dds_pose(const Pose& pose, double (&position)[3], double (&orientation)[4]) {
  const Eigen::Quaterniond q(pose.rotation);
  for (int i = 0; i < 3; ++i) position[i] = pose.position(i);
  orientation[0] = q.w();
  orientation[1] = q.x();
  orientation[2] = q.y();
  orientation[3] = q.z();
}

Pose test_pose(const CellModel& cell) {
  Pose pose = cell.home;
  pose.position += Vec3(0.05, -0.03, 0.02);
  pose.rotation = rotation_from_rpy(0.01, -0.02, 0.05);
  return pose;
}

TEST(SnapshotAssembler, EstimateWinsOverSetpointAndCablesFollowTheModel) {
  const CellModel& cell = test::cell("romp");
  SnapshotAssembler assembler(cell);
  CellInputs in;
  cdpr_DriveState drive{};
  drive.cycle = 1000;
  drive.stamp_ns = 2'000'000'000;
  in.drive = drive;
  const Pose estimate = test_pose(cell);
  cdpr_PoseEstimate pose{};
  pose.cycle = 999;
  pose.valid = true;
  set_dds_pose(estimate, pose.position, pose.orientation);
  in.pose = pose;
  cdpr_PlatformSetpoint setpoint{};
  setpoint.cycle = 1000;
  set_dds_pose(cell.home, setpoint.position, setpoint.orientation);
  in.setpoint = setpoint;
  cdpr_CableTension tension{};
  tension.cycle = 1000;
  for (int i = 0; i < kCableCount; ++i) {
    tension.t[i] = 100.0 + i;
    tension.sensor_status[i] = i == 3 ? cdpr_SENSOR_FAULT : cdpr_SENSOR_OK;
    drive.torque_measured[i] = 0.5;
  }
  in.drive = drive;
  in.tension = tension;

  hmi::CellSnapshot out;
  assembler.assemble(in, out);
  EXPECT_EQ(out.cycle(), 1000U);
  EXPECT_EQ(out.stamp_ns(), 2'000'000'000U);
  EXPECT_EQ(out.pose_source(), hmi::POSE_SOURCE_ESTIMATE);
  EXPECT_NEAR(out.pose_estimate().position().x(), estimate.position.x(), 1e-12);
  EXPECT_NEAR(out.pose_setpoint().position().x(), cell.home.position.x(), 1e-12);
  // Quaternion x, y, z, w of the estimate's rotation.
  const Eigen::Quaterniond q(estimate.rotation);
  EXPECT_NEAR(std::abs(out.pose_estimate().orientation().w()), std::abs(q.w()), 1e-12);

  // Cables against the core model: anchor - tangent point is along the direction, lengths agree.
  CableGeometry reference;
  reference.reset(cell);
  ASSERT_NE(compute_cable_geometry(cell, KinematicModel::kPulleys, estimate, reference), GeometryStatus::kDegenerate);
  ASSERT_EQ(out.cables_size(), kCableCount);
  for (int i = 0; i < kCableCount; ++i) {
    const auto& c = out.cables(i);
    const Vec3 a(c.tangent_point().x(), c.tangent_point().y(), c.tangent_point().z());
    const Vec3 b(c.anchor_point().x(), c.anchor_point().y(), c.anchor_point().z());
    const Vec3 d(c.direction().x(), c.direction().y(), c.direction().z());
    EXPECT_NEAR((b - a).normalized().dot(d), 1.0, 1e-9) << "cable " << i + 1;
    const Vec3 b_expected = estimate.position + estimate.rotation * cell.anchors_platform.col(i);
    EXPECT_NEAR((b - b_expected).norm(), 0.0, 1e-9);
    EXPECT_NEAR(c.length(), reference.length(i), 1e-12);
    // The straight part is the distance from the tangent point to the anchor.
    EXPECT_NEAR((b - a).norm(), reference.straight_length(i), 1e-9);
    if (i == 3) {
      // Faulty sensor: the raw torque estimate t = (N / r_w) tau.
      EXPECT_FALSE(c.tension_measured());
      const auto& drive_i = cell.drives[3];
      EXPECT_NEAR(c.tension(), 0.5 * drive_i.gear_ratio / drive_i.winch_radius, 1e-9);
    } else {
      EXPECT_TRUE(c.tension_measured());
      EXPECT_DOUBLE_EQ(c.tension(), 100.0 + i);
    }
    EXPECT_DOUBLE_EQ(c.tension_min(), cell.tension.min);
  }
  EXPECT_EQ(out.safety().state(), hmi::SAFETY_STATE_UNKNOWN);
  EXPECT_EQ(out.motion().state(), hmi::MOTION_STATE_UNKNOWN);
  EXPECT_FALSE(out.simulated());
}

TEST(SnapshotAssembler, StaleOrInvalidEstimateFallsBackToTheSetpoint) {
  const CellModel& cell = test::cell("romp");
  SnapshotAssembler assembler(cell, SnapshotOptions{.pose_stale_cycles = 100});
  CellInputs in;
  cdpr_DriveState drive{};
  drive.cycle = 1000;
  in.drive = drive;
  cdpr_PoseEstimate pose{};
  pose.cycle = 800;  // 200 cycles old
  pose.valid = true;
  set_dds_pose(test_pose(cell), pose.position, pose.orientation);
  in.pose = pose;
  hmi::CellSnapshot out;
  assembler.assemble(in, out);
  EXPECT_EQ(out.pose_source(), hmi::POSE_SOURCE_UNKNOWN);
  EXPECT_FALSE(out.has_pose_estimate());
  EXPECT_FALSE(out.cables(0).has_tangent_point());

  cdpr_PlatformSetpoint setpoint{};
  set_dds_pose(cell.home, setpoint.position, setpoint.orientation);
  in.setpoint = setpoint;
  in.pose->cycle = 990;
  in.pose->valid = false;
  assembler.assemble(in, out);
  EXPECT_EQ(out.pose_source(), hmi::POSE_SOURCE_SETPOINT);
  EXPECT_NEAR(out.pose_estimate().position().z(), cell.home.position.z(), 1e-12);
}

TEST(SnapshotAssembler, SafetyMotionAndMagnets) {
  const CellModel& cell = test::cell("romp");
  ASSERT_GE(cell.magnets.size(), 2U);
  ASSERT_GE(cell.plates.size(), 1U);
  SnapshotAssembler assembler(cell);
  CellInputs in;
  cdpr_DriveState drive{};
  in.drive = drive;
  cdpr_PlatformSetpoint setpoint{};
  set_dds_pose(cell.home, setpoint.position, setpoint.orientation);
  in.setpoint = setpoint;

  cdpr_SafetyCause cause{};
  cause.code = cdpr_SAFETY_CAUSE_EMERGENCY_STOP;
  char text[] = "operator e-stop by olga";
  cause.text = text;
  cdpr_SafetyState safety{};
  safety.state = cdpr_SAFETY_STOPPED;
  safety.stop_category = cdpr_STOP_CATEGORY_SS1;
  safety.causes._buffer = &cause;
  safety.causes._length = 1;
  safety.latched = true;
  safety.seq = 7;
  in.safety = &safety;

  char program[] = "pick";
  char empty[] = "";
  char error[] = "bad word";
  cdpr_MotionStatus motion{};
  motion.state = cdpr_MOTION_STATE_MOVING;
  motion.program_name = program;
  motion.error_text = error;
  motion.error_line = 3;
  motion.error_column = 5;
  motion.last_request_reason = empty;
  motion.teleop_operator = empty;
  in.motion = &motion;
  in.motion_target = cell.home;
  in.motion_homing = true;

  cdpr_IoState io{};
  io.magnet_count = static_cast<std::uint8_t>(cell.magnets.size());
  io.magnet_on[1] = true;
  io.magnet_holding[1] = true;
  in.io = io;
  cdpr_SimTruth truth{};
  const std::string& plate_name = cell.plates[0].id;
  std::memcpy(truth.attached_plate_id, plate_name.data(), std::min(plate_name.size(), sizeof truth.attached_plate_id - 1));
  in.truth = truth;

  hmi::CellSnapshot out;
  assembler.assemble(in, out);
  EXPECT_EQ(out.safety().state(), hmi::SAFETY_STATE_STOPPED);
  EXPECT_EQ(out.safety().stop_category(), hmi::STOP_CATEGORY_1);
  ASSERT_EQ(out.safety().causes_size(), 1);
  EXPECT_EQ(out.safety().causes(0), "operator e-stop by olga");
  EXPECT_EQ(out.safety().seq(), 7U);
  EXPECT_EQ(out.motion().state(), hmi::MOTION_STATE_HOMING);
  EXPECT_EQ(out.motion().program_name(), "pick");
  EXPECT_EQ(out.motion().error().line(), 3U);
  EXPECT_TRUE(out.motion().has_target());
  ASSERT_EQ(out.magnets_size(), static_cast<int>(cell.magnets.size()));
  EXPECT_TRUE(out.magnets(1).on());
  EXPECT_TRUE(out.magnets(1).plate_attached());
  EXPECT_EQ(out.magnets(1).plate_id(), 1U);
  EXPECT_EQ(out.magnets(1).plate_category(), cell.plates[0].category);
  EXPECT_FALSE(out.magnets(0).on());
  ASSERT_EQ(out.plates_size(), static_cast<int>(cell.plates.size()));
  EXPECT_TRUE(out.plates(0).attached());
  EXPECT_EQ(out.plates(0).name(), cell.plates[0].id);
  // Attached: under the platform, which is at the home pose.
  const Vec3 expected = cell.home.position +
                        cell.home.rotation * Vec3(0.0, 0.0, -cell.platform_size.z() / 2.0 - cell.plates[0].size.z() / 2.0);
  EXPECT_NEAR(out.plates(0).pose().position().x(), expected.x(), 1e-9);
  EXPECT_NEAR(out.plates(0).pose().position().z(), expected.z(), 1e-9);
  EXPECT_TRUE(out.simulated());
  EXPECT_FALSE(out.motion().has_work_offset());  // a move, not a program

  // A program running in G56 (stand 2): the active work offset is shown.
  char stand[] = "stand 2";
  motion.state = cdpr_MOTION_STATE_RUNNING;
  motion.work_offset = 3;
  motion.work_origin[0] = 0.3;
  motion.work_origin[1] = 1.4;
  motion.work_origin[2] = 0.5;
  motion.work_origin[3] = 0.25;
  motion.work_piece = stand;
  hmi::CellSnapshot running;
  assembler.assemble(in, running);
  ASSERT_TRUE(running.motion().has_work_offset());
  EXPECT_EQ(running.motion().work_offset().code(), "G56");
  EXPECT_EQ(running.motion().work_offset().work_piece(), "stand 2");
  EXPECT_DOUBLE_EQ(running.motion().work_offset().origin().y(), 1.4);
  EXPECT_DOUBLE_EQ(running.motion().work_offset().rotation(), 0.25);
  motion.work_offset = -1;  // no program line yet
  hmi::CellSnapshot starting;
  assembler.assemble(in, starting);
  EXPECT_FALSE(starting.motion().has_work_offset());
}

TEST(CellMessages, GeometryComesFromTheCellFile) {
  for (const char* name : {"romp", "rowc"}) {
    const CellModel& cell = test::cell(name);
    const hmi::CellGeometry g = make_cell_geometry(cell);
    EXPECT_EQ(g.cell_name(), cell.name);
    ASSERT_EQ(g.cables_size(), kCableCount);
    for (int i = 0; i < kCableCount; ++i) {
      EXPECT_DOUBLE_EQ(g.cables(i).exit_point().z(), cell.exit_points(2, i));
      EXPECT_DOUBLE_EQ(g.cables(i).anchor().y(), cell.anchors_platform(1, i));
      EXPECT_DOUBLE_EQ(g.cables(i).pulley_radius(), cell.pulleys[static_cast<std::size_t>(i)].radius);
    }
    EXPECT_EQ(g.magnet_count(), cell.magnets.size());
    ASSERT_EQ(g.magnets_size(), static_cast<int>(cell.magnets.size()));
    for (std::size_t m = 0; m < cell.magnets.size(); ++m) {
      EXPECT_DOUBLE_EQ(g.magnets(static_cast<int>(m)).position().x(), cell.magnets[m].position_platform.x());
    }
    EXPECT_DOUBLE_EQ(g.workspace().max().z(), cell.workspace.max.z());
    EXPECT_DOUBLE_EQ(g.home_pose().position().y(), cell.home.position.y());
  }
  // ROMP's plates rest on stands 0.5 m high (cell file rest_position_m): one stand under each.
  const CellModel& romp = test::cell("romp");
  const hmi::CellGeometry g = make_cell_geometry(romp);
  ASSERT_EQ(g.stands_size(), 2);
  for (int i = 0; i < 2; ++i) {
    const Plate& plate = romp.plates[static_cast<std::size_t>(i)];
    EXPECT_EQ(g.stands(i).plate(), plate.id);
    EXPECT_DOUBLE_EQ(g.stands(i).centre().x(), plate.position.x());
    EXPECT_DOUBLE_EQ(g.stands(i).centre().y(), plate.position.y());
    EXPECT_DOUBLE_EQ(g.stands(i).size().z(), plate.position.z() - plate.size.z());  // floor to the plate's bottom
    EXPECT_DOUBLE_EQ(g.stands(i).centre().z(), (plate.position.z() - plate.size.z()) / 2.0);
    EXPECT_DOUBLE_EQ(g.stands(i).size().x(), plate.size.x());
  }
}

TEST(CellMessages, PlannedPathOfABuiltinEndsWhereTheTrajectoryEnds) {
  const CellModel& cell = test::cell("rowc");
  const auto names = builtin_program_names();
  ASSERT_NE(std::find(names.begin(), names.end(), "rowc-test-line"), names.end());
  const PlannedPath path = plan_program_path(cell, "rowc-test-line", {}, true, cell.home);
  ASSERT_TRUE(path.ok) << path.error;
  ASSERT_GE(path.points.size(), 2);
  EXPECT_LE(path.points.size(), 2000);
  EXPECT_GT(path.duration, 10.0);  // 1.4 m at 0.1 m/s
  const LoadedProgram reference = load_builtin_program("rowc-test-line", cell);
  ASSERT_TRUE(reference.ok());
  TrajectorySample end;
  reference.trajectory->sample(reference.trajectory->duration(), end);
  const auto& last = path.points[path.points.size() - 1].position();
  EXPECT_NEAR(last.x(), end.pose.position.x(), 1e-6);
  EXPECT_NEAR(last.z(), end.pose.position.z(), 1e-6);

  const PlannedPath bad = plan_program_path(cell, "outside", "G90\nG21\nG1 X100000 Y0 Z0 F100\n", false, cell.home);
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(bad.error.empty());
}

}  // namespace
}  // namespace cdpr::gateway_dds
