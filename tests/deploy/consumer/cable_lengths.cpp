// cable_lengths: the inverse geometric model of cdpr::core on a cube frame, checked against the
// lengths worked out by hand. Prints PASS and the lengths, exit 0; FAIL and exit 1 otherwise.
//
// Frame: exit points A_i at the corners of a 4 m cube centred on the origin, the platform's
// anchors pB_i at the corners of a 0.4 m cube; platform at the centre, unrotated: every cable
// runs along a body diagonal, l = sqrt(3) * (2 - 0.2) m.

#include <cmath>
#include <cstdio>

#include "cdpr/model/cable_geometry.hpp"

int main() {
  cdpr::CellModel cell;
  cell.name = "cube";
  for (int i = 0; i < cdpr::kCableCount; ++i) {
    const cdpr::Vec3 corner{(i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0};
    cell.exit_points.col(i) = 2.0 * corner;       // [m] A_i in F_b
    cell.anchors_platform.col(i) = 0.2 * corner;  // [m] pB_i in F_p
  }
  cdpr::CableGeometry geometry;
  geometry.reset(cell);
  const cdpr::GeometryStatus status =
      cdpr::compute_cable_geometry(cell, cdpr::KinematicModel::kPoints, cdpr::Pose::identity(), geometry);
  const double expected = std::sqrt(3.0) * 1.8;  // [m]
  bool ok = status == cdpr::GeometryStatus::kOk;
  for (int i = 0; i < cdpr::kCableCount; ++i) {
    std::printf("l%d = %.6f m\n", i + 1, geometry.length(i));
    ok = ok && std::abs(geometry.length(i) - expected) < 1e-12;
  }
  std::printf("%s: %s, expected %.6f m per cable\n", ok ? "PASS" : "FAIL", cdpr::to_string(status), expected);
  return ok ? 0 : 1;
}
