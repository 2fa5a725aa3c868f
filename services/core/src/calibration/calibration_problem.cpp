#include "cdpr/calibration/calibration_problem.hpp"

#include <stdexcept>

namespace cdpr::calibration {

CalibrationProblem::CalibrationProblem(const CellModel& cell, const SelfCalibrationData& data,
                                       const std::vector<ExitCoordinate>& fixed,
                                       const ResidualOptions& options)
    : data_(&data),
      cell_(cell),
      layout_(make_parameter_layout(fixed, static_cast<int>(data.poses.size()),
                                    options.estimate_mass)),
      options_(options) {
  if (!(options.length_sigma > 0.0) || !(options.force_sigma > 0.0) ||
      !(options.moment_sigma > 0.0)) {
    throw std::invalid_argument("calibration weights: length_sigma, force_sigma and moment_sigma "
                                "must be > 0");
  }
  if (options.model == CalibrationModel::kM3 || options.use_tensions) {
    for (std::size_t j = 0; j < data.poses.size(); ++j) {
      if (!data.poses[j].tensions && (options.model == CalibrationModel::kM3)) {
        throw std::invalid_argument(std::string("poses[") + std::to_string(j) +
                                    "].tensions: missing, required by model m3");
      }
    }
  }
  geometry_.reset(cell_);
  row_offset_.resize(data.poses.size() + 1);
  row_offset_[0] = 0;
  for (int j = 0; j < pose_count(); ++j) {
    row_offset_[static_cast<std::size_t>(j) + 1] = row_offset_[static_cast<std::size_t>(j)] + rows_of_pose(j);
  }
  residual_count_ = row_offset_.back();
  scratch_.global_jacobian.resize(kMaxRowsPerPose, layout_.global_count);
}

int CalibrationProblem::rows_of_pose(int pose) const {
  const bool eq = options_.use_tensions && data_->poses[static_cast<std::size_t>(pose)].tensions;
  return kCableCount + (eq ? 6 : 0);
}

CalibrationState CalibrationProblem::initial_state() const {
  CalibrationState s;
  s.geometry = data_->initial;
  s.mass = options_.platform.mass;
  s.first_moment_platform = options_.platform.mass * options_.platform.center_of_mass;
  return s;
}

ResidualStatus CalibrationProblem::evaluate(const CalibrationState& state, int pose,
                                            PoseResidualBlock& block, bool with_jacobian) {
  const auto j = static_cast<std::size_t>(pose);
  const PoseMeasurement& meas = data_->poses[j];
  const Pose& X = state.geometry.poses[j];
  cell_.exit_points = state.geometry.exit_points;
  const KinematicModel km = kinematic_model(options_.model);
  const GeometryStatus gs = compute_cable_geometry(cell_, km, X, geometry_);
  if (gs == GeometryStatus::kInsideSheave || gs == GeometryStatus::kDegenerate) {
    return ResidualStatus::kGeometryFailure;
  }
  const CableGeometry& g = geometry_;
  block.rows = rows_of_pose(pose);
  if (with_jacobian) {
    if (block.global_jacobian.rows() != kMaxRowsPerPose ||
        block.global_jacobian.cols() != layout_.global_count) {
      block.global_jacobian.resize(kMaxRowsPerPose, layout_.global_count);
    }
    block.global_jacobian.setZero();
    block.pose_jacobian.setZero();
  }
  const double wl = 1.0 / options_.length_sigma;

  // Length rows.
  for (int i = 0; i < kCableCount; ++i) {
    const double l = g.length(i);
    double value = l;
    double scale = 1.0;  // d(model length) / d l
    if (options_.model == CalibrationModel::kM3) {
      const auto& cable = cell_.cables[static_cast<std::size_t>(i)];
      const double c = ((*meas.tensions)(i) - (*data_->poses[0].tensions)(i)) / cable.axial_stiffness();
      value = l * (1.0 - c) - cable.dead_length * c;
      scale = 1.0 - c;
    }
    block.residual(i) =
        wl * (value - state.geometry.initial_lengths(i) - meas.delta_lengths(i));
    if (with_jacobian) {
      block.pose_jacobian.row(i) = -wl * scale * g.W.col(i).transpose();
      const Vec3 e = g.direction.col(i);
      for (int k = 0; k < 3; ++k) {
        const int col = layout_.exit_index[static_cast<std::size_t>(3 * i + k)];
        if (col >= 0) block.global_jacobian(i, col) = wl * scale * e(k);
      }
      block.global_jacobian(i, layout_.length_offset + i) = -wl;
    }
  }

  // Static-equilibrium rows.
  if (block.rows > kCableCount) {
    const CableVector& t = *meas.tensions;
    const Vec3 gravity = CellModel::gravity();
    const Vec3 ms = X.rotation * state.first_moment_platform;
    Wrench w = g.W * t;
    w.head<3>() += state.mass * gravity;
    w.tail<3>() += ms.cross(gravity);
    const double wf = 1.0 / options_.force_sigma;
    const double wm = 1.0 / options_.moment_sigma;
    block.residual.segment<3>(kCableCount) = wf * w.head<3>();
    block.residual.segment<3>(kCableCount + 3) = wm * w.tail<3>();
    if (with_jacobian) {
      Eigen::Matrix<double, 6, 6> d_pose = Eigen::Matrix<double, 6, 6>::Zero();
      for (int i = 0; i < kCableCount; ++i) {
        const Vec3 e = g.direction.col(i);
        const Vec3 b = g.anchor_offset.col(i);
        Mat3 G;
        if (km == KinematicModel::kPoints) {
          G = (Mat3::Identity() - e * e.transpose()) / g.length(i);
        } else {
          const Vec3 x = g.sheave_axis.col(i);
          const Vec3 n = cell_.pulleys[static_cast<std::size_t>(i)].swivel_axis.cross(x).normalized();
          const Vec3 f = e.cross(n);
          G = f * f.transpose() / g.straight_length(i) +
              g.inverse_swivel_lever(i) * n * n.transpose();
        }
        const Mat3 bx = skew(b);
        // de = G (dA - dp + [b]x dphi)
        const Mat3 de_dp = -G;
        const Mat3 de_dphi = G * bx;
        const Mat3 ex = skew(e);
        d_pose.block<3, 3>(0, 0) += t(i) * de_dp;
        d_pose.block<3, 3>(0, 3) += t(i) * de_dphi;
        d_pose.block<3, 3>(3, 0) += t(i) * bx * de_dp;
        d_pose.block<3, 3>(3, 3) += t(i) * (ex * bx + bx * de_dphi);
        for (int k = 0; k < 3; ++k) {
          const int col = layout_.exit_index[static_cast<std::size_t>(3 * i + k)];
          if (col < 0) continue;
          const Vec3 de = G.col(k);
          block.global_jacobian.block<3, 1>(kCableCount, col) = wf * t(i) * de;
          block.global_jacobian.block<3, 1>(kCableCount + 3, col) = wm * t(i) * b.cross(de);
        }
      }
      // Gravity: d(MS x g)/dphi = [g]x [MS]x.
      d_pose.block<3, 3>(3, 3) += skew(gravity) * skew(ms);
      block.pose_jacobian.block<3, 6>(kCableCount, 0) = wf * d_pose.topRows<3>();
      block.pose_jacobian.block<3, 6>(kCableCount + 3, 0) = wm * d_pose.bottomRows<3>();
      if (layout_.mass_offset >= 0) {
        block.global_jacobian.block<3, 1>(kCableCount, layout_.mass_offset) = wf * gravity;
        block.global_jacobian.block<3, 3>(kCableCount + 3, layout_.mass_offset + 1) =
            -wm * skew(gravity) * X.rotation;
      }
    }
  }
  return ResidualStatus::kOk;
}

ResidualStatus CalibrationProblem::residuals(const CalibrationState& state, Eigen::VectorXd& out,
                                             Eigen::VectorXd* length_residuals) {
  out.resize(residual_count_);
  if (length_residuals) length_residuals->resize(kCableCount * pose_count());
  for (int j = 0; j < pose_count(); ++j) {
    if (evaluate(state, j, scratch_, false) != ResidualStatus::kOk) {
      return ResidualStatus::kGeometryFailure;
    }
    out.segment(row_offset_[static_cast<std::size_t>(j)], scratch_.rows) = scratch_.residual.head(scratch_.rows);
    if (length_residuals) {
      length_residuals->segment<kCableCount>(kCableCount * j) =
          options_.length_sigma * scratch_.residual.head<kCableCount>();
    }
  }
  return ResidualStatus::kOk;
}

ResidualStatus CalibrationProblem::jacobian(const CalibrationState& state, Eigen::MatrixXd& out) {
  out.setZero(residual_count_, layout_.total_count);
  for (int j = 0; j < pose_count(); ++j) {
    if (evaluate(state, j, scratch_, true) != ResidualStatus::kOk) {
      return ResidualStatus::kGeometryFailure;
    }
    const int r0 = row_offset_[static_cast<std::size_t>(j)];
    out.block(r0, 0, scratch_.rows, layout_.global_count) =
        scratch_.global_jacobian.topRows(scratch_.rows);
    out.block(r0, layout_.pose_column(j), scratch_.rows, 6) = scratch_.pose_jacobian.topRows(scratch_.rows);
  }
  return ResidualStatus::kOk;
}

ResidualStatus CalibrationProblem::finite_difference_jacobian(const CalibrationState& state,
                                                              Eigen::MatrixXd& out, double step) {
  Eigen::VectorXd r0;
  Eigen::VectorXd r1;
  if (residuals(state, r0) != ResidualStatus::kOk) return ResidualStatus::kGeometryFailure;
  out.resize(residual_count_, layout_.total_count);
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(layout_.total_count);
  for (int k = 0; k < layout_.total_count; ++k) {
    dx(k) = step;
    const CalibrationState perturbed = apply_step(state, dx);
    dx(k) = 0.0;
    if (residuals(perturbed, r1) != ResidualStatus::kOk) return ResidualStatus::kGeometryFailure;
    out.col(k) = (r1 - r0) / step;
  }
  return ResidualStatus::kOk;
}

CalibrationState CalibrationProblem::apply_step(const CalibrationState& state,
                                                const Eigen::VectorXd& dx) const {
  CalibrationState s = state;
  for (std::size_t c = 0; c < layout_.free_exit.size(); ++c) {
    const auto& ec = layout_.free_exit[c];
    s.geometry.exit_points(ec.axis, ec.cable) += dx(static_cast<Eigen::Index>(c));
  }
  s.geometry.initial_lengths += dx.segment<kCableCount>(layout_.length_offset);
  if (layout_.mass_offset >= 0) {
    s.mass += dx(layout_.mass_offset);
    s.first_moment_platform += dx.segment<3>(layout_.mass_offset + 1);
  }
  for (int j = 0; j < layout_.pose_count; ++j) {
    s.geometry.poses[static_cast<std::size_t>(j)] =
        apply_increment(state.geometry.poses[static_cast<std::size_t>(j)], dx.segment<6>(layout_.pose_column(j)));
  }
  return s;
}

}  // namespace cdpr::calibration
