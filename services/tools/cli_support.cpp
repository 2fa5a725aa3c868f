#include "cli_support.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <unistd.h>

#include "cdpr/runtime/config/cell_loader.hpp"

namespace cdpr::tools {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}
}  // namespace

std::vector<double> parse_numbers(std::string_view text, std::size_t count, std::string_view option) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item =
        trim(text.substr(start, comma == std::string_view::npos ? text.size() - start : comma - start));
    double value = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || !std::isfinite(value)) {
      throw CommandFailure(std::string(option) + ": '" + std::string(item) +
                               "' is not a number (expected " + std::to_string(count) +
                               " comma-separated numbers)", 2);
    }
    values.push_back(value);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (values.size() != count) {
    throw CommandFailure(std::string(option) + ": " + std::to_string(values.size()) +
                             " values given, " + std::to_string(count) + " expected", 2);
  }
  return values;
}

Pose parse_pose(std::string_view text, std::string_view option) {
  const auto v = parse_numbers(text, 6, option);
  Vec6 xyz_rpy;
  xyz_rpy << v[0], v[1], v[2], v[3] * kDeg, v[4] * kDeg, v[5] * kDeg;
  return pose_from_xyz_rpy(xyz_rpy);
}

Vec6 parse_vec6(std::string_view text, std::string_view option) {
  const auto v = parse_numbers(text, 6, option);
  return Eigen::Map<const Vec6>(v.data());
}

CableVector parse_cable_vector(std::string_view text, std::string_view option) {
  const auto v = parse_numbers(text, kCableCount, option);
  return Eigen::Map<const CableVector>(v.data());
}

KinematicModel parse_model(std::string_view text) {
  if (text == "points") return KinematicModel::kPoints;
  if (text == "pulleys") return KinematicModel::kPulleys;
  throw CommandFailure("--model: '" + std::string(text) + "', expected points or pulleys", 2);
}

CellModel load_cell_argument(const std::string& cell) {
  namespace fs = std::filesystem;
  fs::path path(cell);
  if (!fs::exists(path) && path.extension().empty() && path.filename() == path) {
    // A reference cell name: look beside the executable (install tree) and in the source tree.
    std::vector<fs::path> candidates;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path()) {
        candidates.push_back(dir / "deploy" / "cells" / (cell + ".textproto"));
        candidates.push_back(dir / "share" / "cdpr" / "cells" / (cell + ".textproto"));
      }
    }
    candidates.push_back(fs::path(CDPR_SOURCE_DIR) / "deploy" / "cells" / (cell + ".textproto"));
    for (const auto& candidate : candidates) {
      if (fs::exists(candidate)) {
        path = candidate;
        break;
      }
    }
  }
  return runtime::load_cell(path);
}

nlohmann::json to_json(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json vector_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

nlohmann::json pose_json(const Pose& pose) {
  const Vec6 x = xyz_rpy_from_pose(pose);
  return {x(0), x(1), x(2), x(3) / kDeg, x(4) / kDeg, x(5) / kDeg};
}

void print_json(const nlohmann::json& value) { std::printf("%s\n", value.dump(2).c_str()); }

}  // namespace cdpr::tools
