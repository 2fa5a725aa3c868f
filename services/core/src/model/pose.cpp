#include "cdpr/model/pose.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(),
       a.z(), 0.0, -a.x(),
       -a.y(), a.x(), 0.0;
  return s;
}

Mat3 rotation_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

Mat3 rotation_from_rpy(const Vec3& roll_pitch_yaw) {
  return rotation_from_rpy(roll_pitch_yaw.x(), roll_pitch_yaw.y(), roll_pitch_yaw.z());
}

Vec3 rpy_from_rotation(const Mat3& r) {
  // R = Rz(g) Ry(b) Rx(a): r20 = -sin b, r21 = cos b sin a, r22 = cos b cos a,
  // r10 = sin g cos b, r00 = cos g cos b.
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double cos_pitch = std::cos(pitch);
  if (std::abs(cos_pitch) < 1e-10) {
    // Gimbal lock: only yaw - roll (or yaw + roll) is defined; take roll = 0.
    const double yaw = std::atan2(-r(0, 1), r(1, 1));
    return {0.0, pitch, yaw};
  }
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

Mat3 rotation_exp(const Vec3& phi) {
  const double angle = phi.norm();
  const Mat3 k = skew(phi);
  if (angle < 1e-8) {
    return Mat3::Identity() + k + 0.5 * k * k;  // second-order series, exact to O(angle^3)
  }
  return Mat3::Identity() + (std::sin(angle) / angle) * k +
         ((1.0 - std::cos(angle)) / (angle * angle)) * k * k;
}

Vec3 rotation_log(const Mat3& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

Pose pose_from_xyz_rpy(const Vec6& xyz_rpy) {
  Pose pose;
  pose.position = xyz_rpy.head<3>();
  pose.rotation = rotation_from_rpy(xyz_rpy.tail<3>());
  return pose;
}

Vec6 xyz_rpy_from_pose(const Pose& pose) {
  Vec6 out;
  out << pose.position, rpy_from_rotation(pose.rotation);
  return out;
}

Pose apply_increment(const Pose& pose, const Vec6& increment) {
  Pose out;
  out.position = pose.position + increment.head<3>();
  out.rotation = rotation_exp(increment.tail<3>()) * pose.rotation;
  return out;
}

Vec6 pose_difference(const Pose& to, const Pose& from) {
  Vec6 d;
  d << to.position - from.position, rotation_log(to.rotation * from.rotation.transpose());
  return d;
}

}  // namespace cdpr
