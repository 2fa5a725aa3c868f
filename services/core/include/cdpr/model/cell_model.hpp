#pragma once
// The immutable model of one cell, built once from the cell file by the runtime loader
// (services/runtime: cdpr/runtime/config/cell_loader.hpp) and read by every algorithm.
// Units are SI; motor-side quantities unless stated; positions in the base frame F_b unless the
// name says _platform (platform frame F_p).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "cdpr/model/pose.hpp"
#include "cdpr/model/types.hpp"

namespace cdpr {

enum class Architecture { kPC1, kPC2, kPC2Plus, kPC3, kPCE, kTC1, kTC2 };
enum class ControllerKind { kPD, kSML };
enum class TdaMethod {
  kPseudoInverse,       // t = W+ w
  kClosedForm,          // Pott's closed form around the median tension
  kClosedFormImproved,  // closed form re-solved without the saturated cables
  kBarycenter,          // area centroid of the feasible polygon
  kStiffnessOriented,   // SOTDA with the intermediate solution nu
};
enum class SotdaSelection { kCorners, kGrid };
enum class StopCategory {
  kSto,  // category 0: safe torque off and brakes at once
  kSs1,  // category 1: controlled constant-jerk deceleration, then STO and brakes
};
enum class StopProfileKind { kFixedWindow, kTimeOptimal };
enum class TensionSource { kForceSensors, kMotorTorques };

struct PulleyParameters {
  Vec3 swivel_axis = Vec3::UnitZ();     // z_i, unit, F_b: direction the cable travels along the
                                        // swivel axis as it arrives from the winch
  Vec3 reference_axis = Vec3::UnitX();  // unit, perpendicular to z_i: zero of the swivel angle
  double radius = 0.0;                  // [m] r_p, sheave groove radius; 0 = point exit
};

struct CableParameters {
  double young_modulus = 0.0;  // [Pa] E
  double cross_section = 0.0;  // [m^2] S
  double dead_length = 0.0;    // [m] L_WA, cable from the winch to the exit point A_i
  double damping = 0.0;        // [N·s/m] axial damping while taut (simulation)

  [[nodiscard]] double axial_stiffness() const { return young_modulus * cross_section; }  // [N]
};

struct DriveParameters {
  double winch_radius = 0.0;        // [m] r_w
  double gear_ratio = 1.0;          // N (motor turns per winch turn)
  double torque_limit = 0.0;        // [N·m] |tau| <= limit, motor side
  double nominal_torque = 0.0;      // [N·m]
  double nominal_speed = 0.0;       // [rad/s] motor side
  double inertia = 0.0;             // [kg·m^2] I_q, reflected to the motor shaft
  double coulomb_friction = 0.0;    // [N·m] F_c
  double viscous_friction = 0.0;    // [N·m·s/rad] F_v

  // [m/rad] cable length per motor radian, r_w / N.
  [[nodiscard]] double length_per_radian() const { return winch_radius / gear_ratio; }
};

// Mass, centre of mass and inertia of a rigid body attached to the platform.
struct MassProperties {
  double mass = 0.0;                          // [kg]
  Vec3 center_of_mass = Vec3::Zero();         // [m] in F_p, relative to P
  Mat3 inertia_at_com = Mat3::Zero();         // [kg·m^2] at the centre of mass, F_p axes
};

struct TensionLimits {
  double min = 0.0;          // [N] planning minimum (the tension distribution's t_min)
  double max = 0.0;          // [N] planning maximum (t_max)
  double slack_alarm = 0.0;  // [N] below: slack-cable safety cause
  double trip = 0.0;         // [N] above: over-tension safety cause
  // [N] kept at each bound for a stop: the tension distribution (TC1, TC2) and the planner's
  // workspace check work within [min + stop_reserve, max - stop_reserve] and a distribution
  // infeasible there stops the cell while the tensions are still inside [min, max], so that what
  // the tensions do until the brakes hold stays inside the bounds.
  double stop_reserve = 0.0;

