#pragma once
// Platform pose X = (p, R) with R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes), and the rotation
// increments R <- exp([dphi]x) R used by every Jacobian of the library.

#include <Eigen/Geometry>

#include "cdpr/model/types.hpp"

namespace cdpr {

struct Pose {
  Vec3 position = Vec3::Zero();          // [m] p, position of the platform centre P in F_b
  Mat3 rotation = Mat3::Identity();      // R, platform frame F_p expressed in F_b

  static Pose identity() { return {}; }
};

// [x]x: the cross-product matrix, skew(a) * b == a.cross(b).
[[nodiscard]] Mat3 skew(const Vec3& a);

// R = Rz(yaw) Ry(pitch) Rx(roll); angles in [rad].
[[nodiscard]] Mat3 rotation_from_rpy(double roll, double pitch, double yaw);
[[nodiscard]] Mat3 rotation_from_rpy(const Vec3& roll_pitch_yaw);

// Inverse of rotation_from_rpy, [rad]; pitch in [-pi/2, pi/2]. At pitch = +-pi/2 roll is set to 0.
[[nodiscard]] Vec3 rpy_from_rotation(const Mat3& rotation);

// exp([phi]x): rotation by |phi| [rad] about phi/|phi| (Rodrigues).
[[nodiscard]] Mat3 rotation_exp(const Vec3& phi);

// log of a rotation: the rotation vector phi with rotation_exp(phi) == rotation, |phi| <= pi.
[[nodiscard]] Vec3 rotation_log(const Mat3& rotation);

// Pose from the CLI/cell convention: x, y, z [m], roll, pitch, yaw [rad].
[[nodiscard]] Pose pose_from_xyz_rpy(const Vec6& xyz_rpy);
// The inverse: x, y, z [m], roll, pitch, yaw [rad].
[[nodiscard]] Vec6 xyz_rpy_from_pose(const Pose& pose);

// X <- X (+) dX with dX = [dp; dphi]: p += dp, R = exp([dphi]x) R.
[[nodiscard]] Pose apply_increment(const Pose& pose, const Vec6& increment);

// The increment dX such that apply_increment(from, dX) == to: [to.p - from.p; log(to.R from.R^T)].
[[nodiscard]] Vec6 pose_difference(const Pose& to, const Pose& from);

}  // namespace cdpr
