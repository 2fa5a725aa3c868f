#include "cdpr/model/platform_dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

MassProperties offset_body() {
  MassProperties body;
  body.mass = 615.0;
  body.center_of_mass = Vec3(0.09, 0.01, -0.2);
  body.inertia_at_com = box_inertia(615.0, Vec3(1.5, 1.5, 1.0));
  return body;
}

TEST(PlatformDynamics, InverseAndForwardDynamicsAreInverse) {
  const MassProperties body = offset_body();
  const Pose pose = pose_from_xyz_rpy((Vec6() << 0.1, -0.3, 1.2, 0.1, -0.05, 0.2).finished());
  const Twist v = (Twist() << 0.3, -0.1, 0.2, 0.4, -0.2, 0.3).finished();
  const Twist a = (Twist() << 0.5, 0.2, -0.1, 0.3, 0.1, -0.6).finished();
  const Wrench we = (Wrench() << 10.0, -20.0, 5.0, 1.0, 2.0, -3.0).finished();
  PlatformDynamics d;
  compute_platform_dynamics(body, pose, v, d);
  const Wrench w = required_cable_wrench(d, a, we);
  EXPECT_TRUE(platform_acceleration(d, w, we).isApprox(a, 1e-10));
}

TEST(PlatformDynamics, MatchesNewtonEulerAtTheCentreOfMass) {
  // Independent derivation: F = m a_G, M_G = I_G alpha + w x I_G w, then move the moment to P.
  const MassProperties body = offset_body();
  const Pose pose = pose_from_xyz_rpy((Vec6() << 0.1, -0.3, 1.2, 0.2, 0.1, -0.3).finished());
  const Twist v = (Twist() << 0.3, -0.1, 0.2, 0.4, -0.2, 0.3).finished();
  const Twist a = (Twist() << 0.5, 0.2, -0.1, 0.3, 0.1, -0.6).finished();
  PlatformDynamics d;
  compute_platform_dynamics(body, pose, v, d);
  const Vec3 c = pose.rotation * body.center_of_mass;
  const Vec3 w = v.tail<3>(), alpha = a.tail<3>();
  const Vec3 a_g = a.head<3>() + alpha.cross(c) + w.cross(w.cross(c));
  const Mat3 i_g = pose.rotation * body.inertia_at_com * pose.rotation.transpose();
  const Vec3 g = CellModel::gravity();
  const Vec3 force = body.mass * a_g - body.mass * g;           // cables must supply this
  const Vec3 moment_g = i_g * alpha + w.cross(i_g * w);
  // Gravity acts at G, so the cable moment about G is moment_g; at P it is M_G + c x F_cables.
  Wrench expected;
  expected << force, moment_g + c.cross(force);
  const Wrench got = required_cable_wrench(d, a);
  EXPECT_TRUE(got.isApprox(expected, 1e-10)) << got.transpose() << "\n" << expected.transpose();
}

TEST(PlatformDynamics, CombineKeepsMassCentreAndParallelAxisInertia) {
  MassProperties a;
  a.mass = 366.0;
  a.inertia_at_com = box_inertia(366.0, Vec3(1.5, 1.5, 1.0));
  MassProperties b;
  b.mass = 249.0;
  b.center_of_mass = Vec3(0.2223, 0.0247, -0.51);
  b.inertia_at_com = box_inertia(249.0, Vec3(1.2, 1.0, 0.026));
  const MassProperties c = combine(a, b);
  EXPECT_DOUBLE_EQ(c.mass, 615.0);
  EXPECT_NEAR(c.center_of_mass.x(), 0.09, 1e-3);
  EXPECT_NEAR(c.center_of_mass.y(), 0.01, 1e-3);
  // Dynamics of the union equal the sum of the parts' dynamics.
  const Pose pose = pose_from_xyz_rpy((Vec6() << 0.0, 0.0, 1.0, 0.1, 0.2, 0.3).finished());
  const Twist v = (Twist() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).finished();
  PlatformDynamics da, db, dc;
  compute_platform_dynamics(a, pose, v, da);
  compute_platform_dynamics(b, pose, v, db);
  compute_platform_dynamics(c, pose, v, dc);
  EXPECT_TRUE(dc.inertia.isApprox(da.inertia + db.inertia, 1e-10));
  EXPECT_TRUE(dc.coriolis.isApprox(da.coriolis + db.coriolis, 1e-10));
  EXPECT_TRUE(dc.gravity.isApprox(da.gravity + db.gravity, 1e-10));
}

// A free-floating platform held by elastic cables with locked winches: no damping, no motors.
struct FloatingPlatform {
  const CellModel& cell;
  KinematicModel model;
  MassProperties body;
  CableVector unstrained;

  struct State {
    Vec3 p;
    Eigen::Quaterniond q;
    Twist v;
  };

  Pose pose(const State& s) const {
    Pose x;
    x.position = s.p;
    x.rotation = s.q.normalized().toRotationMatrix();
    return x;
  }

  // Time derivative (pdot, qdot, vdot).
  void derivative(const State& s, Vec3& pdot, Eigen::Vector4d& qdot, Twist& vdot) const {
    CableGeometry g;
    g.reset(cell);
    EXPECT_EQ(compute_cable_geometry(cell, model, pose(s), g), GeometryStatus::kOk);
    const CableVector t = elastic_tensions(cell, g.length, unstrained);
    PlatformDynamics d;
    compute_platform_dynamics(body, pose(s), s.v, d);
    vdot = platform_acceleration(d, g.W * t);
    pdot = s.v.head<3>();
    const Eigen::Quaterniond w(0.0, s.v(3), s.v(4), s.v(5));
    qdot = 0.5 * (w * s.q).coeffs();
  }

