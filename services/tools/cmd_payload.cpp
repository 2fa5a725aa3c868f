// cdpr payload: mass and centre of mass carried by the cables at a pose from their tensions
// (static: W t = -w_g), with model I (points) or II (pulleys).
//   cdpr payload --cell romp --pose x,y,z,r,p,y --tensions t1,...,t8 [--model points|pulleys]
//                [--com-height z] [--json]
// Mass in kg; centre of mass in the platform frame in m, relative to P. Its z component is not
// observable from a static wrench and is the assumed --com-height (default 0).

#include <cstdio>
#include <memory>
#include <string>

#include "cdpr/estimation/payload_estimator.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct PayloadArguments {
  std::string cell;
  std::string pose;
  std::string tensions;
  std::string model;
  double com_height = 0.0;
  bool json = false;
};

void setup(CLI::App& cmd) {
  auto args = std::make_shared<PayloadArguments>();
  cmd.add_option("--cell", args->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--pose", args->pose, "x,y,z,roll,pitch,yaw in m and degrees")->required();
  cmd.add_option("--tensions", args->tensions, "t1,...,t8: cable tensions [N]")->required();
  cmd.add_option("--model", args->model,
                 "points (model I) or pulleys (model II) (default: the cell's estimation model)");
  cmd.add_option("--com-height", args->com_height,
                 "assumed z of the centre of mass in the platform frame [m] (default 0)");
  cmd.add_flag("--json", args->json, "print one JSON object");
  cmd.callback([args] {
    const CellModel cell = load_cell_argument(args->cell);
    const Pose pose = parse_pose(args->pose, "--pose");
    const CableVector t = parse_cable_vector(args->tensions, "--tensions");
    const KinematicModel model =
        args->model.empty() ? cell.estimation.model : parse_model(args->model);
    CableGeometry geometry;
    geometry.reset(cell);
    PayloadResult r;
    const PayloadComputeStatus status =
        compute_payload(cell, model, pose, t, geometry, r, args->com_height);
    if (status == PayloadComputeStatus::kGeometryFailure) {
      throw CommandFailure("--pose: the pose has no cable geometry (inverse geometric model failed)");
    }
    if (status == PayloadComputeStatus::kNoMass) {
      throw CommandFailure("--tensions: the cables carry no weight (vertical force ~ 0)");
    }
    if (status == PayloadComputeStatus::kSingularOrientation) {
      throw CommandFailure("--pose: platform z axis horizontal, centre of mass not solvable");
    }
    int slack = 0;
    for (int i = 0; i < kCableCount; ++i) slack += t(i) < cell.estimation.min_tension ? 1 : 0;
    nlohmann::json j;
    j["mass"] = r.mass;
    j["center_of_mass"] = vector_json(r.center_of_mass);
    j["first_moment"] = vector_json(r.first_moment);
    j["cable_wrench"] = vector_json(r.cable_wrench);
    j["model"] = model == KinematicModel::kPoints ? "points" : "pulleys";
    j["pose"] = pose_json(pose);
    j["cables_below_min_tension"] = slack;
    if (args->json) {
      print_json(j);
    } else {
      std::printf("model %s (%s)\n", j["model"].get<std::string>().c_str(),
                  model == KinematicModel::kPoints ? "model I" : "model II");
      std::printf("mass            %.3f kg\n", r.mass);
      std::printf("centre of mass  x %.4f  y %.4f  z %.4f m (platform frame; z assumed)\n",
                  r.center_of_mass.x(), r.center_of_mass.y(), r.center_of_mass.z());
      if (slack > 0) {
        std::printf("warning: %d cable(s) below the estimation minimum tension %.1f N\n", slack,
                    cell.estimation.min_tension);
      }
    }
  });
}

const CommandRegistration registration{
    "payload", "Payload mass and centre of mass from cable tensions at a pose", &setup};

}  // namespace
}  // namespace cdpr::tools
