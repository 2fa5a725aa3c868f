#include "cdpr/calibration/identifiability.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace cdpr::calibration {

namespace {

std::string format(double value, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}
std::string format_g(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", value);
  return buf;
}

std::string combination_text(const std::vector<std::pair<std::string, double>>& components) {
  std::string text;
  for (const auto& [name, value] : components) {
    if (text.empty()) {
      text = std::string(value < 0 ? "-" : "") + format(std::abs(value)) + "·" + name;
    } else {
      text += std::string(value < 0 ? " - " : " + ") + format(std::abs(value)) + "·" + name;
    }
  }
  return text;
}

std::string join(const std::vector<ExitCoordinate>& coordinates) {
  std::string s;
  for (const auto& c : coordinates) { if (!s.empty()) s += ","; s += to_string(c); }
  return s;
}

}  // namespace

IdentifiabilityReport analyse_identifiability(CalibrationProblem& problem,
                                              const CalibrationState& state,
                                              const IdentifiabilityOptions& options) {
  IdentifiabilityReport report;
  const ParameterLayout& layout = problem.layout();
  const int p = layout.total_count;
  report.parameter_count = p;
  report.residual_count = problem.residual_count();

  std::vector<ExitCoordinate> fixed;
  for (int i = 0; i < kCableCount; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (layout.exit_index[static_cast<std::size_t>(3 * i + k)] < 0) fixed.push_back({i, k});
    }
  }
  report.rigid_body_freedoms_removed = rigid_body_freedoms_removed(state.geometry.exit_points, fixed);

  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  if (problem.jacobian(state, J) != ResidualStatus::kOk ||
      problem.residuals(state, r) != ResidualStatus::kOk) {
    report.warnings.push_back("the cable geometry is degenerate at this state (a cable of zero "
                              "length or an anchor inside a sheave): no analysis possible");
    return report;
  }
  // Columns below 1e-9 of the largest column norm are rounding noise (e.g. MSz at level poses
  // that are level only to 1e-12 rad): treated as zero, not scaled up.
  Eigen::VectorXd scale(p);
  const double max_norm = J.colwise().norm().maxCoeff();
  for (int k = 0; k < p; ++k) {
    const double norm = J.col(k).norm();
    const bool unused = !(norm > 1e-9 * max_norm);
    scale(k) = unused ? 0.0 : 1.0 / norm;
    if (unused) report.unused_parameters.push_back(layout.name(k));
  }
  const Eigen::MatrixXd Js = J * scale.asDiagonal();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const Eigen::MatrixXd& V = svd.matrixV();
  const int q = static_cast<int>(s.size());  // min(rows, p)
  report.singular_values = s;
  const double s1 = q > 0 ? s(0) : 0.0;
  report.rank = 0;
  for (int k = 0; k < q; ++k) {
    if (s(k) > options.rank_tolerance * s1) ++report.rank;
  }
  const double smin = q < p ? 0.0 : s(q - 1);
  report.condition_number = smin > 0.0 ? s1 / smin : std::numeric_limits<double>::infinity();

  // Directions: the null space (including the missing ones when rows < p is impossible here:
  // thin V has min(rows, p) columns) and the weakest singular values.
  for (int k = q - 1; k >= 0 && static_cast<int>(report.directions.size()) < options.max_directions;
       --k) {
    const double rel = s1 > 0.0 ? s(k) / s1 : 0.0;
    if (rel > options.weak_tolerance && !report.directions.empty()) break;
    ParameterCombination c;
    c.singular_value = s(k);
    c.relative = rel;
    c.null_space = rel <= options.rank_tolerance;
    std::vector<int> order(static_cast<std::size_t>(p));
    std::iota(order.begin(), order.end(), 0);
    const auto v = V.col(k);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return std::abs(v(a)) > std::abs(v(b)); });
    const double sign = v(order[0]) < 0 ? -1.0 : 1.0;
    for (int idx = 0; idx < std::min(p, options.max_components); ++idx) {
      const int col = order[static_cast<std::size_t>(idx)];
      if (std::abs(v(col)) < options.component_threshold && idx > 0) break;
      c.components.emplace_back(layout.name(col), sign * v(col));
    }
    c.text = combination_text(c.components);
    report.directions.push_back(std::move(c));
  }

  // Covariances in scaled coordinates: V diag(1/s^2) V^T over the numerical range.
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd var_scaled = Eigen::VectorXd::Zero(p);
  for (int k = 0; k < report.rank; ++k) var_scaled += V.col(k).cwiseAbs2() / (s(k) * s(k));
  Eigen::VectorXd null_weight = Eigen::VectorXd::Zero(p);
  for (int k = report.rank; k < q; ++k) null_weight += V.col(k).cwiseAbs2();
  ParameterUncertainty& u = report.uncertainty;
  u.degrees_of_freedom = report.residual_count - p;
  u.variance_factor = u.degrees_of_freedom > 0 ? r.squaredNorm() / u.degrees_of_freedom : inf;
  u.predicted_std.resize(p);
  u.std.resize(p);
  for (int k = 0; k < p; ++k) {
    // A parameter with a component in the numerical null space is undetermined.
    const bool undetermined = scale(k) == 0.0 || null_weight(k) > 1e-8;
    u.predicted_std(k) = undetermined ? inf : std::sqrt(var_scaled(k)) * scale(k);
    u.std(k) = std::sqrt(u.variance_factor) * u.predicted_std(k);
  }
  const auto posterior = [&](int col) { return col >= 0 ? u.std(col) : 0.0; };
  for (int i = 0; i < kCableCount; ++i) {
    for (int k = 0; k < 3; ++k) {
      u.exit_point_std(k, i) = posterior(layout.exit_index[static_cast<std::size_t>(3 * i + k)]);
    }
    u.initial_length_std(i) = u.std(layout.length_offset + i);
  }
  u.pose_std.resize(static_cast<std::size_t>(layout.pose_count));
  for (int j = 0; j < layout.pose_count; ++j) {
    u.pose_std[static_cast<std::size_t>(j)] = u.std.segment<6>(layout.pose_column(j));
  }
  report.max_predicted_exit_std = 0.0;
  for (int c = 0; c < layout.length_offset; ++c) {
    report.max_predicted_exit_std = std::max(report.max_predicted_exit_std, u.predicted_std(c));
  }
  report.max_predicted_length_std =
      u.predicted_std.segment<kCableCount>(layout.length_offset).maxCoeff();

  // Verdict, warnings and recommendations.
  const double sigma_l = problem.options().length_sigma;
  const double max_std = options.max_noise_amplification * sigma_l;
  report.identifiable = report.rank == p && report.rigid_body_freedoms_removed == 6 &&
                        report.unused_parameters.empty() &&
                        report.max_predicted_exit_std <= max_std &&
                        report.max_predicted_length_std <= max_std;
  if (report.rigid_body_freedoms_removed < 6) {
    report.warnings.push_back(
        "the fixed coordinates " + join(fixed) + " remove only " +
        std::to_string(report.rigid_body_freedoms_removed) +
        " of the 6 rigid-body freedoms of the frame at these exit points (to first order): the "
        "geometry is only defined up to a rigid motion");
    report.recommendations.push_back(
        "fix a full exit point, two coordinates of a second one across the line between them and "
        "one coordinate of a third one far off that line, e.g. A2x,A2y,A2z,A3y,A3z,A7z");
  }
  if (!report.unused_parameters.empty()) {
    std::string names;
    for (const auto& n : report.unused_parameters) { if (!names.empty()) names += ", "; names += n; }
    report.warnings.push_back(std::string("parameters without any effect on the residuals: ") + names);
  }
  if (report.rank < p) {
    report.warnings.push_back(std::string("the Jacobian has numerical rank ") + std::to_string(report.rank) +
                              " < " + std::to_string(p) + " parameters: " +
                              std::to_string(p - report.rank) +
                              " parameter combination(s) cannot be determined from these data");
  }
  if (report.rank == p && report.max_predicted_exit_std > max_std) {
    report.warnings.push_back(
        "with an encoder noise of " + format(sigma_l * 1e3, 3) + " mm the predicted standard "
        "deviation of the exit points reaches " + format_g(report.max_predicted_exit_std * 1e3) +
        " mm (> " + format(max_std * 1e3, 1) + " mm): poorly identifiable");
  }
  if (report.rank == p && report.max_predicted_length_std > max_std) {
    report.warnings.push_back("the predicted standard deviation of the initial lengths reaches " +
                              format_g(report.max_predicted_length_std * 1e3) + " mm");
  }
  if (std::isfinite(report.condition_number) && report.condition_number > 1e8) {
    report.warnings.push_back(std::string("condition number ") + format_g(report.condition_number) +
                              " of the scaled Jacobian");
  }
  // What the weak directions are made of.
  double w_orientation = 0.0, w_geometry = 0.0, w_mass = 0.0, w_com = 0.0, w_position = 0.0;
  bool any_weak = false;
  for (int k = q - 1; k >= 0; --k) {
    const double rel = s1 > 0.0 ? s(k) / s1 : 0.0;
    const bool weak = rel <= options.weak_tolerance ||
                      (!report.identifiable && k == q - 1);
    if (!weak) break;
    any_weak = true;
    for (int c = 0; c < p; ++c) {
      const double e = V(c, k) * V(c, k);
      switch (layout.kind(c)) {
        case ParameterKind::kExitPoint:
        case ParameterKind::kInitialLength: w_geometry += e; break;
        case ParameterKind::kMass: w_mass += e; break;
        case ParameterKind::kFirstMoment: w_com += e; break;
        case ParameterKind::kPosePosition: w_position += e; break;
        case ParameterKind::kPoseOrientation: w_orientation += e; break;
      }
    }
  }
  if (any_weak && !report.identifiable) {
    const double total = w_orientation + w_geometry + w_mass + w_com + w_position;
    if (w_orientation > 0.2 * total) {
      report.recommendations.push_back(
          "add poses with different orientations (tilts of 10-20 deg about x and y and yaw): "
          "with level poses the pose orientations trade off against the exit points");
    }
    if (w_com + w_mass > 0.2 * total) {
      report.recommendations.push_back(
          "the platform mass properties are poorly determined (the height of the centre of mass "
          "MSz only acts in tilted poses): tilt the platform or give the mass properties");
    }
    if (w_geometry + w_position > 0.2 * total) {
      report.recommendations.push_back(
          "add more poses spread over the whole workspace (corners, low and high), or measured "
          "tensions with the static-equilibrium rows (--use-tensions)");
    }
  }
  bool has_tensions = false;
  for (const auto& m : problem.data().poses) has_tensions = has_tensions || m.tensions.has_value();
  if (!report.identifiable && has_tensions && !problem.options().use_tensions) {
    report.recommendations.push_back("the data contain measured tensions: use them "
                                     "(static-equilibrium rows, --use-tensions)");
  }
  if (!report.identifiable) {
    report.warnings.push_back("the data cannot determine the geometry: do not trust the result");
  }
  return report;
}

}  // namespace cdpr::calibration