  double energy(const State& s) const {
    CableGeometry g;
    g.reset(cell);
    EXPECT_EQ(compute_cable_geometry(cell, model, pose(s), g), GeometryStatus::kOk);
    PlatformDynamics d;
    compute_platform_dynamics(body, pose(s), s.v, d);
    double elastic = 0.0;
    for (int i = 0; i < kCableCount; ++i) {
      const double stretch = g.length(i) + cell.cables[static_cast<std::size_t>(i)].dead_length - unstrained(i);
      if (stretch > 0.0) {
        elastic += 0.5 * cell.cables[static_cast<std::size_t>(i)].axial_stiffness() / unstrained(i) * stretch * stretch;
      }
    }
    return kinetic_energy(d, s.v) + gravity_potential_energy(d, pose(s)) + elastic;
  }

  State rk4(const State& s, double dt) const {
    const auto add = [](const State& x, const Vec3& dp, const Eigen::Vector4d& dq, const Twist& dv, double h) {
      State y = x;
      y.p += h * dp;
      y.q.coeffs() += h * dq;
      y.v += h * dv;
      return y;
    };
    Vec3 p1, p2, p3, p4;
    Eigen::Vector4d q1, q2, q3, q4;
    Twist v1, v2, v3, v4;
    derivative(s, p1, q1, v1);
    derivative(add(s, p1, q1, v1, dt / 2), p2, q2, v2);
    derivative(add(s, p2, q2, v2, dt / 2), p3, q3, v3);
    derivative(add(s, p3, q3, v3, dt), p4, q4, v4);
    State out = s;
    out.p += dt / 6 * (p1 + 2 * p2 + 2 * p3 + p4);
    out.q.coeffs() += dt / 6 * (q1 + 2 * q2 + 2 * q3 + q4);
    out.q.normalize();
    out.v += dt / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
    return out;
  }
};

class EnergyOnCell : public ::testing::TestWithParam<std::tuple<const char*, KinematicModel>> {};

TEST_P(EnergyOnCell, FreeFloatingPlatformOnElasticCablesConservesEnergy) {
  const CellModel& cell = test::cell(std::get<0>(GetParam()));
  FloatingPlatform sys{cell, std::get<1>(GetParam()), cell.platform, {}};
  sys.body.center_of_mass = Vec3(0.02, -0.01, -0.05);  // off-centre to exercise every term
  // Stretch the cables to a mid-band tension at a pose off the equilibrium, then let go with a twist.
  FloatingPlatform::State s;
  s.p = cell.home.position + Vec3(0.02, -0.01, 0.01);
  s.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Vec3(1, 2, 3).normalized()));
  s.v << 0.01, 0.02, -0.01, 0.02, -0.01, 0.03;
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, sys.model, sys.pose(s), g), GeometryStatus::kOk);
  sys.unstrained = unstrained_lengths(cell, g.length,
                                      CableVector::Constant(0.5 * (cell.tension.min + cell.tension.max)));
  const double e0 = sys.energy(s);
  double max_kinetic = 0.0, max_drift = 0.0;
  const double dt = 2e-5;
  for (int step = 0; step < 10000; ++step) {  // 0.2 s: several periods of the stiffest mode
    s = sys.rk4(s, dt);
    PlatformDynamics d;
    compute_platform_dynamics(sys.body, sys.pose(s), s.v, d);
    max_kinetic = std::max(max_kinetic, kinetic_energy(d, s.v));
    max_drift = std::max(max_drift, std::abs(sys.energy(s) - e0));
  }
  ASSERT_GT(max_kinetic, 1e-3);  // [J] the platform really moved
  EXPECT_LT(max_drift, 1e-6 * max_kinetic) << "drift " << max_drift << " J, max kinetic " << max_kinetic;
}

INSTANTIATE_TEST_SUITE_P(BothCells, EnergyOnCell,
                         ::testing::Values(std::make_tuple("romp", KinematicModel::kPulleys),
                                           std::make_tuple("rowc", KinematicModel::kPoints)));

TEST(PlatformDynamics, RompHomePreTensionsAreConsistentWithGravity) {
  // At home the platform rests on mechanical stops while the small calibration torque straightens
  // the cables (docs/design/calibration.md "Manual calibration"): the cables must not lift it, the stops carry the rest of the weight,
  // and the horizontal forces and moments of the pre-tensions nearly cancel.
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, cell.home, g), GeometryStatus::kOk);
  const Wrench w = g.W * cell.calibration_tensions;
  PlatformDynamics d;
  compute_platform_dynamics(cell.platform, cell.home, Twist::Zero(), d);
  const double weight = -d.gravity(2);
  EXPECT_GT(w(2), 0.0);
  EXPECT_LT(w(2), weight);                              // not lifted: the stops push up
  EXPECT_GT(w(2), 0.5 * weight);                        // but the cables carry most of it
  EXPECT_LT(w.head<2>().norm(), 0.1 * w(2));            // horizontal force nearly balanced
  EXPECT_LT(w.tail<3>().norm(), 0.1 * w(2) * 1.0);      // [N·m] moments small against weight x 1 m
}

}  // namespace
}  // namespace cdpr
