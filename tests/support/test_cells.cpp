#include "cdpr/test/test_cells.hpp"

#include <map>
#include <mutex>

#include "cdpr/runtime/config/cell_loader.hpp"

namespace cdpr::test {

std::filesystem::path cell_path(const std::string& name) {
  return std::filesystem::path(CDPR_SOURCE_DIR) / "deploy" / "cells" / (name + ".textproto");
}

const CellModel& cell(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, CellModel> cache;
  const std::lock_guard lock(mutex);
  auto it = cache.find(name);
  if (it == cache.end()) {
    it = cache.emplace(name, runtime::load_cell(cell_path(name))).first;
  }
  return it->second;
}

Pose random_pose(const CellModel& cell, std::mt19937& rng, double margin, double max_angle) {
  Vec6 xyz_rpy;
  for (int k = 0; k < 3; ++k) {
    std::uniform_real_distribution<double> u(cell.workspace.min(k) + margin,
                                             cell.workspace.max(k) - margin);
    xyz_rpy(k) = u(rng);
  }
  std::uniform_real_distribution<double> angle(-max_angle, max_angle);
  for (int k = 3; k < 6; ++k) {
    xyz_rpy(k) = angle(rng);
  }
  return pose_from_xyz_rpy(xyz_rpy);
}

}  // namespace cdpr::test
