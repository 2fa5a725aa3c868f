#pragma once
// The state cdpr-sim starts from: the load attached at start and the static equilibrium at the
// start pose with the brakes engaged. Configuration code (throws std::invalid_argument with the
// option, the value and what was expected).
//
// Loads (--load NAME):
//  - "" / "M0": nothing attached: the cell's platform alone (ROMP: MP, 366 kg);
//  - a plate id of the cell ("M1", "M2"): that plate held under the magnets, centred under P, its
//    top face on the magnet faces, with its centre-of-mass offset (MP+M2: centre of mass about
//    9 cm along x_p); modelled as a rigid payload (the magnets do not carry it: IoState shows no
//    holding magnet), dropped by SIM_FAULT_PLATE_DROP;
//  - a named load of the cell (loads { name total_mass_kg }): if its name is "MP" + a plate id and
//    its mass is the platform's plus that plate's (MPM1, MPM2), the plate as above; otherwise a
//    body at P whose mass is the difference to the platform (MPNC: -100 kg, i.e. the platform
//    without its cross) with the platform's inertia scaled by the same ratio.
// Start pose: minimum-norm tensions around the calibration tensions (the pre-tensions measured at
// home) that balance platform + load at the pose (minimum_norm_tensions), the unstrained lengths and
// motor angles of that equilibrium (Plant::equilibrium), brakes engaged, at rest.
// With StartMotors::kRigid (--start-motors rigid) the motors stand instead where a controller
// without elastic compensation holds them for the start pose (rigid_motor_angles: the rigid
// cables' lengths), and the platform rests where those elastic cables carry it
// (equilibrium_at_motor_angles): below the start pose by the cables' stretch under the load. If a
// resting plate lies under the magnets there (ROMP: plate M1's stand under the test trajectory's
// start A), the sagging platform sits down on it instead: the plant's own dynamics (braked motors,
// cables, the magnet faces' contact with the plate) relaxed to rest from where the deepest magnet
// face touches the top face; the plate carries what the cables do not (throws if it does not come
// to rest within 30 s of simulated time).

#include <string>
#include <string_view>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/plant/plant.hpp"

namespace cdpr::sim {

struct StartLoad {
  std::string name;            // as requested ("" = none)
  MassProperties payload;      // rigid body added to the platform, F_p (mass may be negative)
  std::string plate_id;        // plate attached at start, empty if none
};

[[nodiscard]] StartLoad resolve_load(const CellModel& cell, std::string_view name);

struct StartState {
  PlantInitialState initial;           // for Plant::reset
  CableVector tensions = CableVector::Zero();        // [N] equilibrium tensions
  CableVector holding_torque = CableVector::Zero();  // [N·m] (r_w/N) t
  std::string support_plate;                         // rigid start: the plate the platform sits on, or empty
  double support_force = 0.0;                        // [N] what that plate carries
};

enum class StartMotors {
  kElastic,  // the platform at rest exactly at the start pose (default)
  kRigid,    // the motors at the rigid-cable angles of the start pose, the platform sagged
};

// "elastic" / "rigid".
[[nodiscard]] const char* to_string(StartMotors motors);

// Throws when the pose has no equilibrium with positive tensions or the geometry fails.
// `empty_stands`: every plate not attached at start is away (--empty-stands: experiments without
// parts on the stands).
[[nodiscard]] StartState start_state(const Plant& plant, const StartLoad& load, const Pose& pose,
                                     StartMotors motors = StartMotors::kElastic, bool empty_stands = false);

}  // namespace cdpr::sim
