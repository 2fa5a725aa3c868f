#pragma once
// The cell loader: a cell file in Protobuf text format (schema idl/proto/cell.proto, message
// cdpr.config.CellFile) is parsed, validated completely and converted into the immutable core
// model cdpr::CellModel. Nothing of Protobuf leaks through this header.
//
// Unit conversions done here, once: PD gains per degree -> per radian, rpm -> rad/s, angles in
// degrees (home pose, angular limits, camera) -> radians, encoder counts per turn -> radians per
// count, inertia of the platform from its box when the file gives a box. Direction vectors are
// normalised; a pulley reference axis is made exactly perpendicular to its swivel axis.
//
// Validation (every problem found is reported, see CellFileError): syntax (line:column), unknown
// fields and enum values, presence of every required field, finite numbers, ranges (positive
// masses, moduli, lengths; 0 <= slack alarm <= t_min < t_max < trip; 0 <= nu < 1; rate in
// (0, 2000] Hz; ...), and consistency (8 cables, distinct exit points and anchors, pulley radius
// against the geometry at the home pose, home pose inside the workspace box, workspace inside the
// frame, torque limit against t_max, outputs distinct, plate ids unique, loads within the payload
// limit, architecture against the available sensors, ...).

#include <filesystem>
#include <string_view>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/runtime/config/cell_file_error.hpp"

namespace cdpr::runtime {

// Reads, validates and converts the cell file at `path`. Messages name the path as given.
// Throws CellFileError.
[[nodiscard]] CellModel load_cell(const std::filesystem::path& path);

// As load_cell, from the text of a cell file; `origin` names it in messages (a file name).
// Throws CellFileError.
[[nodiscard]] CellModel parse_cell_text(std::string_view text, std::string_view origin);

}  // namespace cdpr::runtime
