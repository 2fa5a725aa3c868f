#pragma once
// The plant simulator: the digital twin of the cell hardware (drives, winches, elastic unilateral
// cables over the cell's pulley model, 6-DoF platform, force sensors, encoders, brakes, STO,
// magnets and plates, water jet, tool axis, fault injection), configured only by the CellModel.
// The cdpr-sim service calls Plant::step() once per control period.
//
// Physics (docs/design/model.md "The plant"):
//  - platform: W t - I_p vdot - C v + w_e + w_g = 0 for the body platform + payload + carried
//    plate (combine()), v = [pdot; omega] in F_b;
//  - cables: g_i = L_WA,i + l_i(X) (IGM of the physics model), s_i = s_home,i - (r_w/N)(q_i -
//    q_home,i) (static_equilibrium.hpp), t_i = max(0, E S (g_i - s_i)/s_i + c_i (ldot_i + (r_w/N)
//    qdot_i)) while g_i > s_i, 0 when slack or broken (c_i = cell.cables[i].damping);
//  - motors: I_q qddot = tau - (r_w/N) t - F_v qdot - F_c sign(qdot) with Karnopp stick/slip: a
//    motor whose speed is within Options::stick_speed of zero stays at rest (qdot = 0 exactly)
//    while |tau - (r_w/N) t| <= F_c; a sliding motor whose speed crosses zero within a substep is
//    stopped there (friction cannot reverse the motion); no chattering at rest;
//  - drives: tau = clamp(command, +-torque_limit) when enabled, 0 when disabled, under STO or with a
//    motor fault; brakes engage cell.stop.brake_delay after STO, a brake request or a disable, hold
//    q fixed (qdot = 0) and release at once when the drive is enabled without STO or request; with
//    cell.stop.torque_until_braked an STO keeps each drive's last torque until its brake holds;
//  - water jet: cell.water_jet.reaction (F_b, at P) while on; tool axis: moves towards its target
//    at cell.tool_axis.speed_limit (instantaneous if 0), within 0 .. stroke (massless);
//  - plates: rest at their pose until picked. A plate is picked when energised magnets whose face
//    centre lies over the plate's footprint are within cell.simulation.contact_tolerance of its top
//    face (above or below it) and their capacities sum to at least its mass (otherwise kTooHeavy);
//    it then moves rigidly with the platform, and is released where it is (its place pose is kept)
//    when the capacity of its energised magnets falls short of its mass (magnets switched off) or
//    on the plate-drop fault. At most one plate is carried. No free fall, no floor.
//  - stands (Options::plate_contact): each plate's rest pose is its stand, a horizontal support
//    under the plate's footprint at its rest height. While carried, a plate lowered onto its own
//    stand is held up at the four corners of its face: unilateral spring-dampers on each corner's
//    depth below the stand (up to the plate's thickness; corners within kStandCapture of the
//    footprint), frictionless, so that a set-down hands the plate's weight over to the stand as
//    the platform comes down, and a pick takes it over as the platform lifts, instead of all at
//    once at the magnets' switch. Stiffness and damping as the plate contact's (contact frequency
//    0.1 / h, damping ratio 0.7), for the platform with the plate.
//  - contact (Options::plate_contact): each magnet face centre is a frictionless contact point
//    with the top face of the resting plates: a unilateral spring-damper along the plate normal
//    over the footprint, for penetrations up to contact_tolerance, so the platform rests on a plate
//    instead of passing through it. Stiffness and damping come from the options (defaults from the
//    substep: contact frequency 0.1 / h, damping ratio 0.7 for the empty platform).
//  - home stops (Options::home_stops, docs/design/calibration.md "Manual calibration"): centring seats the
//    platform rests on at the cell's home pose, modelled near it only (P within
//    kHomeStopCapture horizontally of the home position and at most kHomeStopDepth below it): a
//    unilateral spring-damper on the depth of P below the home height gives the normal force N;
//    while N > 0, centring springs-dampers on the horizontal offset and on the orientation error
//    act, their force limited to mu N and their moment to mu N r (friction of the seats,
//    home_stop_friction, home_stop_radius). Stiffness and damping as the plate contact's, for the
//    whole platform (rotational: times r^2).
//
// Integrator: classical Runge-Kutta 4 on the coupled state (p, orientation, v, q, qdot) at the
// substep h = 1 / (rate * substeps). The orientation uses a local exponential chart per substep,
// R = exp([phi]x) R_n with phidot = J_l(phi)^-1 omega (exact to O(h^4)), R re-orthonormalised
// after each substep. Discrete events (stick/slip mode, brake engagement, pick/drop, slack via
// max()) are decided at substep boundaries. Stability and order are proven by tests (energy bound
// without damping and friction, energy decay with damping, fourth-order convergence).
// Energy note: with the motors locked the lossless model is exactly conservative. With free
// motors, the cable model of docs/design/model.md "Elastic cables" (E S (g - s)/s at the platform, (r_w/N) t on the winch,
// s linear in q) is conservative only to first order in the strain eps = (g - s)/s:
// dE/dt = sum (r_w/N) qdot_i t_i eps_i / 2 (about 1e-3 relative); the tests check that balance.
//
// Real-time: step() is allocation-free (Eigen malloc guard test) and never throws.

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/model/water_jet_ramp.hpp"
#include "cdpr/plant/plant_io.hpp"
#include "cdpr/plant/static_equilibrium.hpp"

