#include "cdpr/calibration/calibration_parameters.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "calibration_test_cell.hpp"

namespace cdpr::calibration {
namespace {

TEST(CalibrationParameters, NamesRoundTrip) {
  EXPECT_EQ(to_string(ExitCoordinate{1, 0}), "A2x");
  EXPECT_EQ(parse_exit_coordinate("a8Z"), (ExitCoordinate{7, 2}));
  const auto list = parse_exit_coordinates("A2x, A2y,A2z,A3y,A3z,A7z");
  EXPECT_EQ(list, default_fixed_coordinates());
  EXPECT_THROW((void)parse_exit_coordinate("A9x"), std::invalid_argument);
  EXPECT_THROW((void)parse_exit_coordinates("A2x,A2x"), std::invalid_argument);
  EXPECT_EQ(parse_calibration_model("M3"), CalibrationModel::kM3);
  EXPECT_THROW((void)parse_calibration_model("m4"), std::invalid_argument);
}

TEST(CalibrationParameters, LayoutNamesEveryColumn) {
  const auto layout = make_parameter_layout(default_fixed_coordinates(), 30, true);
  EXPECT_EQ(layout.free_exit.size(), 18u);
  EXPECT_EQ(layout.global_count, 18 + 8 + 4);
  EXPECT_EQ(layout.total_count, 30 + 6 * 30);
  EXPECT_EQ(layout.name(0), "A1x");
  EXPECT_EQ(layout.name(layout.length_offset + 4), "L5");
  EXPECT_EQ(layout.name(layout.mass_offset + 3), "MSz");
  EXPECT_EQ(layout.name(layout.pose_column(11) + 2), "X12.z");
  EXPECT_EQ(layout.name(layout.pose_column(6) + 3), "X7.roll");
  EXPECT_EQ(layout.exit_index[3 * 1 + 0], -1);  // A2x fixed
  EXPECT_EQ(layout.kind(layout.pose_column(0) + 5), ParameterKind::kPoseOrientation);
}

TEST(CalibrationParameters, DefaultFixedSetRemovesAllRigidMotionsSeedSetOnlyFive) {
  const CellModel cell = test::romp_cell();
  EXPECT_EQ(rigid_body_freedoms_removed(cell.exit_points, default_fixed_coordinates()), 6);
  // A2 and A3 share y on ROMP: a yaw about A2 moves A3 only along y, A3x does not see it.
  EXPECT_EQ(rigid_body_freedoms_removed(cell.exit_points, seed_fixed_coordinates()), 5);
  // Fixing one whole point only removes the translations.
  EXPECT_EQ(rigid_body_freedoms_removed(cell.exit_points, parse_exit_coordinates("A1x,A1y,A1z")), 3);
}

}  // namespace
}  // namespace cdpr::calibration
