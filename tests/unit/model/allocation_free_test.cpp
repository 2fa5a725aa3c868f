// The per-cycle functions of the model library run with Eigen's heap allocation forbidden.
// The core libraries are compiled with EIGEN_RUNTIME_NO_MALLOC (services/core/CMakeLists.txt), so
// any Eigen heap allocation inside them aborts the test while the guard is off.
#include <gtest/gtest.h>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cartesian_stiffness.hpp"
#include "cdpr/model/friction_model.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

TEST(ModelLibrary, PerCycleFunctionsDoNotAllocate) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  CartesianStiffness k;
  PlatformDynamics d;
  const Twist v = Twist::Constant(0.1);
  Wrench w;
  CableVector q;
  Eigen::internal::set_is_malloc_allowed(false);
  const GeometryStatus status = compute_cable_geometry(cell, KinematicModel::kPulleys, cell.home, g);
  compute_cartesian_stiffness(cell, g, cell.calibration_tensions, k);
  compute_platform_dynamics(cell.platform, cell.home, v, d);
  w = required_cable_wrench(d, v);
  q = motor_angles_from_lengths(cell, g.length, g.length) + smoothed_friction_torque(cell, q, 0.1) +
      elastic_tensions(cell, g.length, g.length);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(status, GeometryStatus::kOk);
  EXPECT_TRUE(w.allFinite());
}

}  // namespace
}  // namespace cdpr
