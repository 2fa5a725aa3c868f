#include "cdpr/model/cartesian_stiffness.hpp"

#include "cdpr/model/cable_elasticity.hpp"

namespace cdpr {

void compute_cartesian_stiffness(const CellModel& cell, const CableGeometry& g,
                                 const CableVector& tensions, CartesianStiffness& out) {
  out.k = cable_stiffnesses(cell, g.length, tensions);
  out.K_p.noalias() = g.W * out.k.asDiagonal() * g.W.transpose();
  out.K_a.setZero();
  for (int i = 0; i < kCableCount; ++i) {
    const Vec3 e = g.direction.col(i);
    const Vec3 b = g.anchor_offset.col(i);
    Mat3 q;
    if (g.model == KinematicModel::kPoints) {
      q = (Mat3::Identity() - e * e.transpose()) / g.straight_length(i);
    } else {
      const Vec3& z = cell.pulleys[static_cast<std::size_t>(i)].swivel_axis;
      const Vec3 n = z.cross(Vec3(g.sheave_axis.col(i))).normalized();  // sheave-plane normal
      const Vec3 f = n.cross(e);                                          // in-plane, normal to e
      q = f * f.transpose() / g.straight_length(i) +
          g.inverse_swivel_lever(i) * (n * n.transpose());
    }
    const Mat3 b_x = skew(b);
    const Mat3 e_x = skew(e);
    const double t = tensions(i);
    out.K_a.topLeftCorner<3, 3>() += t * q;
    out.K_a.topRightCorner<3, 3>() -= t * q * b_x;
    out.K_a.bottomLeftCorner<3, 3>() += t * b_x * q;
    out.K_a.bottomRightCorner<3, 3>() -= t * (e_x + b_x * q) * b_x;
  }
  out.K = out.K_p + out.K_a;
}

}  // namespace cdpr
