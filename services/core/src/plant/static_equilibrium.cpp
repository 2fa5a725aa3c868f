#include "cdpr/plant/static_equilibrium.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <stdexcept>
#include <string>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/pose.hpp"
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

CableVector rigid_motor_angles(const CellModel& cell, KinematicModel model, const Pose& pose) {
  CableGeometry geometry;
  geometry.reset(cell);
  CableGeometry home;
  home.reset(cell);
  if (geometry_failed(compute_cable_geometry(cell, model, pose, geometry)) ||
      geometry_failed(compute_cable_geometry(cell, model, cell.home, home))) {
    throw std::invalid_argument("cell " + cell.name + ": rigid motor angles: inverse geometric model failed");
  }
  return motor_angles_from_lengths(cell, geometry.length, home.length);
}

namespace {

// W t + w_g + w_e of the body at `pose` on cables of unstrained lengths `unstrained`.
bool cable_residual(const CellModel& cell, KinematicModel model, const Pose& pose, const CableVector& unstrained,
                    const MassProperties& body, const Wrench& external, CableGeometry& geometry,
                    CableVector& tensions, Wrench& residual) {
  if (geometry_failed(compute_cable_geometry(cell, model, pose, geometry))) return false;
  PlatformDynamics dynamics;
  compute_platform_dynamics(body, pose, Twist::Zero(), dynamics);
  tensions = elastic_tensions(cell, geometry.length, unstrained);
  residual = geometry.W * tensions + dynamics.gravity + external;
  return true;
}

}  // namespace

EquilibriumStatus equilibrium_at_motor_angles(const CellModel& cell, KinematicModel model,
                                              const CableVector& motor_angles, const MassProperties& body,
                                              const Pose& guess, EquilibriumState& out,
                                              const MotorEquilibriumOptions& options) {
  const CableVector s_home = home_unstrained_lengths(cell, model);
  const CableVector unstrained =
      s_home - length_per_radian(cell).cwiseProduct(motor_angles - cell.home_motor_angles);
  CableGeometry geometry;
  geometry.reset(cell);
  CableVector tensions;
  Wrench residual;
  Pose pose = guess;
  if (!cable_residual(cell, model, pose, unstrained, body, options.external, geometry, tensions, residual)) {
    return EquilibriumStatus::kGeometryError;
  }
  Vec6 mask;
  for (int k = 0; k < 6; ++k) mask(k) = options.free[static_cast<std::size_t>(k)] ? 1.0 : 0.0;
  const auto balanced = [&](const Wrench& r) {
    const Wrench m = r.cwiseProduct(mask);
    return m.head<3>().norm() <= options.force_tolerance && m.tail<3>().norm() <= options.moment_tolerance;
  };
  const auto merit = [&](const Wrench& r) { return r.cwiseProduct(mask).norm(); };
  constexpr double kStep = 1e-7;  // [m, rad] finite-difference step
  for (int iteration = 0; iteration < options.max_iterations && !balanced(residual); ++iteration) {
    // Jacobian of the free residual components over the free coordinates (the fixed ones: identity).
    Mat6 jacobian = Mat6::Identity();
    for (int k = 0; k < 6; ++k) {
      if (mask(k) == 0.0) continue;
      Vec6 d = Vec6::Zero();
      d(k) = kStep;
      CableGeometry g = geometry;
      CableVector t;
      Wrench plus;
      Wrench minus;
      if (!cable_residual(cell, model, apply_increment(pose, d), unstrained, body, options.external, g, t, plus) ||
          !cable_residual(cell, model, apply_increment(pose, -d), unstrained, body, options.external, g, t, minus)) {
        return EquilibriumStatus::kGeometryError;
      }
      jacobian.col(k) = ((plus - minus) / (2.0 * kStep)).cwiseProduct(mask);
    }
    const Vec6 step = -jacobian.fullPivLu().solve(residual.cwiseProduct(mask));
    if (!step.allFinite()) break;
    // Backtracking: halve the step until the residual decreases.
    double alpha = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
      const Pose trial = apply_increment(pose, alpha * step);
      CableGeometry g = geometry;
      CableVector t;
      Wrench r;
      if (cable_residual(cell, model, trial, unstrained, body, options.external, g, t, r) &&
          merit(r) < merit(residual)) {
        pose = trial;
        geometry = g;
        tensions = t;
        residual = r;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  out.pose = pose;
  out.length = geometry.length;
  out.tension = tensions;
  out.unstrained_length = unstrained;
  out.motor_angles = motor_angles;
  out.holding_torque = torques_from_tensions(cell, tensions);
  out.residual = residual;
  if (!balanced(residual)) return EquilibriumStatus::kNotBalanced;
  if ((tensions.array() <= 0.0).any()) return EquilibriumStatus::kNegativeTension;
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
