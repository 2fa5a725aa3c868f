#pragma once
// Path segments of the platform: a line or a circular arc (any plane, optionally helical and with
// a radius that varies linearly, for G-code arcs whose radii differ within tolerance) in position,
// the orientation interpolated along the geodesic R(f) = exp([phi f]x) R_0 (phi in F_b), and the
// tool axis interpolated linearly, all driven by one path parameter s in [0, length].
//
// The path parameter is in metres: length = max(L_pos, k_rot |phi|, k_tool |dw|) with
//   k_rot  = max(v_max / w_max, a_max / alpha_max, j_max / zeta_max)   [m/rad]
//   k_tool = v_max / v_tool_max                                      [m/m]
// (AngularScale), so a pure rotation or a pure tool-axis move has a length, and any bound on
// ds/dt, d2s/dt2, d3s/dt3 by the linear limits also bounds the angular and tool-axis rates.

#include <cstdint>

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// Conversion of rotations and tool-axis strokes into path metres (see above).
struct AngularScale {
  double rotation = 1.0;   // [m/rad] k_rot
  double tool_axis = 1.0;  // [m/m] k_tool
  // From the cell's motion limits (angular limits <= 0 are ignored) and tool-axis speed limit.
  [[nodiscard]] static AngularScale from_limits(const MotionLimits& limits,
                                                double tool_speed_limit);
};

// Derivatives of the path with respect to s (not time).
struct PathPoint {
  Vec3 p = Vec3::Zero();       // [m] position
  Vec3 dp = Vec3::Zero();      // [m/m] dp/ds
  Vec3 ddp = Vec3::Zero();     // [1/m] d2p/ds2
  Vec3 dddp = Vec3::Zero();    // [1/m^2] d3p/ds3
  Mat3 R = Mat3::Identity();   // orientation
  Vec3 omega = Vec3::Zero();   // [rad/m] angular rate per path metre, F_b
  Vec3 domega = Vec3::Zero();  // [rad/m^2]
  double w = 0.0;              // [m] tool axis
  double dw = 0.0;             // [m/m]
};

enum class SegmentKind : std::uint8_t { kLine, kArc };

struct PathSegment {
  SegmentKind kind = SegmentKind::kLine;
  Vec3 start = Vec3::Zero();   // [m] position at s = 0
  Vec3 end = Vec3::Zero();     // [m] position at s = length
  // Arc: p = c + r(f) (cos(theta f) e1 + sin(theta f) e2) + h f n, f = s / length.
  Vec3 center = Vec3::Zero();  // [m] c
  Vec3 normal = Vec3::UnitZ(); // n, unit; the arc turns positively about n
  Vec3 e1 = Vec3::UnitX();     // unit, from c towards the start (projected on the plane)
  Vec3 e2 = Vec3::UnitY();     // n x e1
  double radius_start = 0.0;   // [m]
  double radius_end = 0.0;     // [m]
  double sweep = 0.0;          // [rad] theta > 0
  double axial = 0.0;          // [m] h, helical displacement along n
  Mat3 rotation_start = Mat3::Identity();
  Vec3 rotation_vector = Vec3::Zero();  // [rad] phi, F_b: R_end = exp([phi]x) R_start
  double tool_start = 0.0;     // [m]
  double tool_end = 0.0;       // [m]
  double position_length = 0.0;  // [m] arc length of the position curve
  double length = 0.0;           // [m] path-parameter length
  int line = 0;                  // program line (0 = none)
  // An arc fitted from chords (arc_fit.hpp): Trajectory::line_marks[marks_begin, marks_end) give
  // the line of each chord along it; an empty range: `line` throughout.
  int marks_begin = 0;
  int marks_end = 0;
  // Work coordinate frame of the program line (Trajectory::work_frames), -1 = none.
  int frame = -1;

  // Evaluates every derivative at s in [0, length] (clamped).
  void evaluate(double s, PathPoint& out) const;
  // Largest |d2p/ds2| and |d3p/ds3| over the segment [1/m], [1/m^2].
  [[nodiscard]] double max_curvature() const;
  [[nodiscard]] double max_curvature_rate() const;
};

// Builders. `length` is computed from the position, rotation and tool-axis changes with `scale`.
[[nodiscard]] PathSegment make_line(const Vec3& p0, const Vec3& p1, const Mat3& R0, const Mat3& R1,
                                    double w0, double w1, const AngularScale& scale, int line = 0);
// Arc from p0 about the axis (center, normal) turning `sweep` > 0 [rad] positively about normal,
// ending at p1 (its radius and height may differ from p0's: linear interpolation).
[[nodiscard]] PathSegment make_arc(const Vec3& p0, const Vec3& p1, const Vec3& center,
                                   const Vec3& normal, double sweep, const Mat3& R0,
                                   const Mat3& R1, double w0, double w1, const AngularScale& scale,
                                   int line = 0);
// The circle through three non-collinear points: its centre and the unit normal oriented so that
// a → b → c turns positively about it. Returns false (and leaves the outputs) if collinear.
[[nodiscard]] bool circle_through(const Vec3& a, const Vec3& b, const Vec3& c, Vec3& center,
                                  Vec3& normal);

}  // namespace cdpr
