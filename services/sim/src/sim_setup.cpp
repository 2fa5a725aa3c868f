#include "cdpr/sim/sim_setup.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/winch_kinematics.hpp"

namespace cdpr::sim {
namespace {

constexpr double kMassMatchTolerance = 0.5;  // [kg] named load = platform + plate

// The plate held centred under P by the magnets: its top face on the magnet faces.
MassProperties plate_under_magnets(const CellModel& cell, const Plate& plate) {
  double face_z = -0.5 * cell.platform_size.z();  // [m] bottom of the platform box, F_p
  if (!cell.magnets.empty()) {
    face_z = cell.magnets.front().position_platform.z();
    for (const Magnet& magnet : cell.magnets) face_z = std::min(face_z, magnet.position_platform.z());
  }
  MassProperties body;
  body.mass = plate.mass;
  body.center_of_mass = Vec3(0.0, 0.0, face_z - 0.5 * plate.size.z()) + plate.center_of_mass_offset;
  body.inertia_at_com = box_inertia(plate.mass, plate.size);
  return body;
}

// The resting plate under the magnets: a plate (not `attached`) whose top face lies under a magnet
// face at `start` (over its footprint, at most `tolerance` above the face) and above that face at
// `sagged`; -1 if none. `depth`: how far the deepest such face went below the top [m].
int plate_under_magnets_sagged(const CellModel& cell, const std::string& attached, const Pose& start,
                               const Pose& sagged, double tolerance, double& depth) {
  depth = 0.0;
  int found = -1;
  for (std::size_t j = 0; j < cell.plates.size(); ++j) {
    const Plate& plate = cell.plates[j];
    if (plate.id == attached) continue;
    const Vec3 half = 0.5 * plate.size;
    for (const Magnet& magnet : cell.magnets) {
      const Vec3 at_start = start.position + start.rotation * magnet.position_platform - plate.position;
      const Vec3 at_sag = sagged.position + sagged.rotation * magnet.position_platform - plate.position;
      const bool over = std::abs(at_sag.x()) <= half.x() && std::abs(at_sag.y()) <= half.y();
      if (over && at_start.z() >= -tolerance && at_sag.z() < 0.0 && -at_sag.z() > depth) {
        depth = -at_sag.z();
        found = static_cast<int>(j);
      }
    }
  }
  return found;
}

std::string choices(const CellModel& cell) {
  std::string text = "M0";
  for (const Plate& plate : cell.plates) text += ", " + plate.id;
  for (const auto& [name, mass] : cell.named_loads) text += ", " + name;
  return text;
}

}  // namespace

StartLoad resolve_load(const CellModel& cell, std::string_view name) {
  StartLoad load;
  load.name = std::string(name);
  if (name.empty() || name == "M0") return load;
  for (const Plate& plate : cell.plates) {
    if (plate.id == name) {
      load.payload = plate_under_magnets(cell, plate);
      load.plate_id = plate.id;
      return load;
    }
  }
  for (const auto& [load_name, total_mass] : cell.named_loads) {
    if (load_name != name) continue;
    for (const Plate& plate : cell.plates) {
      if (load_name == "MP" + plate.id && std::abs(total_mass - cell.platform.mass - plate.mass) <= kMassMatchTolerance) {
        load.payload = plate_under_magnets(cell, plate);
        load.plate_id = plate.id;
        return load;
      }
    }
    const double delta = total_mass - cell.platform.mass;  // [kg], negative for MPNC
    load.payload.mass = delta;
    load.payload.center_of_mass = cell.platform.center_of_mass;
    load.payload.inertia_at_com = (delta / cell.platform.mass) * cell.platform.inertia_at_com;
    return load;
  }
  throw std::invalid_argument("--load = \"" + std::string(name) + "\": unknown load of cell " + cell.name +
                              ", expected one of " + choices(cell));
}

const char* to_string(StartMotors motors) {
  switch (motors) {
    case StartMotors::kElastic: return "elastic";
    case StartMotors::kRigid: return "rigid";
  }
  return "unknown";
}

StartState start_state(const Plant& plant, const StartLoad& load, const Pose& pose, StartMotors motors,
                       bool empty_stands) {
  const CellModel& cell = plant.cell();
  const MassProperties body = combine(cell.platform, load.payload);
  if (!(body.mass > 0.0)) {
    throw std::invalid_argument("--load = \"" + load.name + "\": total mass " + std::to_string(body.mass) +
                                " kg, expected > 0");
  }
  CableGeometry geometry;
  geometry.reset(cell);
  const GeometryStatus geometry_status = compute_cable_geometry(cell, plant.physics_model(), pose, geometry);
  if (geometry_status == GeometryStatus::kInsideSheave || geometry_status == GeometryStatus::kDegenerate) {
    throw std::invalid_argument("--start-pose: the inverse geometric model fails at this pose");
  }
  StartState start;
  const EquilibriumStatus tda = minimum_norm_tensions(geometry, pose, body, cell.calibration_tensions, start.tensions);
  if (tda != EquilibriumStatus::kOk) {
    std::ostringstream message;
    message << "start pose: no equilibrium with positive tensions around the calibration tensions for "
            << body.mass << " kg (" << to_string(tda) << "), tensions [N] = " << start.tensions.transpose();
    throw std::invalid_argument(message.str());
  }
  EquilibriumState equilibrium;
  const EquilibriumStatus status = plant.equilibrium(pose, load.payload, start.tensions, equilibrium);
  if (status != EquilibriumStatus::kOk) {
    throw std::invalid_argument(std::string("start pose: equilibrium ") + to_string(status));
  }
  if (motors == StartMotors::kRigid) {
    const CableVector q = rigid_motor_angles(cell, plant.physics_model(), pose);
    const EquilibriumStatus sag = equilibrium_at_motor_angles(cell, plant.physics_model(), q, body, pose, equilibrium);
    if (sag != EquilibriumStatus::kOk) {
      std::ostringstream message;
      message << "--start-motors rigid: no rest pose for " << body.mass << " kg on the rigid-cable motor angles of "
              << "the start pose (" << to_string(sag) << "), residual [N, N·m] = " << equilibrium.residual.transpose()
              << ", tensions [N] = " << equilibrium.tension.transpose();
      throw std::invalid_argument(message.str());
    }
    double depth = 0.0;
    const double tolerance = cell.simulation.contact_tolerance > 0.0 ? cell.simulation.contact_tolerance : 0.005;
    const int support =
        empty_stands ? -1 : plate_under_magnets_sagged(cell, load.plate_id, pose, equilibrium.pose, tolerance, depth);
    if (support >= 0) {
      // The platform comes down onto the plate: from the sagged pose raised until its deepest magnet
      // face touches the top face, the plant's own dynamics (cables, braked motors, the magnet
      // contacts) relaxed to rest (dynamic relaxation: the platform's velocity zeroed at every peak
      // of its kinetic energy).
      const Plate& plate = cell.plates[static_cast<std::size_t>(support)];
      Plant scratch = plant;
      PlantInitialState state = initial_state(equilibrium, load.payload, true);
      for (std::size_t j = 0; j < cell.plates.size() && j < 32; ++j) {
        if (cell.plates[j].id == load.plate_id) state.absent_plates |= 1u << j;
      }
      state.pose.position.z() += depth;
      scratch.reset(state);
      const PlantInput braked;
      PlantOutput output;
      double previous = 0.0;
      double last_peak = 1e300;
      const int max_steps = static_cast<int>(30.0 * cell.control.rate);
      bool settled = false;
      for (int k = 0; k < max_steps && !settled; ++k) {
        if (scratch.step(braked, output) != StepResult::kOk) break;
        const double kinetic = scratch.energy().platform_kinetic;
        if (kinetic < previous) {  // past a peak: restart at rest from here
          last_peak = previous;
          state.pose = scratch.pose();
          scratch.reset(state);
          previous = 0.0;
          settled = last_peak < 1e-12;
          continue;
        }
        previous = kinetic;
      }
      const Wrench w_s = [&] {
        CableGeometry g;
        g.reset(cell);
        (void)compute_cable_geometry(cell, plant.physics_model(), scratch.pose(), g);
        PlatformDynamics dynamics;
        compute_platform_dynamics(body, scratch.pose(), Twist::Zero(), dynamics);
        return Wrench(-(g.W * scratch.tensions() + dynamics.gravity));
      }();
      if (!settled || !(w_s(2) > 0.0) || (scratch.tensions().array() <= 0.0).any()) {
        std::ostringstream message;
        message << "--start-motors rigid: the platform sagging onto plate " << plate.id << " does not come to rest"
                << " on it within 30 s (last kinetic energy peak " << last_peak << " J), tensions [N] = "
                << scratch.tensions().transpose();
        throw std::invalid_argument(message.str());
      }
      equilibrium.pose = scratch.pose();
      equilibrium.tension = scratch.tensions();
      equilibrium.holding_torque = torques_from_tensions(cell, scratch.tensions());
      equilibrium.residual = -w_s;
      start.support_plate = plate.id;
      start.support_force = w_s(2);
    }
    start.tensions = equilibrium.tension;
  }
  start.initial = initial_state(equilibrium, load.payload, true);
  for (std::size_t j = 0; j < cell.plates.size() && j < 32; ++j) {
    // The start plate is under the magnets, not on its stand; with empty stands every plate is away.
    if (empty_stands || cell.plates[j].id == load.plate_id) start.initial.absent_plates |= 1u << j;
  }
  start.holding_torque = equilibrium.holding_torque;
  return start;
}

}  // namespace cdpr::sim