namespace cdpr {

struct PlantOptions {
  // IGM of the physics; default: cell.kinematic_model (ROMP: pulleys, ROWC: points).
  std::optional<KinematicModel> physics_model;
  // [rad/s] Karnopp band: a motor slower than this is at rest for the stick/slip decision.
  double stick_speed = 1e-4;
  // Magnet faces touch resting plates (unilateral contact); false: the platform passes through.
  bool plate_contact = true;
  // [N/m] contact stiffness per magnet face; 0 = automatic: m (0.1 / h)^2 / magnet count.
  double contact_stiffness = 0.0;
  // [N·s/m] contact damping per magnet face; < 0 = automatic: 2 * 0.7 * sqrt(k m) / magnet count.
  double contact_damping = -1.0;
  // Home stops: the platform rests on seats at the cell's home pose (off by default).
  bool home_stops = false;
  double home_stop_friction = 1.0;  // [-] mu of the seats (centring cones)
  double home_stop_radius = 0.5;    // [m] lever arm of the seats' friction moment
};

inline constexpr double kHomeStopCapture = 0.10;  // [m] horizontal reach of the home stops
inline constexpr double kStandCapture = 0.05;     // [m] beyond a stand's footprint a plate corner still rests on it
inline constexpr double kHomeStopDepth = 0.05;    // [m] deepest penetration that still counts

// The state the plant starts from (reset()).
struct PlantInitialState {
  Pose pose;                                        // platform pose
  Twist twist = Twist::Zero();                      // [m/s, rad/s]
  CableVector motor_angles = CableVector::Zero();   // [rad] q (true)
  CableVector motor_speeds = CableVector::Zero();   // [rad/s] qdot
  MassProperties payload;       // extra body rigidly attached to the platform (not a plate), F_p;
                                // mass 0 = none
  bool brakes_engaged = true;   // brakes hold the motors at the start
  double tool_axis_position = 0.0;  // [m]
  // Bit j: plate j is not on its stand (e.g. it is `payload`, attached at start): no contact, no pick.
  std::uint32_t absent_plates = 0;
};

// The initial state at rest at an equilibrium (brakes engaged by default).
[[nodiscard]] PlantInitialState initial_state(const EquilibriumState& equilibrium,
                                              const MassProperties& payload = {},
                                              bool brakes_engaged = true);

// Energy of the current state (diagnostics and tests), [J].
struct PlantEnergy {
  double platform_kinetic = 0.0;  // 1/2 v^T I_p v
  double motor_kinetic = 0.0;     // sum 1/2 I_q qdot^2
  double gravity = 0.0;           // -g . (m p + MS), zero at z = 0
  double elastic = 0.0;           // sum E S (g - s)^2 / (2 s) over taut cables
  double contact = 0.0;           // sum 1/2 k delta^2 over the contact points

  [[nodiscard]] double total() const {
    return platform_kinetic + motor_kinetic + gravity + elastic + contact;
  }
};

enum class StepResult {
  kOk,
  kGeometryError,  // the IGM failed (anchor inside a sheave, zero length): the state stopped at
                   // the last good substep
  kNonFinite,      // the state became non-finite: the state stopped at the last good substep
};

[[nodiscard]] const char* to_string(StepResult result);

// Plate state (one per cell.plates entry).
struct PlateState {
  Pose pose;                  // top-face centre [m] and plate axes, F_b (carried: follows P)
  bool carried = false;
  Pose relative;              // plate pose in F_p while carried
  std::uint32_t holding_magnets = 0;  // bit k: magnet k over the plate when it was picked
  bool absent = false;        // not in the cell (PlantInitialState::absent_plates)
};

class Plant {
 public:
  // Copies the cell (the model stays immutable), validates what the simulation needs and
  // preallocates every buffer. Throws std::invalid_argument naming the field, value and range.
  explicit Plant(const CellModel& cell, const PlantOptions& options = {});

