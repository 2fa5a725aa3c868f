// FoxgloveTrack (services/recorder/include/cdpr/recorder/foxglove_track.hpp): the Foxglove scene of
// a recording at an estimated pose is IGM II's (pulley model) cable geometry at that pose, the
// cable colours follow the tension against the limits, the frames follow the estimate.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <random>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/recorder/foxglove_track.hpp"
#include "cdpr/test/test_cells.hpp"

namespace {

using cdpr::recorder::FoxgloveTrack;

cdpr_PoseEstimate estimate_at(const cdpr::Pose& pose, std::uint64_t cycle) {
  cdpr_PoseEstimate e{};
  e.cycle = cycle;
  for (int k = 0; k < 3; ++k) e.position[k] = pose.position(k);
  const Eigen::Quaterniond q(pose.rotation);
  e.orientation[0] = q.w();
  e.orientation[1] = q.x();
  e.orientation[2] = q.y();
  e.orientation[3] = q.z();
  e.valid = true;
  return e;
}

const ::foxglove::SceneEntity* find_entity(const ::foxglove::SceneUpdate& update, const std::string& id) {
  for (const auto& e : update.entities()) {
    if (e.id() == id) return &e;
  }
  return nullptr;
}

std::uint32_t rgb(const ::foxglove::Color& c) {
  return (static_cast<std::uint32_t>(std::lround(c.r() * 255)) << 16) |
         (static_cast<std::uint32_t>(std::lround(c.g() * 255)) << 8) | static_cast<std::uint32_t>(std::lround(c.b() * 255));
}

TEST(FoxgloveTrack, CableLinesAreIgmIiAtTheEstimatedPoseColouredByTension) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  FoxgloveTrack track(cell, 10, 500.0);
  cdpr_CableTension tension{};
  for (int i = 0; i < 8; ++i) {
    tension.t[i] = 0.5 * (cell.tension.min + cell.tension.max);
    tension.sensor_status[i] = cdpr_SENSOR_OK;
  }
  tension.t[2] = cell.tension.max + 1.0;                            // cable 3 past the upper limit
  tension.t[5] = cell.tension.min + 0.05 * std::abs(cell.tension.min);  // cable 6 near the lower one
  tension.sensor_status[7] = cdpr_SENSOR_FAULT;                     // cable 8 unknown
  track.observe(tension);

  std::mt19937 rng(20);
  cdpr::CableGeometry reference;
  reference.reset(cell);
  for (int trial = 0; trial < 5; ++trial) {
    const cdpr::Pose pose = cdpr::test::random_pose(cell, rng);
    const std::uint64_t cycle = 1000 + 10 * static_cast<std::uint64_t>(trial);
    ASSERT_TRUE(track.observe(estimate_at(pose, cycle), cycle * 2'000'000));
    EXPECT_FALSE(track.observe(estimate_at(pose, cycle + 1), (cycle + 1) * 2'000'000));  // decimated
    ASSERT_NE(cdpr::compute_cable_geometry(cell, cdpr::KinematicModel::kPulleys, pose, reference),
              cdpr::GeometryStatus::kDegenerate);

    const auto* cables = find_entity(track.scene(), "cables");
    ASSERT_NE(cables, nullptr);
    EXPECT_EQ(cables->frame_id(), "base");
    ASSERT_EQ(cables->lines_size(), 8);
    for (int i = 0; i < 8; ++i) {
      const auto& line = cables->lines(i);
      ASSERT_EQ(line.points_size(), 2);
      EXPECT_NEAR(line.points(0).x(), reference.exit(0, i), 1e-12) << "cable " << i + 1;
      EXPECT_NEAR(line.points(0).y(), reference.exit(1, i), 1e-12);
      EXPECT_NEAR(line.points(0).z(), reference.exit(2, i), 1e-12);
      EXPECT_NEAR(line.points(1).x(), reference.anchor(0, i), 1e-12);
      EXPECT_NEAR(line.points(1).y(), reference.anchor(1, i), 1e-12);
      EXPECT_NEAR(line.points(1).z(), reference.anchor(2, i), 1e-12);
    }
    EXPECT_EQ(rgb(cables->lines(0).color()), 0x2ecc71U);  // ok
    EXPECT_EQ(rgb(cables->lines(2).color()), 0xff3b30U);  // limit
    EXPECT_EQ(rgb(cables->lines(5).color()), 0xffb000U);  // near
    EXPECT_EQ(rgb(cables->lines(7).color()), 0x8a8f98U);  // unknown

    const auto& transforms = track.transforms();
    ASSERT_GE(transforms.transforms_size(), 9);
    const auto& platform = transforms.transforms(0);
    EXPECT_EQ(platform.parent_frame_id(), "base");
    EXPECT_EQ(platform.child_frame_id(), "platform");
    EXPECT_DOUBLE_EQ(platform.translation().x(), pose.position.x());
    EXPECT_DOUBLE_EQ(platform.translation().z(), pose.position.z());
    const Eigen::Quaterniond q(pose.rotation);
    EXPECT_NEAR(std::abs(platform.rotation().w() * q.w() + platform.rotation().x() * q.x() +
                         platform.rotation().y() * q.y() + platform.rotation().z() * q.z()),
                1.0, 1e-12);
    EXPECT_EQ(track.pose_estimate().frame_id(), "base");
    EXPECT_EQ(track.pose_estimate().timestamp().seconds(), static_cast<std::int64_t>(cycle * 2'000'000 / 1'000'000'000));
  }
}

TEST(FoxgloveTrack, StaticEntitiesAboutOnceASecondOfDriveTime) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  FoxgloveTrack track(cell, 10, 500.0);
  const auto has_static = [&] { return find_entity(track.scene(), "pulleys") != nullptr; };
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 0), 0));
  EXPECT_TRUE(has_static());
  const auto* stands = find_entity(track.scene(), "stands");
  ASSERT_NE(stands, nullptr);
  EXPECT_EQ(stands->cubes_size(), static_cast<int>(cell.plates.size()));
  ASSERT_EQ(find_entity(track.scene(), "pulleys")->spheres_size(), 8);
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 10), 1));
  EXPECT_FALSE(has_static());
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 500), 2));
  EXPECT_TRUE(has_static());
  EXPECT_EQ(track.pose_setpoint(), nullptr);  // no setpoint observed
  cdpr_PlatformSetpoint setpoint{};
  setpoint.position[2] = 1.5;
  setpoint.orientation[0] = 1.0;
  track.observe(setpoint);
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 510), 3));
  ASSERT_NE(track.pose_setpoint(), nullptr);
  EXPECT_DOUBLE_EQ(track.pose_setpoint()->pose().position().z(), 1.5);
}

