#pragma once
// Per-cycle input and output of the plant simulator (cdpr/plant/plant.hpp): what the drives, the
// IO and the fault injection receive once per control period, and what the encoders, drives, force
// sensors and the simulation truth report at the end of that period.
//
// Conventions: SI units, motor side for drives; poses and wrenches in F_b at P unless the name says
// _platform (F_p). Per-cable arrays: cable i at index i-1. Per-magnet arrays: index k is
// cell.magnets[k]. Plates are referred to by their index in cell.plates (-1 = none).

#include <array>
#include <cstdint>
#include <optional>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"

namespace cdpr {

inline constexpr int kMaxMagnets = 16;  // magnets a cell may declare (the plant rejects more)

using CableFlags = std::array<bool, kCableCount>;
using MagnetFlags = std::array<bool, kMaxMagnets>;

// Peripheral commands (IoCommand).
struct PlantIo {
  MagnetFlags magnets{};          // magnet k energised (ignored beyond cell.magnets.size())
  bool water_jet = false;         // jet on (ignored when !cell.water_jet.present)
  double tool_axis_target = 0.0;  // [m] deployment target, clamped to 0 .. cell.tool_axis.stroke
};

// An external push on the platform (fault injection, the "overwhelming force" experiment): a force
// growing linearly from zero at the rising edge of `active`, applied at a point of the platform.
struct PushFault {
  bool active = false;                      // rising edge starts the push; false ends it
  Vec3 direction = Vec3::UnitX();           // direction of the force, F_b (normalised by the plant)
  Vec3 point_platform = Vec3::Zero();       // [m] application point in F_p (P by default)
  double ramp_rate = 0.0;                   // [N/s] d|F|/dt
  double max_force = 0.0;                   // [N] |F| saturates here; 0 = no saturation
  double duration = 0.0;                    // [s] the push ends this long after its start; 0 = never
};

// Faults injected into the simulated hardware (SimCommand). All default to "no fault".
struct FaultInjection {
  CableFlags cable_break{};        // cable i breaks; latched: it stays broken until Plant::reset()
  CableFlags stuck_sensor{};       // force sensor i keeps its last reading while set
  CableVector sensor_noise_sigma = CableVector::Zero();  // [N] > 0: sensor i noisy with this sigma
                                                          // (replaces cell.force_sensors.noise_sigma)
  CableFlags motor_fault{};        // drive i produces no torque and reports a drive fault
  bool plate_drop = false;         // the magnets lose their grip: the carried plate is released
                                   // and no plate can be picked while set
  PushFault push;                  // external push wrench
};

// Everything the plant receives for one control period (held constant over its substeps).
struct PlantInput {
  CableVector torque = CableVector::Zero();  // [N·m] motor torque commands (clamped to the limits)
  bool enable = false;       // drive enable; a disabled drive gives no torque and its brake engages
                             // after cell.stop.brake_delay
  bool sto = false;          // safe torque off: no torque at once (cell.stop.torque_until_braked:
                             // the last torque until the brake holds), brakes after the delay
  bool brake = false;        // brake request: brakes engage after the delay (torque stays on)
  PlantIo io;
  FaultInjection faults;
};

// What happened to the plates during the last period.
enum class PlateEvent {
  kNone,
  kPicked,     // `event_plate` was picked by the energised magnets
  kTooHeavy,   // energised magnets touch `event_plate` but their capacity is below its mass:
               // it is not lifted (reported every period while it lasts)
  kReleased,   // `event_plate` was released (magnets switched off or their capacity fell short)
  kDropped,    // `event_plate` was released by the plate-drop fault
};

// The simulation truth (SimTruth): labelled truth, never available on a real cell.
struct PlantTruth {
  Pose pose;                                   // platform pose
  Twist twist = Twist::Zero();                 // [m/s, rad/s] of P in F_b
  Twist acceleration = Twist::Zero();          // [m/s^2, rad/s^2] mean over the last period
  CableVector tension = CableVector::Zero();   // [N] true tensions (elastic + damping, >= 0)
  CableFlags slack{};                          // geometric length <= unstrained length (or broken)
  CableFlags broken{};                         // cable broken (fault injection, latched)
  CableVector length = CableVector::Zero();    // [m] l_i from A_i to B_i along the cable
  CableVector unstrained_length = CableVector::Zero();  // [m] s_i, winch to anchor, unstrained
  CableVector motor_angle = CableVector::Zero();        // [rad] true (unquantised) q
  CableVector motor_torque = CableVector::Zero();       // [N·m] torque the motors produce
  GeometryStatus geometry = GeometryStatus::kOk;        // IGM status at the end of the period

  MassProperties body;       // what the cables carry: platform + payload + plate, F_p
  double payload_mass = 0.0; // [kg] body.mass - cell.platform.mass (payload + carried plate)
  int attached_plate = -1;   // index in cell.plates of the carried plate, -1 = none
  PlateEvent plate_event = PlateEvent::kNone;
  int event_plate = -1;      // index in cell.plates the event refers to
  int last_placed_plate = -1;   // the plate released last (since reset), -1 = none yet
  Pose last_place_pose;         // its pose when released: top-face centre [m] and axes in F_b
  bool plate_contact = false;   // a magnet face rests on a plate (contact force > 0)
  bool home_stop_contact = false;  // the platform rests on the home stops (normal force > 0)

  Wrench external = Wrench::Zero();  // [N, N·m] at P, F_b: push + water jet + plate contact +
                                     // home stops
  Wrench push = Wrench::Zero();      // [N, N·m] at P, F_b: the injected push alone
  MagnetFlags magnets{};             // magnets energised
  bool water_jet = false;            // jet on
  double tool_axis_position = 0.0;   // [m] 0 .. stroke
  bool tool_axis_moving = false;     // still travelling towards its target
};

// Everything the plant reports at the end of a control period.
struct PlantOutput {
  std::uint64_t cycle = 0;   // periods simulated since reset
  double time = 0.0;         // [s] simulated time at the end of the period

  // Drives (DriveState).
  CableVector q = CableVector::Zero();       // [rad] encoders, quantised by encoder_resolution
  CableVector qdot = CableVector::Zero();    // [rad/s] motor speeds (true, unquantised)
  CableVector measured_torque = CableVector::Zero();  // [N·m] produced torque + noise
  CableFlags brake_engaged{};                // brake holding the motor
  CableFlags torque_saturated{};             // the command exceeded cell.drives[i].torque_limit
  CableFlags drive_fault{};                  // drive in fault (injected motor fault)
  bool sto = false;                          // safe torque off active

  // Force sensors (CableTension); absent when !cell.force_sensors.present.
  std::optional<CableVector> sensor_tension;  // [N] clipped to 0 .. cell.force_sensors.range
  CableFlags sensor_over_range{};             // the true reading exceeded the range

  PlantTruth truth;
};

}  // namespace cdpr
