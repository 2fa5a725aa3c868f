// cdpr igm: inverse geometric model of a cell at a pose.

#include <cstdio>
#include <numbers>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/winch_kinematics.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"
#include "model_commands.hpp"

namespace cdpr::tools {

nlohmann::json igm_json(const CellModel& cell, KinematicModel model, const Pose& pose) {
  CableGeometry geometry;
  geometry.reset(cell);
  const GeometryStatus status = compute_cable_geometry(cell, model, pose, geometry);
  if (status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate) {
    throw CommandFailure(std::string("the pose has no cable geometry: ") + to_string(status));
  }
  CableGeometry home;
  home.reset(cell);
  if (compute_cable_geometry(cell, model, cell.home, home) == GeometryStatus::kInsideSheave) {
    throw CommandFailure("the home pose has no cable geometry");
  }
  const CableVector q = motor_angles_from_lengths(cell, geometry.length, home.length);
  nlohmann::json out;
  out["model"] = model == KinematicModel::kPoints ? "points" : "pulleys";
  out["pose"] = pose_json(pose);
  out["lengths"] = vector_json(geometry.length);
  out["straight_lengths"] = vector_json(geometry.straight_length);
  out["directions"] = to_json(geometry.direction.transpose());
  out["exit_points"] = to_json(geometry.exit.transpose());
  out["anchors"] = to_json(geometry.anchor.transpose());
  out["wrench_matrix"] = to_json(geometry.W);
  out["swivel_angles"] = vector_json(geometry.swivel_angle);
  out["wrap_angles"] = vector_json(geometry.wrap_angle);
  out["motor_angles"] = vector_json(q);
  out["status"] = to_string(status);
  return out;
}

namespace {

struct IgmOptions {
  std::string cell;
  std::string pose;
  std::string model;
  bool json = false;
};

void print_igm(const nlohmann::json& igm) {
  std::printf("model %s, pose %s (m, deg)\n", igm["model"].get<std::string>().c_str(),
              igm["pose"].dump().c_str());
  std::printf("cable  length[m]  swivel[deg]  wrap[deg]  motor[rad]   direction e (F_b)\n");
  for (int i = 0; i < kCableCount; ++i) {
    const auto& d = igm["directions"][static_cast<std::size_t>(i)];
    std::printf("%5d  %9.5f  %11.3f  %9.3f  %10.4f   (%+.4f, %+.4f, %+.4f)\n", i + 1,
                igm["lengths"][static_cast<std::size_t>(i)].get<double>(),
                igm["swivel_angles"][static_cast<std::size_t>(i)].get<double>() * 180.0 / std::numbers::pi,
                igm["wrap_angles"][static_cast<std::size_t>(i)].get<double>() * 180.0 / std::numbers::pi,
                igm["motor_angles"][static_cast<std::size_t>(i)].get<double>(), d[0].get<double>(),
                d[1].get<double>(), d[2].get<double>());
  }
  std::printf("wrench matrix W (rows fx fy fz mx my mz):\n");
  for (const auto& row : igm["wrench_matrix"]) {
    for (const auto& v : row) std::printf(" %+8.4f", v.get<double>());
    std::printf("\n");
  }
}

void setup(CLI::App& cmd) {
  auto options = std::make_shared<IgmOptions>();
  cmd.add_option("--cell", options->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--pose", options->pose, "x,y,z,roll,pitch,yaw in m and degrees (default: home)");
  cmd.add_option("--model", options->model, "points or pulleys (default: the cell's model)");
  cmd.add_flag("--json", options->json, "print one JSON object");
  cmd.callback([options] {
    const CellModel cell = load_cell_argument(options->cell);
    const Pose pose = options->pose.empty() ? cell.home : parse_pose(options->pose);
    const KinematicModel model = options->model.empty() ? cell.kinematic_model : parse_model(options->model);
    const nlohmann::json igm = igm_json(cell, model, pose);
    if (options->json) {
      print_json({{"igm", igm}});
    } else {
      print_igm(igm);
    }
  });
}

const CommandRegistration registration{"igm", "Inverse geometric model: cable lengths, directions, W", &setup};

}  // namespace
}  // namespace cdpr::tools