  double distribution_min() const { return min + stop_reserve; }  // [N]
  double distribution_max() const { return max - stop_reserve; }  // [N]
};

struct MotionLimits {
  double linear_speed = 0.0;          // [m/s]
  double linear_acceleration = 0.0;   // [m/s^2]
  double linear_jerk = 0.0;           // [m/s^3]
  double angular_speed = 0.0;         // [rad/s]
  double angular_acceleration = 0.0;  // [rad/s^2]
  double angular_jerk = 0.0;          // [rad/s^3]
};

struct PdGains {
  double kp = 0.0;  // [N·m/rad] motor side
  double kd = 0.0;  // [N·m·s/rad]
};

// Sliding-mode / linear balancing controller (docs/design/control.md "Controllers"). Errors in degrees, motor side, as in
// the seed's tables: sigma = e_qdot + lambda e_q in [deg/s].
struct SmlGains {
  double lambda = 0.0;          // [1/s]
  double beta = 0.0;            // [-]
  double eps_sigma = 0.0;       // [deg/s]
  double eps_sigma_dot = 0.0;   // [deg/s^2]
  double k1 = 0.0;              // [N·m/s per (deg/s)^(alpha/(2-alpha))]
  double k2 = 0.0;              // [N·m/s per (deg/s^2)^alpha]
  double sigma_dot_filter_hz = 0.0;  // [Hz] cut-off of the sigma_dot low-pass filter
};

struct TdaSettings {
  TdaMethod method = TdaMethod::kBarycenter;
  SotdaSelection selection = SotdaSelection::kCorners;
  int grid_resolution = 100;                     // R of the R x R grid (analysis)
  double nu = 0.0;                               // intermediate solution, [0, 1)
  Vec3 disturbance_direction = Vec3::UnitY();    // d, unit, F_b
  Wrench probe_wrench = Wrench::Zero();          // [N, N·m] dw for delta_X = K^-1 dw
};

struct ControlSettings {
  double rate = 500.0;                       // [Hz] drive and control cycle
  Architecture architecture = Architecture::kPC2;
  ControllerKind controller = ControllerKind::kPD;
  PdGains pd;
  SmlGains sml;
  TdaSettings tda;
  double friction_sign_speed = 0.0;          // [rad/s] tanh(qdot / v) smoothing of sign(qdot)
  double tension_loop_gain = 0.0;            // [rad/N] TC1 correction dq_t = gain (t_d - t)
  double tension_loop_limit = 0.0;           // [rad] TC1 saturation of dq_t
};

struct EstimationSettings {
  KinematicModel model = KinematicModel::kPulleys;   // W used for mass and centre of mass
  TensionSource source = TensionSource::kForceSensors;
  double filter_cutoff = 0.0;        // [Hz] first-order low-pass on tensions
  double max_speed = 0.0;            // [m/s] validity: platform speed below this
  double max_acceleration = 0.0;     // [m/s^2] validity: platform acceleration below this
  double min_tension = 0.0;          // [N] validity: every cable above this
};

struct ForceSensors {
  bool present = false;
  double range = 0.0;        // [N] full scale
  double noise_sigma = 0.0;  // [N] standard deviation of the measurement noise
};

struct Magnet {
  Vec3 position_platform = Vec3::Zero();  // [m] magnet face centre in F_p
  double radius = 0.0;                    // [m] footprint radius (display, contact)
  double capacity = 0.0;                  // [kg] holding capacity
};

struct Plate {
  std::string id;
  std::string category;
  double mass = 0.0;                      // [kg]
  Vec3 size = Vec3::Zero();               // [m] x, y, z extent
  Vec3 position = Vec3::Zero();           // [m] centre of the plate's top face in F_b, at rest
  Vec3 center_of_mass_offset = Vec3::Zero();  // [m] centre of mass from the plate centre, plate axes
};

struct WaterJet {
  bool present = false;
  double pressure = 0.0;                  // [Pa]
  Wrench reaction = Wrench::Zero();       // [N, N·m] on the platform at P in F_b while on
  double ramp = 0.0;                      // [s] linear build-up after on / decay after off; 0: step
  int output = -1;                        // digital output index (M62-M65 P), -1 = none
};

struct ToolAxis {
  bool present = false;
  Vec3 direction_platform = Vec3::Zero(); // unit, F_p, direction of deployment
  double stroke = 0.0;                    // [m] 0 .. stroke
  double speed_limit = 0.0;               // [m/s]
};

struct StopSettings {
  StopProfileKind profile = StopProfileKind::kFixedWindow;
  double window = 0.0;              // [s] soft-stop window
  double jerk_limit = 0.0;          // [m/s^3]
  double deceleration_limit = 0.0;  // [m/s^2]
  double brake_delay = 0.0;         // [s] from STO to brakes holding
  StopCategory operator_stop = StopCategory::kSs1;     // operator e-stop
  StopCategory default_category = StopCategory::kSto;  // causes without a specific entry
  std::vector<std::pair<std::string, StopCategory>> categories;  // cause code -> category
  double safely_limited_speed = 0.0;  // [m/s] speed above which a stop is requested
  // Drive stop sequence on STO: false = torque off at once, the brakes hold brake_delay later;
  // true = each drive keeps its last torque until its brake holds, then removes it (brake
  // closing time of the drive), so no cable is released while the brakes close.
  bool torque_until_braked = false;
};

// Axis-aligned box in F_b that the platform centre P must stay inside (safety, planning, HMI).
struct WorkspaceBox {
  Vec3 min = Vec3::Zero();  // [m]
  Vec3 max = Vec3::Zero();  // [m]
};

struct SimulationSettings {
  int substeps = 10;                 // physics steps per control period
  double torque_noise_sigma = 0.0;   // [N·m] measured torque noise
  double encoder_resolution = 0.0;   // [rad] quantisation of q, 0 = none
  unsigned seed = 1;                 // noise generator seed
  double contact_tolerance = 0.0;    // [m] magnet-to-plate distance that counts as contact
};

struct CameraSettings {
  Vec3 position_platform = Vec3::Zero();  // [m] camera centre in F_p
  Mat3 rotation_platform = Mat3::Identity();  // camera axes (x right, y down, z forward) in F_p
  double vertical_fov = 0.0;              // [rad]
  std::string stream_url;                 // live image; empty = rendered view
};

struct HmiSettings {
  bool allow_anonymous_viewers = false;
  CameraSettings camera;
};

// A work coordinate system of a work piece (G54..G59.3, docs/gcode.md): a point p of the work
// piece is at origin + Rz(rotation) p in F_b.
struct WorkOffset {
  int system = 1;               // 1..9 = G54 G55 G56 G57 G58 G59 G59.1 G59.2 G59.3
  std::string work_piece;       // what it locates, e.g. "pane 1", "stand 1"
  Vec3 origin = Vec3::Zero();   // [m] F_b
  double rotation = 0.0;        // [rad] about z of F_b
};

// The full cell: geometry, cables, drives, platform, limits, control, stops and peripherals.
struct CellModel {
  std::string name;
  KinematicModel kinematic_model = KinematicModel::kPoints;  // IGM used for control

