#pragma once
// Wrench-feasible workspace (static): the positions P of a grid, at a fixed orientation and load,
// where the cables can hold the platform with tensions inside [t_min, t_max]:
//   exists t : W(X) t = -(w_g + w_e),  t_min <= t <= t_max,
// optionally with one cable removed (broken, zero tension): then 7 cables and a 1-D null space,
// decided exactly by interval intersection (wrench_feasibility.hpp), not by the polygon.
//
// check_pose_feasibility() is the per-pose query for path checks (G-code checker, teleoperation
// clipping): allocation-free given a reused CableGeometry. compute_wrench_feasible_workspace()
// is an offline analysis (allocates its result) and throws std::invalid_argument for bad options.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/tda/wrench_feasibility.hpp"

namespace cdpr {

// Load and limits of a static feasibility check.
struct StaticCheckOptions {
  double t_min = 0.0;                           // [N]
  double t_max = 0.0;                           // [N]
  MassProperties body;                          // total moving body (platform + payload), F_p
  Wrench external = Wrench::Zero();             // [N, N·m] w_e on the platform at P, F_b
  KinematicModel model = KinematicModel::kPoints;
  std::uint32_t active_cables = kAllCables;     // bit i-1 = cable i intact

  // Limits, body and model of the cell (tension.min/max, platform, kinematic_model).
  [[nodiscard]] static StaticCheckOptions from_cell(const CellModel& cell);
};

// -(w_g + w_e): the cable wrench W t that holds `body` at `pose` under `external` [N, N·m].
[[nodiscard]] Wrench static_cable_wrench(const MassProperties& body, const Pose& pose,
                                         const Wrench& external);

// Geometry at `pose` (into `geometry`) and the feasibility decision. A geometry failure (anchor
// inside a sheave, zero-length cable) counts as infeasible with blocking_cables = 0.
[[nodiscard]] FeasibilityStatus check_pose_feasibility(const CellModel& cell, const Pose& pose,
                                                       const StaticCheckOptions& options,
                                                       CableGeometry& geometry,
                                                       FeasibilityResult& result);

struct WorkspaceOptions {
  std::optional<double> t_min;                  // [N] default: cell.tension.min
  std::optional<double> t_max;                  // [N] default: cell.tension.max
  Vec3 orientation_rpy = Vec3::Zero();          // [rad] roll, pitch, yaw of every grid pose
  std::optional<double> mass;                   // [kg] total moving mass; default platform mass
  Wrench external = Wrench::Zero();             // [N, N·m] w_e besides gravity
  double step = 0.1;                            // [m] grid step, > 0
  std::optional<WorkspaceBox> box;              // [m] default: cell.workspace
  int removed_cable = 0;                        // 1..8: broken cable; 0: all intact
  std::optional<KinematicModel> model;          // default: cell.kinematic_model
};

enum class WorkspaceCell : std::uint8_t {
  kInfeasible = 0,
  kFeasible = 1,
  kGeometryFailure = 2,   // IGM failed at this position (counts as not feasible)
};

struct WorkspaceMap {
  Vec3 origin = Vec3::Zero();           // [m] position of grid index (0, 0, 0)
  double step = 0.0;                    // [m]
  std::array<int, 3> size{};            // points along x, y, z
  std::vector<WorkspaceCell> cells;     // index ix + size_x (iy + size_y iz)
  StaticCheckOptions check;             // the resolved check options
  Vec3 orientation_rpy = Vec3::Zero();  // [rad]
  int removed_cable = 0;
  int feasible_count = 0;

  [[nodiscard]] int index(int ix, int iy, int iz) const { return ix + size[0] * (iy + size[1] * iz); }
  [[nodiscard]] Vec3 position(int ix, int iy, int iz) const {
    return origin + step * Vec3(ix, iy, iz);
  }
  [[nodiscard]] WorkspaceCell at(int ix, int iy, int iz) const {
    return cells[static_cast<std::size_t>(index(ix, iy, iz))];
  }
  [[nodiscard]] int total() const { return size[0] * size[1] * size[2]; }
};

// Resolves `options` against the cell (throws std::invalid_argument naming the option, its value
// and the allowed range) and evaluates every grid point of the box.
[[nodiscard]] WorkspaceMap compute_wrench_feasible_workspace(const CellModel& cell,
                                                             const WorkspaceOptions& options);

}  // namespace cdpr