  // Restarts from `initial`: plates at their rest positions, faults cleared (cables repaired),
  // noise generator reseeded with cell.simulation.seed, time and cycle zero.
  void reset(const PlantInitialState& initial);

  // Restarts at the home pose in static equilibrium for the empty platform (plus `payload`), with
  // the tensions closest to the calibration tensions that balance it (minimum_norm_tensions),
  // brakes engaged. Returns the status of the equilibrium (the reset is done in every case but
  // kGeometryError). Configuration code.
  [[nodiscard]] EquilibriumStatus reset_at_home(const MassProperties& payload = {});

  // The equilibrium at `pose` of the platform + `payload` with `tensions` [N], computed with the
  // plant's physics model (see equilibrium()). Configuration code.
  [[nodiscard]] EquilibriumStatus equilibrium(const Pose& pose, const MassProperties& payload,
                                              const CableVector& tensions, EquilibriumState& out,
                                              const EquilibriumOptions& options = {}) const;

  // Advances one control period 1 / cell.control.rate in cell.simulation.substeps RK4 substeps
  // with `input` held constant, and fills `output`. Allocation-free.
  [[nodiscard]] StepResult step(const PlantInput& input, PlantOutput& output);

  // Energy of the current state (allocation-free but not meant for the control cycle).
  [[nodiscard]] PlantEnergy energy() const;

  [[nodiscard]] const CellModel& cell() const { return cell_; }
  [[nodiscard]] KinematicModel physics_model() const { return model_; }
  [[nodiscard]] double period() const { return period_; }    // [s] control period
  [[nodiscard]] double substep() const { return h_; }        // [s] physics step
  [[nodiscard]] double time() const { return time_; }        // [s]
  [[nodiscard]] std::uint64_t cycle() const { return cycle_; }
  [[nodiscard]] const Pose& pose() const { return pose_; }
  [[nodiscard]] const Twist& twist() const { return twist_; }
  [[nodiscard]] const CableVector& motor_angles() const { return q_; }    // [rad] true
  [[nodiscard]] const CableVector& motor_speeds() const { return qdot_; } // [rad/s]
  [[nodiscard]] const CableVector& tensions() const { return tension_; }  // [N] true
  [[nodiscard]] const CableVector& home_unstrained_lengths() const { return s_home_; }  // [m]
  [[nodiscard]] const MassProperties& body() const { return body_; }
  [[nodiscard]] std::span<const PlateState> plates() const { return plates_; }
  [[nodiscard]] int attached_plate() const { return attached_plate_; }

  // State vector of the integrator: [p (3), phi (3), v (6), q (8), qdot (8)].
  static constexpr int kStateSize = 28;
  using StateVector = Eigen::Matrix<double, kStateSize, 1>;

 private:
  // Forces of one integrator state: tensions, wrenches and the dynamic terms of the platform.
  struct Forces {
    CableVector tension = CableVector::Zero();     // [N]
    CableVector unstrained = CableVector::Zero();  // [m]
    CableFlags slack{};
    Wrench cable = Wrench::Zero();                 // [N, N·m] W t
    Wrench external = Wrench::Zero();              // [N, N·m] jet + push + contact
    Wrench push = Wrench::Zero();                  // [N, N·m]
    bool contact = false;
    bool home_stop = false;                        // resting on the home stops (N > 0)
    bool stand = false;                            // the carried plate rests on its stand (N > 0)
    double contact_energy = 0.0;                   // [J]
    double elastic_energy = 0.0;                   // [J]
    PlatformDynamics dynamics;
    GeometryStatus status = GeometryStatus::kOk;
  };

