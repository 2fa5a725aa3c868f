#include "cdpr/tda/wrench_feasible_workspace.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cdpr/model/platform_dynamics.hpp"

namespace cdpr {

StaticCheckOptions StaticCheckOptions::from_cell(const CellModel& cell) {
  StaticCheckOptions o;
  o.t_min = cell.tension.min;
  o.t_max = cell.tension.max;
  o.body = cell.platform;
  o.model = cell.kinematic_model;
  return o;
}

Wrench static_cable_wrench(const MassProperties& body, const Pose& pose, const Wrench& external) {
  PlatformDynamics dynamics;
  compute_platform_dynamics(body, pose, Twist::Zero(), dynamics);
  return required_cable_wrench(dynamics, Twist::Zero(), external);
}

FeasibilityStatus check_pose_feasibility(const CellModel& cell, const Pose& pose,
                                         const StaticCheckOptions& options,
                                         CableGeometry& geometry, FeasibilityResult& result) {
  result = FeasibilityResult{};
  const GeometryStatus gs = compute_cable_geometry(cell, options.model, pose, geometry);
  if (gs == GeometryStatus::kInsideSheave || gs == GeometryStatus::kDegenerate) {
    return FeasibilityStatus::kInfeasible;
  }
  const Wrench w = static_cable_wrench(options.body, pose, options.external);
  return check_wrench_feasibility(geometry.W, w, CableVector::Constant(options.t_min),
                                  CableVector::Constant(options.t_max), result,
                                  options.active_cables);
}

namespace {
template <typename T>
[[noreturn]] void bad_option(const char* name, const T& value, const char* range) {
  std::ostringstream s;
  s << "workspace: " << name << " = " << value << ", expected " << range;
  throw std::invalid_argument(s.str());
}
}  // namespace

WorkspaceMap compute_wrench_feasible_workspace(const CellModel& cell,
                                               const WorkspaceOptions& options) {
  WorkspaceMap map;
  StaticCheckOptions check = StaticCheckOptions::from_cell(cell);
  if (options.t_min) check.t_min = *options.t_min;
  if (options.t_max) check.t_max = *options.t_max;
  if (!std::isfinite(check.t_min) || check.t_min < 0.0) bad_option("t_min", check.t_min, ">= 0 N");
  if (!std::isfinite(check.t_max) || check.t_max < check.t_min) {
    bad_option("t_max", check.t_max, ">= t_min");
  }
  if (options.mass) {
    if (!std::isfinite(*options.mass) || *options.mass < 0.0) bad_option("mass", *options.mass, ">= 0 kg");
    // Scale the inertia with the mass; the centre of mass stays the platform's.
    const double m0 = cell.platform.mass;
    check.body.mass = *options.mass;
    if (m0 > 0.0) check.body.inertia_at_com = cell.platform.inertia_at_com * (*options.mass / m0);
  }
  check.external = options.external;
  if (!options.external.allFinite()) bad_option("external wrench", "non-finite", "finite values");
  if (options.model) check.model = *options.model;
  if (options.removed_cable < 0 || options.removed_cable > kCableCount) {
    bad_option("removed_cable", options.removed_cable, "0 (none) or 1..8");
  }
  check.active_cables = without_cable(options.removed_cable);
  if (!(options.step > 0.0) || !std::isfinite(options.step)) bad_option("step", options.step, "> 0 m");
  const WorkspaceBox box = options.box ? *options.box : cell.workspace;
  if (!(box.max.array() >= box.min.array()).all()) {
    bad_option("box", "max < min", "max >= min on every axis");
  }
  const Vec3 extent = box.max - box.min;
  for (int k = 0; k < 3; ++k) {
    const double n = std::floor(extent(k) / options.step + 1e-9) + 1.0;
    if (n > 2000.0) bad_option("step", options.step, "at most 2000 points per axis");
    map.size[static_cast<std::size_t>(k)] = static_cast<int>(n);
  }
  if (static_cast<double>(map.size[0]) * map.size[1] * map.size[2] > 2e7) {
    bad_option("step", options.step, "at most 2e7 grid points");
  }
  map.origin = box.min;
  map.step = options.step;
  map.check = check;
  map.orientation_rpy = options.orientation_rpy;
  map.removed_cable = options.removed_cable;
  map.cells.assign(static_cast<std::size_t>(map.total()), WorkspaceCell::kInfeasible);
  CableGeometry geometry;
  geometry.reset(cell);
  FeasibilityResult result;
  Pose pose;
  pose.rotation = rotation_from_rpy(options.orientation_rpy);
  for (int iz = 0; iz < map.size[2]; ++iz) {
    for (int iy = 0; iy < map.size[1]; ++iy) {
      geometry.reset(cell);
      for (int ix = 0; ix < map.size[0]; ++ix) {
        pose.position = map.position(ix, iy, iz);
        const GeometryStatus gs = compute_cable_geometry(cell, check.model, pose, geometry);
        WorkspaceCell value = WorkspaceCell::kInfeasible;
        if (gs == GeometryStatus::kInsideSheave || gs == GeometryStatus::kDegenerate) {
          value = WorkspaceCell::kGeometryFailure;
        } else {
          const Wrench w = static_cable_wrench(check.body, pose, check.external);
          if (check_wrench_feasibility(geometry.W, w, CableVector::Constant(check.t_min),
                                       CableVector::Constant(check.t_max), result,
                                       check.active_cables) == FeasibilityStatus::kFeasible) {
            value = WorkspaceCell::kFeasible;
            ++map.feasible_count;
          }
        }
        map.cells[static_cast<std::size_t>(map.index(ix, iy, iz))] = value;
      }
    }
  }
  return map;
}

}  // namespace cdpr
