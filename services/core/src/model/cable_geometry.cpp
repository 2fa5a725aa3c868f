#include "cdpr/model/cable_geometry.hpp"

#include <cmath>
#include <numbers>

namespace cdpr {

void CableGeometry::reset(const CellModel& cell) {
  for (int i = 0; i < kCableCount; ++i) {
    sheave_axis.col(i) = cell.pulleys[static_cast<std::size_t>(i)].reference_axis;
  }
  singular_cables = 0;
}

namespace {

// Column i of W from the direction and the platform-side lever arm.
void set_wrench_column(CableGeometry& g, int i) {
  const Vec3 e = g.direction.col(i);
  g.W.block<3, 1>(0, i) = e;
  g.W.block<3, 1>(3, i) = g.anchor_offset.col(i).cross(e);
}

GeometryStatus point_cable(const CellModel& cell, CableGeometry& g, int i) {
  const Vec3 a = cell.exit_points.col(i);
  const Vec3 l_vec = a - g.anchor.col(i);
  const double l = l_vec.norm();
  if (!(l > 1e-12)) {
    return GeometryStatus::kDegenerate;
  }
  g.length(i) = l;
  g.straight_length(i) = l;
  g.wrap_angle(i) = 0.0;
  g.swivel_angle(i) = 0.0;
  g.inverse_swivel_lever(i) = 1.0 / l;
  g.direction.col(i) = l_vec / l;
  g.exit.col(i) = a;
  g.sheave_center.col(i) = a;
  set_wrench_column(g, i);
  return GeometryStatus::kOk;
}

GeometryStatus pulley_cable(const CellModel& cell, CableGeometry& g, int i) {
  const PulleyParameters& pulley = cell.pulleys[static_cast<std::size_t>(i)];
  const double r = pulley.radius;
  const Vec3& z = pulley.swivel_axis;
  const Vec3 a = cell.exit_points.col(i);
  const Vec3 b = g.anchor.col(i);

  // 1. Sheave plane: contains z_i and B_i.
  const Vec3 d = b - a;
  const Vec3 h = d - d.dot(z) * z;
  const double h_norm = h.norm();
  GeometryStatus status = GeometryStatus::kOk;
  Vec3 x;
  if (h_norm > 1e-9) {
    x = h / h_norm;
    g.sheave_axis.col(i) = x;
  } else {
    x = g.sheave_axis.col(i);  // singular: keep the previous sheave plane
    g.singular_cables |= (1u << i);
    status = GeometryStatus::kSwivelSingular;
  }
  const Vec3 x_ref = pulley.reference_axis;
  const Vec3 y_ref = z.cross(x_ref);
  g.swivel_angle(i) = std::atan2(x.dot(y_ref), x.dot(x_ref));

  // 2. Sheave centre and the anchor in the sheave plane.
  const Vec3 o = a + r * x;
  const Vec3 bo = b - o;
  const double beta_x = bo.dot(x);
  const double beta_z = bo.dot(z);
  const double dist2 = beta_x * beta_x + beta_z * beta_z;
  const double dist = std::sqrt(dist2);
  if (!(dist > r)) {
    return GeometryStatus::kInsideSheave;
  }

  // 3. Tangent point at psi = atan2(beta_z, beta_x) + acos(r / D), without evaluating the angles:
  //    cos/sin of the two terms are beta_x/D, beta_z/D and r/D, l_c/D.
  const double l_c = std::sqrt(dist2 - r * r);
  if (!(l_c > 1e-12)) {
    return GeometryStatus::kDegenerate;
  }
  const double cos_psi = (beta_x * r - beta_z * l_c) / dist2;
  const double sin_psi = (beta_z * r + beta_x * l_c) / dist2;
  const Vec3 tangent = o + r * (cos_psi * x + sin_psi * z);

  // 4. Lengths. The cable runs along z_i at A_i (sheave angle pi) and wraps with decreasing angle
  //    down to psi.
  const double wrap = std::numbers::pi - std::atan2(sin_psi, cos_psi);
  g.wrap_angle(i) = wrap;
  g.straight_length(i) = l_c;
  g.length(i) = l_c + r * wrap;

  // 5. Direction at the platform.
  const Vec3 e = (tangent - b) / l_c;
  g.direction.col(i) = e;
  g.exit.col(i) = tangent;
  g.sheave_center.col(i) = o;
  // Out-of-plane lever: a displacement of B_i normal to the sheave plane swivels the plane about
  // z_i by delta / |h|, which rotates e_i by (e_i . x_i) delta / |h|.
  g.inverse_swivel_lever(i) = h_norm > 1e-9 ? -e.dot(x) / h_norm : 0.0;
  set_wrench_column(g, i);
  return status;
}

}  // namespace

GeometryStatus compute_cable_geometry(const CellModel& cell, KinematicModel model, const Pose& pose,
                                      CableGeometry& g) {
  g.model = model;
  g.singular_cables = 0;
  g.anchor_offset.noalias() = pose.rotation * cell.anchors_platform;
  g.anchor = g.anchor_offset.colwise() + pose.position;
  GeometryStatus worst = GeometryStatus::kOk;
  for (int i = 0; i < kCableCount; ++i) {
    const GeometryStatus s =
        model == KinematicModel::kPoints ? point_cable(cell, g, i) : pulley_cable(cell, g, i);
    if (s == GeometryStatus::kInsideSheave || s == GeometryStatus::kDegenerate) {
      return s;
    }
    if (s != GeometryStatus::kOk) {
      worst = s;
    }
  }
  return worst;
}

CableVector cable_speeds(const CableGeometry& geometry, const Twist& twist) {
  return -geometry.W.transpose() * twist;
}

const char* to_string(GeometryStatus status) {
  switch (status) {
    case GeometryStatus::kOk: return "ok";
    case GeometryStatus::kSwivelSingular: return "cable on its swivel axis (previous sheave plane kept)";
    case GeometryStatus::kInsideSheave: return "anchor inside the sheave radius";
    case GeometryStatus::kDegenerate: return "zero cable length";
  }
  return "unknown";
}

}  // namespace cdpr
