#include "cdpr/calibration/calibration_parameters.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace cdpr::calibration {

namespace {
std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}
}  // namespace

const char* to_string(CalibrationModel model) {
  switch (model) {
    case CalibrationModel::kM1: return "m1";
    case CalibrationModel::kM2: return "m2";
    case CalibrationModel::kM3: return "m3";
  }
  return "?";
}

CalibrationModel parse_calibration_model(std::string_view text, std::string_view field) {
  const std::string t = lower(trim(text));
  if (t == "m1") return CalibrationModel::kM1;
  if (t == "m2") return CalibrationModel::kM2;
  if (t == "m3") return CalibrationModel::kM3;
  throw std::invalid_argument(std::string(field) + " = '" + std::string(text) +
                              "', expected m1, m2 or m3");
}

KinematicModel kinematic_model(CalibrationModel model) {
  return model == CalibrationModel::kM1 ? KinematicModel::kPoints : KinematicModel::kPulleys;
}

std::string to_string(ExitCoordinate c) {
  return std::string("A") + std::to_string(c.cable + 1) + "xyz"[c.axis];
}

ExitCoordinate parse_exit_coordinate(std::string_view text, std::string_view field) {
  const std::string t = trim(text);
  const auto fail = [&] {
    throw std::invalid_argument(std::string(field) + ": '" + t +
                                "' is not an exit coordinate (expected A1x .. A8z)");
  };
  if (t.size() != 3 || (t[0] != 'A' && t[0] != 'a') || t[1] < '1' || t[1] > '8') fail();
  const char axis = static_cast<char>(std::tolower(static_cast<unsigned char>(t[2])));
  if (axis != 'x' && axis != 'y' && axis != 'z') fail();
  return {t[1] - '1', axis - 'x'};
}

std::vector<ExitCoordinate> parse_exit_coordinates(std::string_view text, std::string_view field) {
  std::vector<ExitCoordinate> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const auto item = text.substr(start, comma == std::string_view::npos ? text.size() - start
                                                                         : comma - start);
    const ExitCoordinate c = parse_exit_coordinate(item, field);
    if (std::find(out.begin(), out.end(), c) != out.end()) {
      throw std::invalid_argument(std::string(field) + ": '" + to_string(c) + "' is listed twice");
    }
    out.push_back(c);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<ExitCoordinate> default_fixed_coordinates() {
  return {{1, 0}, {1, 1}, {1, 2}, {2, 1}, {2, 2}, {6, 2}};
}

std::vector<ExitCoordinate> seed_fixed_coordinates() {
  return {{1, 0}, {1, 1}, {1, 2}, {2, 0}, {2, 2}, {3, 2}};
}

int rigid_body_freedoms_removed(const CablePoints& exit_points,
                                const std::vector<ExitCoordinate>& fixed) {
  if (fixed.empty()) return 0;
  // Column k: effect of motion k on the fixed coordinates. Translations e_k; rotation about the
  // centroid (better conditioned than about the origin; same span) omega x (A - c).
  const Vec3 centroid = exit_points.rowwise().mean();
  Eigen::MatrixXd effect(static_cast<Eigen::Index>(fixed.size()), 6);
  for (std::size_t r = 0; r < fixed.size(); ++r) {
    const Vec3 a = exit_points.col(fixed[r].cable) - centroid;
    for (int k = 0; k < 3; ++k) {
      effect(static_cast<Eigen::Index>(r), k) = fixed[r].axis == k ? 1.0 : 0.0;
      Vec3 omega = Vec3::Zero();
      omega(k) = 1.0;
      effect(static_cast<Eigen::Index>(r), 3 + k) = omega.cross(a)(fixed[r].axis);
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(effect);
  const auto& s = svd.singularValues();
  if (s.size() == 0 || s(0) <= 0.0) return 0;
  // A lever below 1 % of the cell size constrains nothing in practice.
  const double size = (exit_points.colwise() - centroid).colwise().norm().maxCoeff();
  int rank = 0;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (s(k) > 0.01 * std::min(1.0, size)) ++rank;
  }
  return rank;
}

std::string ParameterLayout::name(int column) const {
  if (column < length_offset) return to_string(free_exit[static_cast<std::size_t>(column)]);
  if (column < length_offset + kCableCount) return std::string("L") + std::to_string(column - length_offset + 1);
  if (mass_offset >= 0 && column < mass_offset + 4) {
    static const char* names[] = {"m", "MSx", "MSy", "MSz"};
    return names[column - mass_offset];
  }
  const int pose = (column - pose_offset) / 6;
  const int k = (column - pose_offset) % 6;
  static const char* suffix[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  return std::string("X") + std::to_string(pose + 1) + "." + suffix[k];
}

ParameterKind ParameterLayout::kind(int column) const {
  if (column < length_offset) return ParameterKind::kExitPoint;
  if (column < length_offset + kCableCount) return ParameterKind::kInitialLength;
  if (mass_offset >= 0 && column < mass_offset + 4) {
    return column == mass_offset ? ParameterKind::kMass : ParameterKind::kFirstMoment;
  }
  return (column - pose_offset) % 6 < 3 ? ParameterKind::kPosePosition
                                        : ParameterKind::kPoseOrientation;
}

ParameterLayout make_parameter_layout(const std::vector<ExitCoordinate>& fixed, int pose_count,
                                      bool estimate_mass) {
  ParameterLayout layout;
  std::array<bool, 3 * kCableCount> is_fixed{};
  for (const auto& c : fixed) {
    if (c.cable < 0 || c.cable >= kCableCount || c.axis < 0 || c.axis > 2) {
      throw std::invalid_argument("fixed: coordinate out of range (cable " +
                                  std::to_string(c.cable + 1) + ", axis " +
                                  std::to_string(c.axis) + ")");
    }
    auto& flag = is_fixed[static_cast<std::size_t>(3 * c.cable + c.axis)];
    if (flag) throw std::invalid_argument(std::string("fixed: '") + to_string(c) + "' is listed twice");
    flag = true;
  }
  int column = 0;
  for (int i = 0; i < kCableCount; ++i) {
    for (int k = 0; k < 3; ++k) {
      const auto idx = static_cast<std::size_t>(3 * i + k);
      if (is_fixed[idx]) {
        layout.exit_index[idx] = -1;
      } else {
        layout.exit_index[idx] = column++;
        layout.free_exit.push_back({i, k});
      }
    }
  }
  layout.length_offset = column;
  column += kCableCount;
  if (estimate_mass) {
    layout.mass_offset = column;
    column += 4;
  }
  layout.pose_offset = column;
  layout.global_count = column;
  layout.pose_count = pose_count;
  layout.total_count = column + 6 * pose_count;
  return layout;
}

}  // namespace cdpr::calibration