  CablePoints exit_points;        // [m] A_i in F_b (swivel point of the pulley)
  CablePoints anchors_platform;   // [m] pB_i in F_p
  std::array<PulleyParameters, kCableCount> pulleys;
  std::array<CableParameters, kCableCount> cables;
  std::array<DriveParameters, kCableCount> drives;

  MassProperties platform;        // the empty platform (seed: MP)
  Vec3 platform_size = Vec3::Zero();  // [m] bounding box (display, contact with plates)
  std::vector<std::pair<std::string, double>> named_loads;  // e.g. MPNC -> 266 kg (total mass)
  double payload_limit = 0.0;     // [kg] total payload the cell may carry

  TensionLimits tension;
  MotionLimits motion;
  MotionLimits cleaning_motion;   // optional process limits (ROWC cleaning), zero if unused
  WorkspaceBox workspace;

  ControlSettings control;
  EstimationSettings estimation;
  ForceSensors force_sensors;

  Pose home;                           // home pose
  CableVector calibration_tensions;    // [N] t_cal measured at home (pre-tensions)
  CableVector home_motor_angles;       // [rad] q_home

  std::vector<Magnet> magnets;
  std::vector<Plate> plates;
  std::vector<int> magnet_outputs;     // digital output index of each magnet (M62-M65 P)
  WaterJet water_jet;
  ToolAxis tool_axis;
  std::vector<WorkOffset> work_offsets;  // by system; systems not listed: origin 0, rotation 0

  StopSettings stop;
  SimulationSettings simulation;
  HmiSettings hmi;

  // Gravity, F_b [m/s^2].
  static Vec3 gravity() { return {0.0, 0.0, -9.81}; }
};

}  // namespace cdpr
