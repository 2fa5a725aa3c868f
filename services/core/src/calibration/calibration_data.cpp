#include "cdpr/calibration/calibration_data.hpp"

#include <cmath>
#include <stdexcept>

namespace cdpr::calibration {

namespace {
[[noreturn]] void fail(const std::string& message) { throw std::invalid_argument(message); }

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return std::to_string(v);
}

template <typename Matrix>
void check_finite(const Matrix& m, const std::string& field) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      if (!std::isfinite(m(r, c))) {
        std::string message = field;
        if (m.cols() > 1) message.append("[").append(std::to_string(c)).append("]");
        message.append("[").append(std::to_string(r)).append("] = ").append(number(m(r, c)));
        message.append(", expected a finite number");
        fail(message);
      }
    }
  }
}

void check_geometry(const CalibrationGeometry& g, std::size_t pose_count, const std::string& name) {
  check_finite(g.exit_points, name + ".exit_points");
  check_finite(g.initial_lengths, name + ".initial_lengths");
  if (g.poses.size() != pose_count) {
    fail(name + ".poses: " + std::to_string(g.poses.size()) + " entries, expected " +
         std::to_string(pose_count) + " (one per measured pose)");
  }
  for (std::size_t j = 0; j < g.poses.size(); ++j) {
    const auto field = name + ".poses[" + std::to_string(j) + "]";
    check_finite(g.poses[j].position, field + ".position");
    check_finite(g.poses[j].rotation, field + ".rotation");
  }
}
}  // namespace

int minimum_pose_count(int fixed_count, bool equilibrium, bool estimate_mass) {
  const int global = 3 * kCableCount - fixed_count + kCableCount + (estimate_mass ? 4 : 0);
  const int rows_per_pose = kCableCount + (equilibrium ? 6 : 0);
  const int surplus = rows_per_pose - 6;  // rows minus pose unknowns, per pose
  return (global + surplus - 1) / surplus;
}

void validate(const SelfCalibrationData& data, CalibrationModel model, bool use_tensions,
              bool estimate_mass) {
  if (data.poses.empty()) fail("poses: empty, expected at least one pose");
  const int fixed_count = static_cast<int>(data.fixed.size());
  (void)make_parameter_layout(data.fixed, 0, false);  // range and duplicates
  for (std::size_t j = 0; j < data.poses.size(); ++j) {
    const auto field = std::string("poses[") + std::to_string(j) + "]";
    check_finite(data.poses[j].delta_lengths, field + ".delta_lengths");
    if (data.poses[j].tensions) {
      check_finite(*data.poses[j].tensions, field + ".tensions");
      for (int i = 0; i < kCableCount; ++i) {
        if ((*data.poses[j].tensions)(i) < 0.0) {
          fail(field + ".tensions[" + std::to_string(i) + "] = " +
               number((*data.poses[j].tensions)(i)) + " N, expected >= 0");
        }
      }
    } else if (use_tensions || model == CalibrationModel::kM3) {
      fail(field + ".tensions: missing, required by " +
           std::string(model == CalibrationModel::kM3 ? "model m3" : "--use-tensions"));
    }
  }
  check_geometry(data.initial, data.poses.size(), "initial");
  if (data.truth) check_geometry(*data.truth, data.poses.size(), "truth");
  for (int i = 0; i < kCableCount; ++i) {
    if (!(data.initial.initial_lengths(i) > 0.0)) {
      fail(std::string("initial.initial_lengths[") + std::to_string(i) + "] = " +
           number(data.initial.initial_lengths(i)) + " m, expected > 0");
    }
  }
  const bool equilibrium = use_tensions;
  const int n_min = minimum_pose_count(fixed_count, equilibrium, estimate_mass);
  if (static_cast<int>(data.poses.size()) < n_min) {
    fail(std::string("poses: ") + std::to_string(data.poses.size()) + " poses, the count condition m n >= " +
         "unknowns needs at least " + std::to_string(n_min) + " with " +
         std::to_string(fixed_count) + " fixed coordinates" +
         (equilibrium ? " and the equilibrium residuals" : ""));
  }
}

CablePoints seed_initial_exit_points() {
  CablePoints a;
  a << 1.8, 1.3, -1.3, -1.8, -1.8, -1.3, 1.3, 1.8,
      -2.7, -3.0, -3.0, -2.7, 2.7, 3.0, 3.0, 2.7,
      3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1, 3.1;
  return a;
}

std::vector<Vec3> seed_pose_positions() {
  static const double p[30][3] = {
      {0.500, 0.500, 0.500},   {-0.166, 1.513, 1.761},  {0.441, -1.607, 1.960},
      {-1.000, -0.316, 0.884}, {-0.395, 1.832, 1.445},  {-0.706, 0.133, 1.950},
      {-0.815, 0.768, 1.446},  {-0.627, -0.738, 0.790}, {-0.309, 0.746, 1.665},
      {-0.206, 1.339, 1.895},  {0.078, -1.927, 1.627},  {-0.162, 1.001, 2.400},
      {0.370, 1.955, 1.756},   {-0.591, 0.993, 2.326},  {0.756, -0.878, 0.947},
      {-0.945, 1.157, 0.951},  {0.341, -1.587, 2.153},  {-0.165, -0.208, 1.416},
      {0.117, 1.634, 0.998},   {-0.719, -0.826, 2.370}, {-0.604, -0.849, 1.326},
      {0.601, -1.480, 2.051},  {0.937, -1.923, 2.007},  {-0.373, 0.715, 2.290},
      {0.385, -1.153, 1.823},  {0.753, -0.938, 2.052},  {0.789, -0.034, 1.328},
      {-0.830, -1.787, 1.186}, {-0.922, 0.296, 2.313},  {-0.660, -1.413, 1.471}};
  std::vector<Vec3> out;
  for (const auto& row : p) out.emplace_back(row[0], row[1], row[2]);
  return out;
}

GeometryErrors geometry_errors(const CalibrationGeometry& estimate, const CalibrationGeometry& truth) {
  GeometryErrors e;
  for (int i = 0; i < kCableCount; ++i) {
    e.exit_point_error(i) = (estimate.exit_points.col(i) - truth.exit_points.col(i)).norm();
  }
  e.max_exit_point_error = e.exit_point_error.maxCoeff();
  e.initial_length_error = estimate.initial_lengths - truth.initial_lengths;
  e.max_initial_length_error = e.initial_length_error.cwiseAbs().maxCoeff();
  const std::size_t n = std::min(estimate.poses.size(), truth.poses.size());
  for (std::size_t j = 0; j < n; ++j) {
    const Vec6 d = pose_difference(estimate.poses[j], truth.poses[j]);
    e.max_pose_position_error = std::max(e.max_pose_position_error, d.head<3>().norm());
    e.max_pose_orientation_error = std::max(e.max_pose_orientation_error, d.tail<3>().norm());
  }
  return e;
}

}  // namespace cdpr::calibration
