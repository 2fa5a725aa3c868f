#pragma once
// Rigid-platform dynamics at the reference point P (docs/design/model.md "Dynamics"):
//   W t - I_p vdot - C v + w_e + w_g = 0,  v = [pdot; omega] in F_b,
// with MS = R m s_p, I_P = R I_G R^T - [MS]x[MS]x / m,
//   I_p = [ m I3, -[MS]x ; [MS]x, I_P ],  C v = [ [w]x[w]x MS ; [w]x I_P w ],  w_g = [ m g ; MS x g ].

#include "cdpr/model/cell_model.hpp"

namespace cdpr {

// Per-pose dynamic terms, reused every cycle.
struct PlatformDynamics {
  Mat6 inertia = Mat6::Zero();          // I_p, spatial inertia at P in F_b [kg, kg·m, kg·m^2]
  Vec6 coriolis = Vec6::Zero();         // C v [N, N·m]
  Wrench gravity = Wrench::Zero();      // w_g [N, N·m]
  Vec3 first_moment = Vec3::Zero();     // MS = R m s_p [kg·m]
  Mat3 inertia_at_p = Mat3::Zero();     // I_P [kg·m^2], F_b axes
  double mass = 0.0;                    // [kg]
};

// Fills `out` for the body `body` at `pose` moving with `twist`. Allocation-free.
void compute_platform_dynamics(const MassProperties& body, const Pose& pose, const Twist& twist,
                               PlatformDynamics& out);

// Inverse dynamics: the cable wrench W t [N, N·m] that produces the acceleration `acceleration`
// [m/s^2, rad/s^2] under the external wrench w_e: I_p vdot + C v - w_g - w_e.
[[nodiscard]] Wrench required_cable_wrench(const PlatformDynamics& dynamics,
                                           const Twist& acceleration,
                                           const Wrench& external = Wrench::Zero());

// Forward dynamics: vdot = I_p^-1 (W t + w_e + w_g - C v).
[[nodiscard]] Twist platform_acceleration(const PlatformDynamics& dynamics,
                                          const Wrench& cable_wrench,
                                          const Wrench& external = Wrench::Zero());

// [J] kinetic energy 1/2 v^T I_p v.
[[nodiscard]] double kinetic_energy(const PlatformDynamics& dynamics, const Twist& twist);

// [J] gravitational potential energy -g . (m p + MS), zero at z = 0.
[[nodiscard]] double gravity_potential_energy(const PlatformDynamics& dynamics, const Pose& pose);

// Inertia [kg·m^2] of a uniform solid box of `mass` [kg] and edge lengths `size` [m] at its centre.
[[nodiscard]] Mat3 box_inertia(double mass, const Vec3& size);

// The rigid union of two bodies attached to the platform (both expressed in F_p).
[[nodiscard]] MassProperties combine(const MassProperties& a, const MassProperties& b);

}  // namespace cdpr
