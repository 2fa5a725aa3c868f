// cdpr stiffness: Cartesian stiffness K = K_p + K_a at a pose for given cable tensions.

#include <cstdio>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cartesian_stiffness.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct StiffnessOptions {
  std::string cell;
  std::string pose;
  std::string tensions;
  std::string model;
  bool json = false;
};

void print_matrix(const char* name, const Mat6& m) {
  std::printf("%s:\n", name);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) std::printf(" %+12.5e", m(r, c));
    std::printf("\n");
  }
}

void setup(CLI::App& cmd) {
  auto options = std::make_shared<StiffnessOptions>();
  cmd.add_option("--cell", options->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--pose", options->pose, "x,y,z,roll,pitch,yaw in m and degrees (default: home)");
  cmd.add_option("--tensions", options->tensions, "t1,...,t8 cable tensions [N]")->required();
  cmd.add_option("--model", options->model, "points or pulleys (default: the cell's model)");
  cmd.add_flag("--json", options->json, "print one JSON object");
  cmd.callback([options] {
    const CellModel cell = load_cell_argument(options->cell);
    const Pose pose = options->pose.empty() ? cell.home : parse_pose(options->pose);
    const KinematicModel model = options->model.empty() ? cell.kinematic_model : parse_model(options->model);
    const CableVector tensions = parse_cable_vector(options->tensions, "--tensions");
    if ((tensions.array() < 0.0).any()) {
      throw CommandFailure("--tensions: cables can only pull, every tension must be >= 0 N", 2);
    }
    CableGeometry geometry;
    geometry.reset(cell);
    const GeometryStatus status = compute_cable_geometry(cell, model, pose, geometry);
    if (status == GeometryStatus::kInsideSheave || status == GeometryStatus::kDegenerate) {
      throw CommandFailure(std::string("the pose has no cable geometry: ") + to_string(status));
    }
    CartesianStiffness k;
    compute_cartesian_stiffness(cell, geometry, tensions, k);
    if (options->json) {
      print_json({{"stiffness",
                   {{"K", to_json(k.K)}, {"K_p", to_json(k.K_p)}, {"K_a", to_json(k.K_a)},
                    {"cable_stiffness", vector_json(k.k)}}}});
      return;
    }
    std::printf("units: rows fx fy fz [N] mx my mz [N·m]; columns dx dy dz [m] dphi [rad]\n");
    print_matrix("K", k.K);
    print_matrix("K_p", k.K_p);
    print_matrix("K_a", k.K_a);
  });
}

const CommandRegistration registration{"stiffness", "Cartesian stiffness K = K_p + K_a at a pose", &setup};

}  // namespace
}  // namespace cdpr::tools
