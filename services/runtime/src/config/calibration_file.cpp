#include "cdpr/runtime/config/calibration_file.hpp"

#include <string>
#include <utility>

#include "cdpr/proto/cell.pb.h"
#include "field_checker.hpp"
#include "text_format_reader.hpp"

namespace cdpr::runtime {
namespace {

namespace pb = cdpr::config;
using detail::FieldChecker;
using detail::format_number;
using detail::Range;

constexpr std::uint32_t kFormatVersion = 1;

std::optional<CableVector> read_list(FieldChecker& check, std::string_view leaf,
                                     const google::protobuf::RepeatedField<double>& values,
                                     const Range& range) {
  if (values.empty()) return std::nullopt;
  return check.cable_vector(leaf, values, range);
}

void check_values(FieldChecker& check, const CellCalibration& calibration) {
  const auto check_vector = [&](std::string_view leaf, const std::optional<CableVector>& values,
                                const Range& range) {
    if (!values) return;
    for (int i = 0; i < kCableCount; ++i) {
      if (!range.contains((*values)(i))) {
        check.expected(std::string(leaf) + "[" + std::to_string(i) + "]",
                       format_number((*values)(i)), range.describe());
      }
    }
  };
  check_vector("calibration_tensions_n", calibration.calibration_tensions, Range::positive());
  check_vector("home_motor_angles_rad", calibration.home_motor_angles, Range::any());
  check_vector("coulomb_friction_nm", calibration.coulomb_friction, Range::non_negative());
  check_vector("viscous_friction_nm_s_per_rad", calibration.viscous_friction,
               Range::non_negative());
}

void add_list(google::protobuf::RepeatedField<double>* field,
              const std::optional<CableVector>& values) {
  if (!values) return;
  for (int i = 0; i < kCableCount; ++i) field->Add((*values)(i));
}

}  // namespace

CellCalibration parse_calibration_text(std::string_view text, std::string_view origin) {
  pb::CalibrationFile file;
  detail::parse_text_format(text, origin, file);
  FieldChecker check{std::string(origin)};
  if (!file.has_format_version()) {
    check.missing("format_version", "expected 1");
  } else if (file.format_version() != kFormatVersion) {
    check.expected("format_version", std::to_string(file.format_version()),
                   "1 (the calibration-file version this software reads)");
  }
  CellCalibration calibration;
  calibration.cell = check.identifier("cell", file.has_cell(), file.cell(), "_-");
  calibration.created = file.created();
  calibration.method = file.method();
  calibration.calibration_tensions =
      read_list(check, "calibration_tensions_n", file.calibration_tensions_n(), Range::positive());
  calibration.home_motor_angles =
      read_list(check, "home_motor_angles_rad", file.home_motor_angles_rad(), Range::any());
  calibration.coulomb_friction =
      read_list(check, "coulomb_friction_nm", file.coulomb_friction_nm(), Range::non_negative());
  calibration.viscous_friction =
      read_list(check, "viscous_friction_nm_s_per_rad", file.viscous_friction_nm_s_per_rad(),
                Range::non_negative());
  if (file.calibration_tensions_n().empty() && file.home_motor_angles_rad().empty() &&
      file.coulomb_friction_nm().empty() && file.viscous_friction_nm_s_per_rad().empty()) {
    check.fail_file(
        "the file sets no value, expected at least one of calibration_tensions_n, "
        "home_motor_angles_rad, coulomb_friction_nm, viscous_friction_nm_s_per_rad "
        "(8 values each)");
  }
  check.throw_if_failed();
  return calibration;
}

CellCalibration read_calibration(const std::filesystem::path& path) {
  return parse_calibration_text(detail::read_text_file(path), path.string());
}

void apply_calibration(const CellCalibration& calibration, CellModel& cell,
                       std::string_view origin) {
  FieldChecker check{std::string(origin)};
  if (calibration.cell != cell.name) {
    check.fail("cell", " = \"" + calibration.cell + "\" does not match the loaded cell \"" +
                           cell.name + "\", expected a calibration of this cell");
  }
  check_values(check, calibration);
  if (calibration.calibration_tensions) {
    for (int i = 0; i < kCableCount; ++i) {
      const double t = (*calibration.calibration_tensions)(i);
      if (t > cell.tension.trip) {
        check.fail("calibration_tensions_n[" + std::to_string(i) + "]",
                   " = " + format_number(t) +
                       " is above the cell's tension.trip_n = " + format_number(cell.tension.trip));
      }
    }
  }
  check.throw_if_failed();

  if (calibration.calibration_tensions)
    cell.calibration_tensions = *calibration.calibration_tensions;
  if (calibration.home_motor_angles) cell.home_motor_angles = *calibration.home_motor_angles;
  for (std::size_t i = 0; i < cell.drives.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    if (calibration.coulomb_friction)
      cell.drives[i].coulomb_friction = (*calibration.coulomb_friction)(row);
    if (calibration.viscous_friction)
      cell.drives[i].viscous_friction = (*calibration.viscous_friction)(row);
  }
}

void load_calibration(const std::filesystem::path& path, CellModel& cell) {
  apply_calibration(read_calibration(path), cell, path.string());
}

CellCalibration calibration_of(const CellModel& cell) {
  CellCalibration calibration;
  calibration.cell = cell.name;
  calibration.calibration_tensions = cell.calibration_tensions;
  calibration.home_motor_angles = cell.home_motor_angles;
  CableVector coulomb;
  CableVector viscous;
  for (std::size_t i = 0; i < cell.drives.size(); ++i) {
    coulomb(static_cast<Eigen::Index>(i)) = cell.drives[i].coulomb_friction;
    viscous(static_cast<Eigen::Index>(i)) = cell.drives[i].viscous_friction;
  }
  calibration.coulomb_friction = coulomb;
  calibration.viscous_friction = viscous;
  return calibration;
}

std::string format_calibration_text(const CellCalibration& calibration) {
  pb::CalibrationFile file;
  file.set_format_version(kFormatVersion);
  file.set_cell(calibration.cell);
  if (!calibration.created.empty()) file.set_created(calibration.created);
  if (!calibration.method.empty()) file.set_method(calibration.method);
  add_list(file.mutable_calibration_tensions_n(), calibration.calibration_tensions);
  add_list(file.mutable_home_motor_angles_rad(), calibration.home_motor_angles);
  add_list(file.mutable_coulomb_friction_nm(), calibration.coulomb_friction);
  add_list(file.mutable_viscous_friction_nm_s_per_rad(), calibration.viscous_friction);
  return "# proto-file: idl/proto/cell.proto\n"
         "# proto-message: cdpr.config.CalibrationFile\n"
         "# Calibration of cell \"" +
         calibration.cell + "\", cable i at entry i-1.\n" + detail::print_text_format(file);
}

void save_calibration(const std::filesystem::path& path, const CellCalibration& calibration) {
  const std::string text = format_calibration_text(calibration);
  // Validate what would be written, naming the destination.
  (void)parse_calibration_text(text, path.string());
  detail::write_text_file_atomically(path, text);
}

}  // namespace cdpr::runtime
