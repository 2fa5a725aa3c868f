#pragma once
// Unknowns of the self-calibration (docs/design/calibration.md "Self-calibration"): the exit points A_i, the
// initial cable lengths L_i,0, optionally the platform mass and first moment, and the n poses X_j.
// This header names them ("A3y", "L5", "m", "MSx", "X12.z", "X7.roll"), chooses the fixed exit
// coordinates that define the base frame, and lays the free parameters out in one vector:
//   x = [ free exit coordinates | L_1,0 .. L_8,0 | (m, MSx, MSy, MSz) | X_1 (6) .. X_n (6) ],
// the global block first (it couples every pose), then one 6-block per pose.
// Pose unknowns are increments [dp; dphi] with R <- exp([dphi]x) R (docs/design/model.md "Frames and pose"); at R = I, dphi equals
// the roll / pitch / yaw increments, hence the names X_j.roll/pitch/yaw.

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/model/types.hpp"

namespace cdpr::calibration {

// The cable model of the residual f_ij = l_model(A_i, X_j) - (L_i,0 + dl_ij).
enum class CalibrationModel {
  kM1,  // IGM I, point exit points
  kM2,  // IGM II, swivel pulleys; L_i,0 includes the wrapped arc
  kM3,  // M2 plus the elastic elongation from the measured tensions
};

[[nodiscard]] const char* to_string(CalibrationModel model);  // "m1", "m2", "m3"
// "m1" | "m2" | "m3" (case-insensitive); throws std::invalid_argument naming `field`.
[[nodiscard]] CalibrationModel parse_calibration_model(std::string_view text,
                                                       std::string_view field = "model");
[[nodiscard]] KinematicModel kinematic_model(CalibrationModel model);

// One coordinate of one exit point: cable index 0..7, axis 0..2 (x, y, z).
struct ExitCoordinate {
  int cable = 0;
  int axis = 0;
  friend bool operator==(const ExitCoordinate&, const ExitCoordinate&) = default;
};

[[nodiscard]] std::string to_string(ExitCoordinate coordinate);  // "A2x" for cable index 1, axis 0
// "A2x" (case-insensitive axis); throws std::invalid_argument naming `field` and the value.
[[nodiscard]] ExitCoordinate parse_exit_coordinate(std::string_view text,
                                                   std::string_view field = "fixed");
// Comma-separated list "A2x,A2y,..."; duplicates are rejected.
[[nodiscard]] std::vector<ExitCoordinate> parse_exit_coordinates(std::string_view text,
                                                                 std::string_view field = "fixed");

// The product's default fixed set A2x A2y A2z A3y A3z A7z ("3-2-1" frame): A2 fixes the
// translation; A3 lies along x from A2, so its y and z fix the rotations about z and y; A7 lies
// along y from A2 (6.3 m on ROMP), so its z fixes the rotation about x with a long lever.
// Removes all six rigid-body freedoms to first order (see rigid_body_freedoms_removed).
[[nodiscard]] std::vector<ExitCoordinate> default_fixed_coordinates();

// The seed's fixed set A2x A2y A2z A3x A3z A4z. On ROMP (and on the seed's initial guess) A2 and
// A3 have the same y, so a rotation about the vertical through A2 moves A3 only along y to first
// order: A3x does not constrain it and this set leaves one rigid-body freedom (yaw) that is only
// fixed at second order, and A4z fixes the roll about x with a lever of only 0.31 m.
[[nodiscard]] std::vector<ExitCoordinate> seed_fixed_coordinates();

// Number of the six first-order rigid-body motions of the base frame (3 translations, 3 rotations
// about the origin) that the fixed coordinates remove at the exit points `exit_points`: the rank
// of the 6 x k matrix of the motions' effects on the k fixed coordinates (rotations about the
// centroid of the exit points; singular values below 0.01 min(1, cell radius) count as zero, i.e.
// a lever arm below about 1 % of the cell does not fix a rotation).
// The calibration models M1, M2, M3 are invariant under the motions that do not tilt the swivel
// axes (M1: all 6; M2/M3 with vertical swivel axes: exactly 3 translations + yaw, the roll and pitch
// of the frame are observable through r_p but only weakly), so the fixed set must remove all 6.
[[nodiscard]] int rigid_body_freedoms_removed(const CablePoints& exit_points,
                                              const std::vector<ExitCoordinate>& fixed);

enum class ParameterKind { kExitPoint, kInitialLength, kMass, kFirstMoment, kPosePosition,
                           kPoseOrientation };

// Where each free parameter sits in the unknown vector.
struct ParameterLayout {
  std::vector<ExitCoordinate> free_exit;     // free exit coordinates, in vector order
  std::array<int, 3 * kCableCount> exit_index{};  // [3 cable + axis] -> column, -1 if fixed
  int length_offset = 0;                     // L_1,0 .. L_8,0
  int mass_offset = -1;                      // m, MSx, MSy, MSz, or -1 when known
  int pose_offset = 0;                       // X_1 starts here; X_j at pose_offset + 6 (j - 1)
  int pose_count = 0;
  int global_count = 0;                      // everything before the poses
  int total_count = 0;

  [[nodiscard]] int pose_column(int pose) const { return pose_offset + 6 * pose; }
  // "A3y", "L5", "m", "MSx", "X12.z", "X7.roll" (1-based cable and pose numbers).
  [[nodiscard]] std::string name(int column) const;
  [[nodiscard]] ParameterKind kind(int column) const;
};

// Throws std::invalid_argument for out-of-range or duplicate fixed coordinates.
[[nodiscard]] ParameterLayout make_parameter_layout(const std::vector<ExitCoordinate>& fixed,
                                                    int pose_count, bool estimate_mass);

}  // namespace cdpr::calibration
