#include "cdpr/plant/static_equilibrium.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr {

namespace {
bool geometry_failed(GeometryStatus status) {
  return status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate;
}
}  // namespace

CableVector home_unstrained_lengths(const CellModel& cell, KinematicModel model) {
  CableGeometry geometry;
  geometry.reset(cell);
  const GeometryStatus status = compute_cable_geometry(cell, model, cell.home, geometry);
  if (geometry_failed(status)) {
    throw std::invalid_argument("cell " + cell.name + ": home pose: inverse geometric model: " +
                                to_string(status));
  }
  return unstrained_lengths(cell, geometry.length, cell.calibration_tensions);
}

CableVector motor_angles_from_unstrained(const CellModel& cell, const CableVector& unstrained,
                                         const CableVector& home_unstrained) {
  return cell.home_motor_angles - (unstrained - home_unstrained).cwiseQuotient(length_per_radian(cell));
}

const char* to_string(EquilibriumStatus status) {
  switch (status) {
    case EquilibriumStatus::kOk: return "ok";
    case EquilibriumStatus::kNotBalanced: return "tensions do not balance the platform";
    case EquilibriumStatus::kNegativeTension: return "negative tension";
    case EquilibriumStatus::kGeometryError: return "inverse geometric model failed";
  }
  return "unknown";
}

EquilibriumStatus equilibrium(const CellModel& cell, KinematicModel model, const Pose& pose,
                              const MassProperties& body, const CableVector& tensions,
                              EquilibriumState& out, const EquilibriumOptions& options) {
  CableGeometry geometry;
  geometry.reset(cell);
  if (geometry_failed(compute_cable_geometry(cell, model, pose, geometry))) {
    return EquilibriumStatus::kGeometryError;
  }
  PlatformDynamics dynamics;
  compute_platform_dynamics(body, pose, Twist::Zero(), dynamics);

  out.pose = pose;
  out.length = geometry.length;
  out.tension = tensions;
  out.unstrained_length = unstrained_lengths(cell, geometry.length, tensions);
  out.motor_angles =
      motor_angles_from_unstrained(cell, out.unstrained_length, home_unstrained_lengths(cell, model));
  out.holding_torque = torques_from_tensions(cell, tensions);
  out.residual = geometry.W * tensions + dynamics.gravity + options.external;

  if ((tensions.array() < 0.0).any()) {
    return EquilibriumStatus::kNegativeTension;
  }
  if (out.residual.head<3>().norm() > options.force_tolerance ||
      out.residual.tail<3>().norm() > options.moment_tolerance) {
    return EquilibriumStatus::kNotBalanced;
  }
  return EquilibriumStatus::kOk;
}

EquilibriumStatus minimum_norm_tensions(const CableGeometry& geometry, const Pose& pose,
                                        const MassProperties& body, const CableVector& reference,
                                        CableVector& tensions, const Wrench& external) {
  PlatformDynamics dynamics;
  compute_platform_dynamics(body, pose, Twist::Zero(), dynamics);
  const WrenchMatrix& W = geometry.W;
  const Wrench deficit = -dynamics.gravity - external - W * reference;
  const Mat6 wwt = W * W.transpose();
  tensions = reference + W.transpose() * wwt.ldlt().solve(deficit);
  return (tensions.array() < 0.0).any() ? EquilibriumStatus::kNegativeTension
                                        : EquilibriumStatus::kOk;
}

}  // namespace cdpr
