#pragma once
// Shared helpers of the tda unit tests: the ROWC test path and static wrenches.

#include <vector>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/tda/tension_distributor.hpp"
#include "cdpr/tda/wrench_feasible_workspace.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::tda_test {

// ROWC test path (docs/design/cells.md "Test trajectories"): x 0.8 -> 2.2 at y 0.35, z 0.59, zero orientation.
inline Pose rowc_path_pose(double x) {
  Pose p;
  p.position = Vec3(x, 0.35, 0.59);
  return p;
}

// The wrench the cables apply to hold `cell`'s platform under the external wrench w_e.
inline Wrench holding_wrench(const CellModel& cell, const Pose& pose, const Wrench& w_e) {
  return static_cable_wrench(cell.platform, pose, w_e);
}

inline Wrench jet_reaction() {  // [N] the water jet's 30 N along +y (docs/design/cells.md "ROWC")
  Wrench w = Wrench::Zero();
  w(1) = 30.0;
  return w;
}

// Input for ROWC at `pose` with geometry filled in `geometry`.
inline TdaInput rowc_input(const CellModel& cell, const Pose& pose, CableGeometry& geometry,
                           const Wrench& w_e, TdaMethod method, double t_max = 150.0) {
  geometry.reset(cell);
  (void)compute_cable_geometry(cell, cell.kinematic_model, pose, geometry);
  TdaInput in = make_tda_input(cell, geometry, holding_wrench(cell, pose, w_e));
  in.t_max.setConstant(t_max);
  in.settings.method = method;
  in.settings.probe_wrench = jet_reaction();
  in.settings.disturbance_direction = Vec3::UnitY();
  return in;
}

inline void expect_valid_distribution(const TdaInput& in, const TdaResult& out) {
  ASSERT_TRUE(out.feasible);
  const double residual = (in.W * out.tensions - in.wrench).norm();
  EXPECT_LE(residual, 1e-9 * in.wrench.norm());
  const double tol = 1e-9 * in.t_max.maxCoeff();
  for (int i = 0; i < kCableCount; ++i) {
    EXPECT_GE(out.tensions(i), in.t_min(i) - tol) << "cable " << i + 1;
    EXPECT_LE(out.tensions(i), in.t_max(i) + tol) << "cable " << i + 1;
  }
}

}  // namespace cdpr::tda_test
