// Tests of cdpr/runtime/config/calibration_file.hpp: calibration files override the cell's
// pre-tensions, home motor angles and friction; they round-trip exactly through save and load.

#include "cdpr/runtime/config/calibration_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cdpr/runtime/config/cell_loader.hpp"

namespace cdpr::runtime {
namespace {

std::filesystem::path source_dir() { return std::filesystem::path(CDPR_SOURCE_DIR); }

CellModel romp() { return load_cell(source_dir() / "deploy" / "cells" / "romp.textproto"); }

// A fresh folder per test, removed at the end.
class CalibrationFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    folder_ = std::filesystem::temp_directory_path() /
              ("cdpr_config_test_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(folder_);
    std::filesystem::create_directories(folder_);
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(folder_, ignored);
  }
  std::filesystem::path folder_;
};

void expect_rejected(std::string_view text, std::string_view part) {
  try {
    (void)parse_calibration_text(text, "cal.textproto");
    ADD_FAILURE() << "accepted, expected an error containing: " << part;
  } catch (const CellFileError& error) {
    EXPECT_NE(std::string(error.what()).find(part), std::string::npos) << error.what();
  }
}

TEST_F(CalibrationFileTest, RoundTripIsExact) {
  CellCalibration calibration = calibration_of(romp());
  calibration.created = "2024-05-02T10:15:00Z";
  calibration.method = "manual, 1 N·m per motor";
  // Values that need all 17 digits to round-trip.
  for (int i = 0; i < kCableCount; ++i) {
    (*calibration.calibration_tensions)(i) = 400.0 + (i + 1) / 3.0;
    (*calibration.home_motor_angles)(i) = -0.1 * (i + 1) / 7.0;
    (*calibration.coulomb_friction)(i) = 0.2 + 0.01 * i / 3.0;
    (*calibration.viscous_friction)(i) = 0.001 + 0.0001 * i / 7.0;
  }
  const auto path = folder_ / "romp.calibration.textproto";
  save_calibration(path, calibration);
  EXPECT_FALSE(std::filesystem::exists(folder_ / "romp.calibration.textproto.tmp"));

  const CellCalibration read = read_calibration(path);
  EXPECT_EQ(read.cell, "romp");
  EXPECT_EQ(read.created, calibration.created);
  EXPECT_EQ(read.method, calibration.method);
  ASSERT_TRUE(read.calibration_tensions && read.home_motor_angles && read.coulomb_friction &&
              read.viscous_friction);
  EXPECT_EQ(*read.calibration_tensions, *calibration.calibration_tensions);
  EXPECT_EQ(*read.home_motor_angles, *calibration.home_motor_angles);
  EXPECT_EQ(*read.coulomb_friction, *calibration.coulomb_friction);
  EXPECT_EQ(*read.viscous_friction, *calibration.viscous_friction);

  CellModel cell = romp();
  load_calibration(path, cell);
  EXPECT_EQ(cell.calibration_tensions, *calibration.calibration_tensions);
  EXPECT_EQ(cell.home_motor_angles, *calibration.home_motor_angles);
  for (std::size_t i = 0; i < kCableCount; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    EXPECT_EQ(cell.drives[i].coulomb_friction, (*calibration.coulomb_friction)(row));
    EXPECT_EQ(cell.drives[i].viscous_friction, (*calibration.viscous_friction)(row));
  }
  // Saving the loaded cell's calibration gives the same file again.
  const auto again = folder_ / "again.textproto";
  CellCalibration of_cell = calibration_of(cell);
  of_cell.created = calibration.created;
  of_cell.method = calibration.method;
  save_calibration(again, of_cell);
  std::ifstream first(path), second(again);
  const std::string first_text((std::istreambuf_iterator<char>(first)), {});
  const std::string second_text((std::istreambuf_iterator<char>(second)), {});
  EXPECT_EQ(first_text, second_text);
}

TEST_F(CalibrationFileTest, APartialFileKeepsTheOtherValues) {
  CellModel cell = romp();
  const CellModel original = cell;
  load_calibration(source_dir() / "tests" / "data" / "cells" / "calibration_romp.textproto", cell);
  EXPECT_DOUBLE_EQ(cell.calibration_tensions(0), 470.5);
  EXPECT_DOUBLE_EQ(cell.calibration_tensions(4), 519.25);
  EXPECT_DOUBLE_EQ(cell.home_motor_angles(7), -0.08);
  for (std::size_t i = 0; i < kCableCount; ++i) {
    EXPECT_EQ(cell.drives[i].coulomb_friction, original.drives[i].coulomb_friction);
    EXPECT_EQ(cell.drives[i].viscous_friction, original.drives[i].viscous_friction);
  }
}

TEST_F(CalibrationFileTest, ACalibrationOfAnotherCellIsRejectedAndTheCellIsUnchanged) {
  CellModel cell = load_cell(source_dir() / "deploy" / "cells" / "rowc.textproto");
  const CableVector before = cell.calibration_tensions;
  try {
    load_calibration(source_dir() / "tests" / "data" / "cells" / "calibration_romp.textproto",
                     cell);
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("calibration_romp.textproto: cell = \"romp\" does not match the loaded "
                        "cell \"rowc\""),
              std::string::npos)
        << error.what();
  }
  EXPECT_EQ(cell.calibration_tensions, before);
}

