// cdpr dynamics: the cable wrench W t that produces a platform motion (inverse dynamics).

#include <cstdio>

#include "cdpr/model/platform_dynamics.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct DynamicsOptions {
  std::string cell;
  std::string pose;
  std::string twist = "0,0,0,0,0,0";
  std::string accel = "0,0,0,0,0,0";
  std::optional<double> mass;
  bool json = false;
};

void setup(CLI::App& cmd) {
  auto options = std::make_shared<DynamicsOptions>();
  cmd.add_option("--cell", options->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--pose", options->pose, "x,y,z,roll,pitch,yaw in m and degrees (default: home)");
  cmd.add_option("--twist", options->twist, "vx,vy,vz [m/s], wx,wy,wz [rad/s] of P in F_b");
  cmd.add_option("--accel", options->accel, "ax,ay,az [m/s^2], alphax,alphay,alphaz [rad/s^2]");
  cmd.add_option("--mass", options->mass, "total mass [kg] (default: the platform's); the centre "
                                          "of mass and the inertia scale with it");
  cmd.add_flag("--json", options->json, "print one JSON object");
  cmd.callback([options] {
    const CellModel cell = load_cell_argument(options->cell);
    const Pose pose = options->pose.empty() ? cell.home : parse_pose(options->pose);
    const Twist twist = parse_vec6(options->twist, "--twist");
    const Twist accel = parse_vec6(options->accel, "--accel");
    MassProperties body = cell.platform;
    if (options->mass) {
      if (!(*options->mass > 0.0)) {
        throw CommandFailure("--mass: " + std::to_string(*options->mass) + " kg, expected > 0", 2);
      }
      body.inertia_at_com *= *options->mass / body.mass;
      body.mass = *options->mass;
    }
    PlatformDynamics dynamics;
    compute_platform_dynamics(body, pose, twist, dynamics);
    const Wrench w = required_cable_wrench(dynamics, accel);
    if (options->json) {
      print_json({{"dynamics",
                   {{"wrench", vector_json(w)},
                    {"gravity_wrench", vector_json(dynamics.gravity)},
                    {"coriolis", vector_json(dynamics.coriolis)},
                    {"mass", body.mass}}}});
      return;
    }
    std::printf("cable wrench W t = I_p vdot + C v - w_g at P in F_b:\n");
    std::printf("  force  [N]   %+12.4f %+12.4f %+12.4f\n", w(0), w(1), w(2));
    std::printf("  moment [N·m] %+12.4f %+12.4f %+12.4f\n", w(3), w(4), w(5));
  });
}

const CommandRegistration registration{"dynamics", "Inverse dynamics: the cable wrench for a motion", &setup};

}  // namespace
}  // namespace cdpr::tools
