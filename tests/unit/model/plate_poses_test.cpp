// PlatePoses (services/core/include/cdpr/model/plate_poses.hpp): plates at rest at the cell file's
// rest positions, a held plate under the platform and moving with it, a released plate where it
// was let go; the stands under the ROMP plates from the cell file.
#include <gtest/gtest.h>

#include "cdpr/model/plate_poses.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

TEST(PlateStand, IsThePlatesFootprintFromTheFloorToItsBottomFace) {
  const CellModel& cell = test::cell("romp");
  ASSERT_EQ(cell.plates.size(), 2U);
  const Plate& m1 = cell.plates[0];  // rest_position_m { x: -0.3 y: -1.4 z: 0.5 }, size 1.0 x 1.0 x 0.0155
  const auto stand = plate_stand(m1);
  ASSERT_TRUE(stand.has_value());
  EXPECT_DOUBLE_EQ(stand->centre.x(), -0.3);
  EXPECT_DOUBLE_EQ(stand->centre.y(), -1.4);
  EXPECT_DOUBLE_EQ(stand->size.z(), 0.5 - 0.0155);
  EXPECT_DOUBLE_EQ(stand->centre.z(), (0.5 - 0.0155) / 2.0);
  EXPECT_DOUBLE_EQ(stand->size.x(), 1.0);
  EXPECT_DOUBLE_EQ(stand->size.y(), 1.0);
  Plate on_floor = m1;
  on_floor.position.z() = on_floor.size.z();
  EXPECT_FALSE(plate_stand(on_floor).has_value());
}

TEST(PlatePoses, AHeldPlateHangsUnderThePlatformAndStaysWhereItIsLetGo) {
  const CellModel& cell = test::cell("romp");
  PlatePoses plates(cell);
  ASSERT_EQ(plates.plates().size(), cell.plates.size());
  for (std::size_t i = 0; i < cell.plates.size(); ++i) {
    EXPECT_TRUE(plates.plates()[i].pose.position.isApprox(cell.plates[i].position - Vec3(0, 0, cell.plates[i].size.z() / 2)));
    EXPECT_FALSE(plates.plates()[i].attached);
  }
  Pose platform;
  platform.position = Vec3(0.3, 1.4, 0.5 + cell.platform_size.z() / 2.0);
  plates.update(1, platform);  // M2 picked
  const double below = cell.platform_size.z() / 2.0 + cell.plates[1].size.z() / 2.0;
  EXPECT_TRUE(plates.plates()[1].attached);
  EXPECT_TRUE(plates.plates()[1].pose.position.isApprox(platform.position - Vec3(0, 0, below)));
  platform.position = Vec3(0.0, 0.0, 2.0);
  platform.rotation = rotation_from_rpy(0.0, 0.0, 0.5);
  plates.update(1, platform);
  EXPECT_TRUE(plates.plates()[1].pose.position.isApprox(Vec3(0.0, 0.0, 2.0 - below)));
  EXPECT_TRUE(plates.plates()[1].pose.rotation.isApprox(platform.rotation));
  EXPECT_FALSE(plates.plates()[0].attached);  // M1 still at rest
  plates.update(-1, platform);                // released
  EXPECT_FALSE(plates.plates()[1].attached);
  EXPECT_TRUE(plates.plates()[1].pose.position.isApprox(Vec3(0.0, 0.0, 2.0 - below)));
  plates.update(0, std::nullopt);             // no platform pose: nothing is held
  EXPECT_FALSE(plates.plates()[0].attached);
}

}  // namespace
}  // namespace cdpr
