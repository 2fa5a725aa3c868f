#include "cdpr/calibration/calibration_data.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "calibration_test_cell.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"

namespace cdpr::calibration {
namespace {

std::string message_of(const SelfCalibrationData& data, CalibrationModel model = CalibrationModel::kM2,
                       bool tensions = false) {
  try {
    validate(data, model, tensions, false);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

SelfCalibrationData good_data() {
  CalibrationSimulationOptions so;
  so.include_tensions = false;
  return simulate_self_calibration(test::romp_cell(), so);
}

TEST(CalibrationData, SimulatedSeedProtocolIsValid) {
  EXPECT_EQ(message_of(good_data()), "");
  EXPECT_EQ(minimum_pose_count(6, false, false), 13);
  EXPECT_EQ(minimum_pose_count(6, true, false), 4);
}

TEST(CalibrationData, RejectionsNameTheField) {
  auto nan = good_data();
  nan.poses[4].delta_lengths(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message_of(nan).find("poses[4].delta_lengths[2] = nan"), std::string::npos) << message_of(nan);

  auto few = good_data();
  few.poses.resize(12);
  few.initial.poses.resize(12);
  few.truth->poses.resize(12);
  EXPECT_NE(message_of(few).find("at least 13"), std::string::npos) << message_of(few);

  auto sizes = good_data();
  sizes.initial.poses.pop_back();
  EXPECT_NE(message_of(sizes).find("initial.poses: 29 entries, expected 30"), std::string::npos);

  EXPECT_NE(message_of(good_data(), CalibrationModel::kM3).find("poses[0].tensions: missing"),
            std::string::npos);

  auto bad_exit = good_data();
  bad_exit.initial.exit_points(1, 3) = std::numeric_limits<double>::infinity();
  EXPECT_NE(message_of(bad_exit).find("initial.exit_points[3][1] = inf"), std::string::npos)
      << message_of(bad_exit);

  auto length = good_data();
  length.initial.initial_lengths(5) = -1.0;
  EXPECT_NE(message_of(length).find("initial.initial_lengths[5]"), std::string::npos);
}

TEST(CalibrationData, GeometryErrorsAreZeroAgainstItself) {
  const auto data = good_data();
  const auto e = geometry_errors(*data.truth, *data.truth);
  EXPECT_EQ(e.max_exit_point_error, 0.0);
  EXPECT_EQ(e.max_pose_position_error, 0.0);
}

}  // namespace
}  // namespace cdpr::calibration