TEST(FoxgloveTrack, PlatesRestOnTheirStandsAndTheHeldPlateHangsUnderThePlatform) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  FoxgloveTrack track(cell, 1, 500.0);
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 0), 0));
  const auto* stands = find_entity(track.scene(), "stands");
  ASSERT_NE(stands, nullptr);
  ASSERT_EQ(stands->cubes_size(), 2);
  const auto* plates = find_entity(track.scene(), "plates");
  ASSERT_NE(plates, nullptr);
  ASSERT_EQ(plates->cubes_size(), 2);
  for (int i = 0; i < 2; ++i) {
    const cdpr::Plate& plate = cell.plates[static_cast<std::size_t>(i)];
    // Stand: the plate's footprint from the floor to its bottom face; the plate on top of it.
    EXPECT_DOUBLE_EQ(stands->cubes(i).pose().position().x(), plate.position.x());
    EXPECT_DOUBLE_EQ(stands->cubes(i).pose().position().y(), plate.position.y());
    EXPECT_DOUBLE_EQ(stands->cubes(i).size().z(), plate.position.z() - plate.size.z());
    EXPECT_DOUBLE_EQ(plates->cubes(i).pose().position().x(), plate.position.x());
    EXPECT_DOUBLE_EQ(plates->cubes(i).pose().position().z(), plate.position.z() - plate.size.z() / 2.0);
    EXPECT_DOUBLE_EQ(plates->cubes(i).size().y(), plate.size.y());
  }

  // The simulator says M2 is held: it hangs under the platform and follows the estimate.
  cdpr_SimTruth truth{};
  std::snprintf(truth.attached_plate_id, sizeof truth.attached_plate_id, "%s", "M2");
  track.observe(truth);
  cdpr::Pose pose = cell.home;
  pose.position += cdpr::Vec3(0.2, -0.1, 0.05);
  ASSERT_TRUE(track.observe(estimate_at(pose, 1), 1));
  plates = find_entity(track.scene(), "plates");
  ASSERT_NE(plates, nullptr);
  ASSERT_EQ(plates->cubes_size(), 2);
  const double below = cell.platform_size.z() / 2.0 + cell.plates[1].size.z() / 2.0;
  EXPECT_NEAR(plates->cubes(1).pose().position().x(), pose.position.x(), 1e-12);
  EXPECT_NEAR(plates->cubes(1).pose().position().y(), pose.position.y(), 1e-12);
  EXPECT_NEAR(plates->cubes(1).pose().position().z(), pose.position.z() - below, 1e-12);
  EXPECT_DOUBLE_EQ(plates->cubes(0).pose().position().x(), cell.plates[0].position.x());  // M1 still on its stand

  // Released: M2 stays where it was let go.
  track.observe(cdpr_SimTruth{});
  ASSERT_TRUE(track.observe(estimate_at(cell.home, 2), 2));
  plates = find_entity(track.scene(), "plates");
  EXPECT_NEAR(plates->cubes(1).pose().position().z(), pose.position.z() - below, 1e-12);
}

}  // namespace
