#include "cdpr/calibration/calibration_simulation.hpp"

#include <Eigen/Dense>

#include <random>
#include <stdexcept>

namespace cdpr::calibration {

CableVector static_tensions(const CableGeometry& geometry, const Wrench& gravity_wrench,
                            double reference) {
  const CableVector t_ref = CableVector::Constant(reference);
  const Wrench defect = -gravity_wrench - geometry.W * t_ref;
  // Minimum-norm correction W^T (W W^T)^-1 defect.
  const Mat6 WWt = geometry.W * geometry.W.transpose();
  return t_ref + geometry.W.transpose() * WWt.ldlt().solve(defect);
}

SelfCalibrationData simulate_self_calibration(const CellModel& cell,
                                              const CalibrationSimulationOptions& options) {
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);

  SelfCalibrationData data;
  data.model = options.model;
  data.fixed = options.fixed;

  // True poses.
  std::vector<Pose> poses;
  if (options.pose_set == PoseSet::kSeed) {
    for (const Vec3& p : seed_pose_positions()) {
      Pose pose;
      pose.position = p;
      poses.push_back(pose);
    }
  } else {
    if (options.random_pose_count < 1) {
      throw std::invalid_argument(std::string("random_pose_count = ") + std::to_string(options.random_pose_count) +
                                  ", expected >= 1");
    }
    for (int j = 0; j < options.random_pose_count; ++j) {
      Pose pose;
      for (int k = 0; k < 3; ++k) {
        const double lo = cell.workspace.min(k) + options.random_margin;
        const double hi = cell.workspace.max(k) - options.random_margin;
        pose.position(k) = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit(rng);
      }
      poses.push_back(pose);
    }
  }
  if (options.orientation_amplitude > 0.0) {
    for (auto& pose : poses) {
      const Vec3 rpy(options.orientation_amplitude * unit(rng), options.orientation_amplitude * unit(rng),
                     options.orientation_amplitude * unit(rng));
      pose.rotation = rotation_from_rpy(rpy);
    }
  }

  const MassProperties platform = options.platform ? *options.platform : cell.platform;
  const double t_ref = options.reference_tension > 0.0
                           ? options.reference_tension
                           : 0.5 * (cell.tension.min + cell.tension.max);
  const KinematicModel km = kinematic_model(options.model);
  CableGeometry geometry;
  geometry.reset(cell);
  std::vector<CableVector> lengths;
  std::vector<CableVector> tensions;
  for (std::size_t j = 0; j < poses.size(); ++j) {
    const GeometryStatus status = compute_cable_geometry(cell, km, poses[j], geometry);
    if (status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate) {
      throw std::invalid_argument(std::string("simulated pose ") + std::to_string(j + 1) + ": " + to_string(status));
    }
    Wrench wg;
    const Vec3 g = CellModel::gravity();
    wg << platform.mass * g, (poses[j].rotation * (platform.mass * platform.center_of_mass)).cross(g);
    lengths.push_back(geometry.length);
    tensions.push_back(static_tensions(geometry, wg, t_ref));
  }

  CalibrationGeometry truth;
  truth.exit_points = cell.exit_points;
  truth.poses = poses;
  truth.initial_lengths = lengths[0];
  for (std::size_t j = 0; j < poses.size(); ++j) {
    PoseMeasurement m;
    CableVector model_length = lengths[j];
    if (options.model == CalibrationModel::kM3) {
      for (int i = 0; i < kCableCount; ++i) {
        const auto& c = cell.cables[static_cast<std::size_t>(i)];
        const double elongation = (lengths[j](i) + c.dead_length) * (tensions[j](i) - tensions[0](i)) /
                                  c.axial_stiffness();
        model_length(i) -= elongation;
      }
    }
    m.delta_lengths = model_length - lengths[0];
    for (int i = 0; i < kCableCount; ++i) m.delta_lengths(i) += options.encoder_noise * normal(rng);
    if (options.include_tensions || options.model == CalibrationModel::kM3) {
      CableVector t = tensions[j];
      for (int i = 0; i < kCableCount; ++i) t(i) += options.tension_noise * normal(rng);
      m.tensions = t;
    }
    data.poses.push_back(m);
  }
  // M3 uses the tensions of the first pose as the reference; with noise that reference is the
  // measured one, as on the cell (the truth keeps the noise-free lengths).

  CalibrationGeometry initial;
  initial.exit_points = options.initial_exit_points ? *options.initial_exit_points
                                                    : seed_initial_exit_points();
  for (const auto& c : options.fixed) {
    initial.exit_points(c.axis, c.cable) = cell.exit_points(c.axis, c.cable);
  }
  initial.initial_lengths = CableVector::Constant(options.initial_length);
  for (const auto& pose : poses) {
    Vec3 direction(normal(rng), normal(rng), normal(rng));
    direction.normalize();
    Pose guess;
    guess.position = pose.position + options.pose_guess_error * 0.5 * (1.0 + unit(rng)) * direction;
    initial.poses.push_back(guess);
  }
  data.initial = initial;
  data.truth = truth;
  return data;
}

}  // namespace cdpr::calibration
