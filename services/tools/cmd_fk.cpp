// cdpr fk: forward kinematics, the platform pose from measured cable lengths (and optionally the
// measured tensions for the elastic correction and slack-cable exclusion).
//   cdpr fk --cell romp --lengths l1,...,l8 [--tensions t1,...,t8] [--guess x,y,z,r,p,y]
//           [--model points|pulleys] [--json]
// --lengths are the encoder lengths [m] (A_i -> B_i, as `cdpr igm` prints them for the cell's
// model); with --tensions the geometric length is the encoder length plus the elastic elongation
// since calibration. Exit 1 when the solver does not converge (the result is still printed).

#include <cstdio>
#include <memory>
#include <string>

#include "cdpr/estimation/forward_kinematics.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct FkArguments {
  std::string cell;
  std::string lengths;
  std::string tensions;
  std::string guess;
  std::string model;
  int max_iterations = 100;
  bool json = false;
};

nlohmann::json cable_list(std::uint32_t bits) {
  nlohmann::json list = nlohmann::json::array();
  for (int i = 0; i < kCableCount; ++i) {
    if (bits & (1u << i)) list.push_back(i + 1);
  }
  return list;
}

void setup(CLI::App& cmd) {
  auto args = std::make_shared<FkArguments>();
  cmd.add_option("--cell", args->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--lengths", args->lengths, "l1,...,l8: measured cable lengths [m]")->required();
  cmd.add_option("--tensions", args->tensions,
                 "t1,...,t8: measured tensions [N] (elastic correction, slack cables excluded)");
  cmd.add_option("--guess", args->guess,
                 "x,y,z,roll,pitch,yaw in m and degrees: starting pose (default: home)");
  cmd.add_option("--model", args->model, "points or pulleys (default: the cell's model)");
  cmd.add_option("--max-iterations", args->max_iterations, "Levenberg-Marquardt iteration limit")
      ->check(CLI::PositiveNumber);
  cmd.add_flag("--json", args->json, "print one JSON object");
  cmd.callback([args] {
    const CellModel cell = load_cell_argument(args->cell);
    ForwardKinematicsOptions options = ForwardKinematicsOptions::from_cell(cell);
    if (!args->model.empty()) options.model = parse_model(args->model);
    options.max_iterations = args->max_iterations;
    ForwardKinematicsInput in;
    in.lengths = parse_cable_vector(args->lengths, "--lengths");
    for (int i = 0; i < kCableCount; ++i) {
      if (!(in.lengths(i) > 0.0)) {
        throw CommandFailure("--lengths: cable " + std::to_string(i + 1) + " = " +
                                 std::to_string(in.lengths(i)) + " m, expected > 0", 2);
      }
    }
    if (!args->tensions.empty()) in.tensions = parse_cable_vector(args->tensions, "--tensions");
    in.guess = args->guess.empty() ? cell.home : parse_pose(args->guess, "--guess");

    ForwardKinematics fk(cell, options);
    ForwardKinematicsOutput out;
    const ForwardKinematicsStatus status = fk.solve(in, out);
    nlohmann::json j;
    j["pose"] = pose_json(out.pose);
    j["residual"] = out.residual;
    j["residuals"] = vector_json(out.residuals);
    j["iterations"] = out.iterations;
    j["converged"] = out.converged();
    j["status"] = to_string(status);
    j["excluded_cables"] = cable_list(out.excluded_cables);
    j["model"] = options.model == KinematicModel::kPoints ? "points" : "pulleys";
    j["elastic_correction"] = in.tensions.has_value();
    j["geometric_lengths"] = vector_json(out.geometric_lengths);
    if (args->json) {
      print_json(j);
    } else {
      const auto& p = j["pose"];
      std::printf("model %s%s\n", j["model"].get<std::string>().c_str(),
                  in.tensions ? ", elastic correction from the tensions" : "");
      std::printf("pose      x %.6f  y %.6f  z %.6f m   roll %.4f  pitch %.4f  yaw %.4f deg\n",
                  p[0].get<double>(), p[1].get<double>(), p[2].get<double>(), p[3].get<double>(),
                  p[4].get<double>(), p[5].get<double>());
      std::printf("residual  %.3e m (RMS)   iterations %d   %s\n", out.residual, out.iterations,
                  to_string(status));
      if (out.excluded_cables != 0) {
        std::printf("excluded cables: %s\n", j["excluded_cables"].dump().c_str());
      }
    }
    if (!out.converged()) {
      throw CommandFailure(std::string("forward kinematics: ") + to_string(status), 1);
    }
  });
}

const CommandRegistration registration{
    "fk", "Forward kinematics: platform pose from cable lengths (and tensions)", &setup};

}  // namespace
}  // namespace cdpr::tools