  // Forces of the state `y` (orientation exp([phi]x) rotation_n) at time `t` [s]; const so that
  // energy() can use its own work buffers.
  void compute_forces(const StateVector& y, const Mat3& rotation_n, double t,
                      CableGeometry& geometry, Forces& forces) const;
  // Adds the wrench and energy of the carried plate's stand at `pose`, `v` to `forces`.
  void add_stand(const Pose& pose, const Twist& v, Forces& forces) const;
  // Adds the home stops' wrench and energy at `pose`, `v` to `forces` (Options::home_stops).
  void add_home_stop(const Pose& pose, const Twist& v, Forces& forces) const;
  // Derivative of `y` from the forces computed for it.
  void derivative(const StateVector& y, const Forces& forces, StateVector& dy) const;
  [[nodiscard]] StepResult substep_rk4(double t);
  void update_brakes(bool demand);
  // Stick/slip and brake modes at the start of a substep; returns true if a speed was zeroed.
  bool decide_motor_modes();
  void update_plates(const PlantIo& io, PlantTruth& truth);
  void release_plate(PlateEvent event, PlantTruth& truth);
  void update_body();
  void update_tool_axis(const PlantIo& io);
  [[nodiscard]] Wrench push_wrench(double t, const Mat3& rotation) const;
  [[nodiscard]] std::uint32_t magnets_over_plate(const PlantIo& io, const PlateState& plate,
                                                 const Plate& spec) const;
  [[nodiscard]] double capacity(std::uint32_t magnets_mask) const;  // [kg]
  void pack_state();
  void fill_output(const PlantInput& input, const Twist& twist_start, PlantOutput& output);

  const CellModel cell_;
  KinematicModel model_ = KinematicModel::kPoints;
  PlantOptions options_;
  double period_ = 0.0;  // [s]
  double h_ = 0.0;       // [s]
  int substeps_ = 1;
  int brake_delay_substeps_ = 0;
  double contact_k_ = 0.0;      // [N/m]
  double contact_c_ = 0.0;      // [N·s/m]
  double contact_depth_ = 0.0;  // [m] deepest penetration that still counts as contact
  double contact_omega_ = 0.0;  // [rad/s] contact frequency (stands: per platform + plate)
  double stop_k_ = 0.0;         // [N/m] home stops
  double stop_c_ = 0.0;         // [N·s/m]
  int magnet_count_ = 0;

  // Cell constants.
  CableVector rho_ = CableVector::Zero();        // [m/rad] r_w / N
  CableVector es_ = CableVector::Zero();         // [N] E S
  CableVector dead_ = CableVector::Zero();       // [m] L_WA
  CableVector damping_ = CableVector::Zero();    // [N·s/m]
  CableVector inertia_q_ = CableVector::Zero();  // [kg·m^2]
  CableVector fc_ = CableVector::Zero();         // [N·m]
  CableVector fv_ = CableVector::Zero();         // [N·m·s/rad]
  CableVector torque_limit_ = CableVector::Zero();  // [N·m]
  CableVector s_home_ = CableVector::Zero();     // [m]

  // State.
  Pose pose_;
  Twist twist_ = Twist::Zero();
  CableVector q_ = CableVector::Zero();
  CableVector qdot_ = CableVector::Zero();
  double time_ = 0.0;
  std::uint64_t cycle_ = 0;
  MassProperties payload_;
  MassProperties body_;
  CableFlags broken_{};
  CableFlags brake_engaged_{};
  std::array<int, kCableCount> brake_counter_{};  // substeps since the brake demand began
  std::vector<PlateState> plates_;
  int attached_plate_ = -1;
  int last_placed_plate_ = -1;
  Pose last_place_pose_;
  double tool_position_ = 0.0;  // [m]
  double tool_target_ = 0.0;    // [m]
  bool push_was_active_ = false;
  double push_start_ = 0.0;     // [s]
  CableVector sensor_last_ = CableVector::Zero();
  CableFlags sensor_was_stuck_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  // Per-period commands (held over the substeps).
  CableVector tau_ = CableVector::Zero();        // [N·m] produced torque
  CableFlags saturated_{};
  Wrench jet_ = Wrench::Zero();                  // [N, N·m] the jet's reaction of this period
  WaterJetRamp jet_ramp_;                        // build-up / decay (cell.water_jet.ramp)
  PushFault push_;
  bool magnets_hold_ = true;                     // false while the plate-drop fault is set
  MagnetFlags magnets_on_{};

  // Per-substep modes.
  CableFlags locked_{};                          // brake or stick: qdot = qddot = 0
  CableVector friction_sign_ = CableVector::Zero();

  // Work buffers.
  Mat3 rotation_n_ = Mat3::Identity();           // R_n of the current substep
  CableGeometry geometry_;
  Forces forces_;
  CableVector tension_ = CableVector::Zero();    // [N] at the current state
  StateVector y_ = StateVector::Zero();
  StateVector k1_ = StateVector::Zero();
  StateVector k2_ = StateVector::Zero();
  StateVector k3_ = StateVector::Zero();
  StateVector k4_ = StateVector::Zero();
  StateVector stage_ = StateVector::Zero();
};

}  // namespace cdpr
