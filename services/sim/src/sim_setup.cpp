#include "cdpr/sim/sim_setup.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/platform_dynamics.hpp"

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

StartState start_state(const Plant& plant, const StartLoad& load, const Pose& pose) {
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
  start.initial = initial_state(equilibrium, load.payload, true);
  start.holding_torque = equilibrium.holding_torque;
  return start;
}

}  // namespace cdpr::sim
