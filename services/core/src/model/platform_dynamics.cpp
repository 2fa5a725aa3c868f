#include "cdpr/model/platform_dynamics.hpp"

namespace cdpr {

void compute_platform_dynamics(const MassProperties& body, const Pose& pose, const Twist& twist,
                               PlatformDynamics& out) {
  const double m = body.mass;
  const Mat3& R = pose.rotation;
  const Vec3 ms = R * (m * body.center_of_mass);
  const Mat3 ms_x = skew(ms);
  Mat3 i_p = R * body.inertia_at_com * R.transpose();
  if (m > 0.0) {
    i_p -= ms_x * ms_x / m;
  }
  const Vec3 omega = twist.tail<3>();
  const Mat3 omega_x = skew(omega);

  out.mass = m;
  out.first_moment = ms;
  out.inertia_at_p = i_p;
  out.inertia.topLeftCorner<3, 3>() = m * Mat3::Identity();
  out.inertia.topRightCorner<3, 3>() = -ms_x;
  out.inertia.bottomLeftCorner<3, 3>() = ms_x;
  out.inertia.bottomRightCorner<3, 3>() = i_p;
  out.coriolis.head<3>() = omega_x * (omega_x * ms);
  out.coriolis.tail<3>() = omega_x * (i_p * omega);
  const Vec3 g = CellModel::gravity();
  out.gravity.head<3>() = m * g;
  out.gravity.tail<3>() = ms.cross(g);
}

Wrench required_cable_wrench(const PlatformDynamics& d, const Twist& acceleration,
                             const Wrench& external) {
  return d.inertia * acceleration + d.coriolis - d.gravity - external;
}

Twist platform_acceleration(const PlatformDynamics& d, const Wrench& cable_wrench,
                            const Wrench& external) {
  return d.inertia.ldlt().solve(cable_wrench + external + d.gravity - d.coriolis);
}

double kinetic_energy(const PlatformDynamics& d, const Twist& twist) {
  return 0.5 * twist.dot(d.inertia * twist);
}

double gravity_potential_energy(const PlatformDynamics& d, const Pose& pose) {
  return -CellModel::gravity().dot(d.mass * pose.position + d.first_moment);
}

Mat3 box_inertia(double mass, const Vec3& size) {
  const Vec3 s2 = size.cwiseProduct(size);
  return (mass / 12.0) * Vec3(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y()).asDiagonal();
}

MassProperties combine(const MassProperties& a, const MassProperties& b) {
  MassProperties out;
  out.mass = a.mass + b.mass;
  if (!(out.mass > 0.0)) {
    return out;
  }
  out.center_of_mass = (a.mass * a.center_of_mass + b.mass * b.center_of_mass) / out.mass;
  // Parallel-axis theorem: I_c = I_G + m ([d]x^T [d]x) with d from the new centre.
  const auto shifted = [&](const MassProperties& body) {
    const Mat3 d = skew(body.center_of_mass - out.center_of_mass);
    return Mat3(body.inertia_at_com - body.mass * d * d);
  };
  out.inertia_at_com = shifted(a) + shifted(b);
  return out;
}

}  // namespace cdpr
