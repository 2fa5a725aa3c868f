#pragma once
// Calibration files (schema idl/proto/cell.proto, message cdpr.config.CalibrationFile): the
// results of the manual calibration (pre-tensions and motor angles at home) and of the friction
// identification, written by `cdpr calibrate` and loaded by the services over the cell file.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/runtime/config/cell_file_error.hpp"

namespace cdpr::runtime {

// The content of a calibration file. An absent vector keeps the cell file's value.
struct CellCalibration {
  std::string cell;                                 // name of the cell it was measured on
  std::string created;                              // ISO 8601 time stamp, informational
  std::string method;                               // how it was measured, informational
  std::optional<CableVector> calibration_tensions;  // [N] t_cal at home, > 0
  std::optional<CableVector> home_motor_angles;     // [rad] q_home
  std::optional<CableVector> coulomb_friction;      // [N·m] F_c per motor, >= 0
  std::optional<CableVector> viscous_friction;      // [N·m·s/rad] F_v per motor, >= 0
};

// Reads and validates a calibration file (lists of 0 or 8 entries, at least one list set, finite
// values in range). Throws CellFileError.
[[nodiscard]] CellCalibration read_calibration(const std::filesystem::path& path);
[[nodiscard]] CellCalibration parse_calibration_text(std::string_view text,
                                                     std::string_view origin);

// Overrides the cell's calibration values with the calibration's. Rejects a calibration of
// another cell and pre-tensions above the cell's trip tension; `origin` names the calibration in
// messages. On error the cell is left unchanged. Throws CellFileError.
void apply_calibration(const CellCalibration& calibration, CellModel& cell,
                       std::string_view origin);

// read_calibration + apply_calibration.
void load_calibration(const std::filesystem::path& path, CellModel& cell);

// The calibration values currently in a cell (all four vectors set).
[[nodiscard]] CellCalibration calibration_of(const CellModel& cell);

// Text of a calibration file; values round-trip exactly through parse_calibration_text.
[[nodiscard]] std::string format_calibration_text(const CellCalibration& calibration);

// Writes the file atomically (temporary file in the same folder, then rename). Validates first.
// Throws CellFileError when the calibration is invalid or the file cannot be written.
void save_calibration(const std::filesystem::path& path, const CellCalibration& calibration);

}  // namespace cdpr::runtime