TEST_F(CalibrationFileTest, PretensionsAboveTheTripTensionAreRejected) {
  CellModel cell = romp();
  CellCalibration calibration = calibration_of(cell);
  (*calibration.calibration_tensions)(2) = 6000.0;
  try {
    apply_calibration(calibration, cell, "cal.textproto");
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("cal.textproto: calibration_tensions_n[2] = 6000 is above the cell's "
                        "tension.trip_n = 5000"),
              std::string::npos)
        << error.what();
  }
  EXPECT_DOUBLE_EQ(cell.calibration_tensions(2), 513.0);
}

TEST_F(CalibrationFileTest, BadFilesAreRejected) {
  const std::string head = "format_version: 1\ncell: \"romp\"\n";
  expect_rejected(head + "calibration_tensions_n: [1, 2, 3, 4, 5, 6, 7]\n",
                  "cal.textproto: calibration_tensions_n: 7 values given, 8 required");
  expect_rejected(head + "coulomb_friction_nm: [0.1, 0.1, -0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n",
                  "cal.textproto: coulomb_friction_nm[2] = -0.1, expected >= 0");
  expect_rejected(head + "calibration_tensions_n: [1, 2, 3, 4, 5, 6, 7, 0]\n",
                  "cal.textproto: calibration_tensions_n[7] = 0, expected > 0");
  expect_rejected(head, "cal.textproto: the file sets no value");
  expect_rejected("cell: \"romp\"\nhome_motor_angles_rad: [0, 0, 0, 0, 0, 0, 0, 0]\n",
                  "cal.textproto: format_version: missing (required)");
  expect_rejected(head + "home_motor_angles_rad: [0, 0, 0,, 0, 0, 0, 0, 0]\n", "cal.textproto:3:");
}

TEST_F(CalibrationFileTest, SavingAnInvalidCalibrationWritesNothing) {
  CellCalibration calibration = calibration_of(romp());
  (*calibration.viscous_friction)(0) = -1.0;
  const auto path = folder_ / "bad.textproto";
  EXPECT_THROW(save_calibration(path, calibration), CellFileError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST_F(CalibrationFileTest, AnUnwritableDestinationNamesThePath) {
  const auto path = folder_ / "missing_folder" / "cal.textproto";
  try {
    save_calibration(path, calibration_of(romp()));
    ADD_FAILURE() << "accepted";
  } catch (const CellFileError& error) {
    EXPECT_NE(std::string(error.what()).find("cal.textproto: cannot write"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace cdpr::runtime
