#pragma once
// One control cycle of the real-time loop (control.md "Architectures"): desired joint motion from
// the setpoint, one PD or SML controller per motor, dynamic feedforward, friction compensation,
// cable-elongation compensation, tension distribution in the loop, torque limits.
//
// Architectures and the torque they send (every term is a named field of ControlOutput):
//   PC1   tau = tau_c
//   PC2   tau = tau_c + tau_da(platform)            + tau_fc
//   PC2+  tau = tau_c + tau_da(known total body)    + tau_fc   (ControlInput::known_mass; the
//                                                               platform if absent)
//   PC3   tau = tau_c + tau_da(estimated m, s_p)    + tau_fc   (ControlInput::payload; holds the
//                                                               last valid estimate, the platform
//                                                               before the first)
//   PCE   PC2+ (or PC3, Options::pce_mass_source) with q_d += delta_q_E,
//         delta_q_E = (N/r_w) delta_l_E, delta_l_E = (l_d + L_WA)(t - t_cal)/(E S) from the
//         measured tensions (low-pass Options::tension_filter_cutoff)
//   TC1   tau = tau_c + tau_da + tau_fc with tau_da = (r_w/N) t_d, t_d = TDA(w_ff), and
//         q_d += delta_q_t = clamp(k_t (t_d - t), +-limit) (outer tension loop on the filtered
//         measured tensions; k_t = control.tension_loop_gain, limit = control.tension_loop_limit)
//   TC2   w_c = W (N/r_w) tau_c, w = I_p vdot_d + C v_d - w_g - w_e + w_c, t_d = TDA(w),
//         tau = tau_tension + tau_fc with tau_tension = (r_w/N) t_d (tau_c enters through w_c).
// Then tau is clamped to +-torque_limit per drive (ControlOutput::saturated).
//
// Masses: PC2 uses cell.platform; PC2+, TC1, TC2 the known total body (ControlInput::known_mass,
// e.g. platform + grabbed plate) or the platform; PC3 the estimate with the platform's inertia
// scaled by m_hat / m_platform (the estimator does not observe the inertia).
// The external wrench estimate w_e (ROWC water jet) enters w_ff of every architecture but PC1.
//
// Controllers: PD gains per radian (cell loader converts), SML in the seed's degree units
// (sml_controller.hpp converts the errors). alpha is reported per motor (PD: 1, the linear law).
//
// Lifecycle: construct once from a CellModel (+ Options for experiments; all work buffers are
// members), reset() from the measured state before the first update (bumpless: the SML integrator
// starts at the torque that holds the measured load, filters start at the measured tensions), then
// update() every cycle. update() never throws and never allocates (fixed-size Eigen, std::optional
// of fixed-size types, no containers); control_cycle_test checks it under Eigen's malloc guard.

#include <cstdint>
#include <optional>

#include "cdpr/control/joint_reference.hpp"
#include "cdpr/control/pd_controller.hpp"
#include "cdpr/control/sml_controller.hpp"
#include "cdpr/estimation/low_pass_filter.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/tda/tension_distributor.hpp"

namespace cdpr {

// Which body the dynamic feedforward uses.
enum class MassSource {
  kNone,          // no feedforward (PC1)
  kPlatform,      // cell.platform
  kKnown,         // ControlInput::known_mass (falls back to the platform)
  kEstimate,      // ControlInput::payload (falls back to the last valid, then the platform)
};

// What the cycle actually used (ControlOutput::mass_used).
enum class MassUsed { kNone, kPlatform, kKnown, kEstimate, kLastValidEstimate };

// Payload estimate as delivered by the estimation service (PayloadEstimate topic).
struct PayloadState {
  double mass = 0.0;                   // [kg] total mass on the cables (platform included)
  Vec3 center_of_mass = Vec3::Zero();  // [m] in F_p relative to P
  bool valid = false;                  // estimator's validity flag (low dynamics, taut cables)
};

struct ControlCycleOptions {
  // Overrides of the cell's control settings (experiments); unset = the cell's value.
  std::optional<Architecture> architecture;
  std::optional<ControllerKind> controller;
  std::optional<KinematicModel> kinematic_model;   // IGM for q_d (default cell.kinematic_model)
  std::optional<PdGains> pd;
  std::optional<SmlGains> sml;
  std::optional<TdaSettings> tda;
  MassSource pce_mass_source = MassSource::kKnown;  // PCE on top of PC2+ (kKnown) or PC3 (kEstimate)
  double tension_filter_cutoff = 10.0;  // [Hz] low-pass of the measured tensions (PCE, TC1); 0 = none
};

struct ControlInput {
  std::uint64_t cycle = 0;                       // drive cycle answered
  CableVector q = CableVector::Zero();           // [rad] measured motor angles
  CableVector qdot = CableVector::Zero();        // [rad/s] measured motor speeds
  std::optional<CableVector> measured_tensions;  // [N] force sensors (PCE, TC1; reset)
  Pose setpoint_pose;                            // X_d in F_b
  Twist setpoint_twist = Twist::Zero();          // [m/s, rad/s] v_d in F_b
  Twist setpoint_acceleration = Twist::Zero();   // [m/s^2, rad/s^2] vdot_d in F_b
  std::optional<PayloadState> payload;           // PC3 (and PCE on PC3)
  std::optional<MassProperties> known_mass;      // PC2+, PCE, TC1, TC2: total body if known
  Wrench external_wrench = Wrench::Zero();       // [N, N·m] w_e estimate at P in F_b (ROWC jet)
};

enum class [[nodiscard]] ControlStatus {
  kOk,
  kGeometryFailure,   // IGM failed at the setpoint: the previous desired joint motion is held
  kTdaInfeasible,     // TC1/TC2: no feasible distribution; t_d = clamp(W+ w, t_min, t_max).
                      // A safety event (tda.blocking_cables names the cables)
  kMissingTensions,   // PCE/TC1 without measured tensions: that correction is zero this cycle
  kSingularPose,      // W W^T singular: tau_da = 0
};

struct ControlOutput {
  std::uint64_t cycle = 0;
  ControlStatus status = ControlStatus::kOk;
  Architecture architecture = Architecture::kPC1;
  ControllerKind controller = ControllerKind::kPD;

  // Desired joint motion
  CableVector l_d = CableVector::Zero();         // [m] IGM lengths at the setpoint
  CableVector q_d = CableVector::Zero();         // [rad] incl. delta_q_E and delta_q_t
  CableVector qdot_d = CableVector::Zero();      // [rad/s]
  CableVector qddot_d = CableVector::Zero();     // [rad/s^2] backward difference of qdot_d (info)
  CableVector delta_l_E = CableVector::Zero();   // [m] PCE elastic elongation
  CableVector delta_q_E = CableVector::Zero();   // [rad] PCE correction (N/r_w) delta_l_E
  CableVector delta_q_t = CableVector::Zero();   // [rad] TC1 tension-loop correction
  CableVector e_q = CableVector::Zero();         // [rad] q_d - q
  CableVector e_qdot = CableVector::Zero();      // [rad/s] qdot_d - qdot

  // Torque terms [N·m], motor side, positive winds in
  CableVector tau_c = CableVector::Zero();       // controller
  CableVector tau_da = CableVector::Zero();      // dynamic feedforward (TC1: (r_w/N) t_d)
  CableVector tau_fc = CableVector::Zero();      // friction compensation
  CableVector tau_tension = CableVector::Zero(); // TC2: (r_w/N) t_d
  CableVector tau_unlimited = CableVector::Zero();  // sum of the terms of the architecture
  CableVector tau = CableVector::Zero();         // sent to the drives, after the torque limits
  std::uint32_t saturated = 0;                   // bit i-1: tau_i clamped to the torque limit
  std::uint32_t controller_saturated = 0;        // bit i-1: SML anti-windup active

  // SML internals (PD: alpha = 1, sigma = sigma_dot = 0)
  CableVector alpha = CableVector::Ones();       // [-]
  CableVector sigma = CableVector::Zero();       // [deg/s]
  CableVector sigma_dot = CableVector::Zero();   // [deg/s^2]

  // Wrenches [N, N·m] at P in F_b
  Wrench wrench_feedforward = Wrench::Zero();    // I_p vdot + C v - w_g - w_e
  Wrench wrench_controller = Wrench::Zero();     // TC2: w_c = W (N/r_w) tau_c
  Wrench wrench_total = Wrench::Zero();          // TC2: w given to the TDA (TC1: w_ff)

  // Tension distribution (TC1, TC2)
  CableVector t_desired = CableVector::Zero();   // [N] t_d (PC: W+ w_ff, the feedforward's tensions)
  bool tda_used = false;
  TdaResult tda;                                 // full result of this cycle's distribution
  CableVector tensions_filtered = CableVector::Zero();  // [N] low-passed measured tensions

  // Body used by the feedforward
  MassUsed mass_used = MassUsed::kNone;
  double mass = 0.0;                             // [kg]
  Vec3 center_of_mass = Vec3::Zero();            // [m] F_p
  GeometryStatus geometry_status = GeometryStatus::kOk;
};

class ControlCycle {
 public:
  // Throws std::invalid_argument (field, value, range) on an unusable configuration.
  explicit ControlCycle(const CellModel& cell, const ControlCycleOptions& options = {});

  // Bumpless start from the measured state in `input` (q, qdot, tensions) at its setpoint.
  // holding_torque [N·m]: the torque the drives hold now (e.g. measured torque before the brakes
  // open); default (r_w/N) * measured tensions if given, else the feedforward alone.
  void reset(const ControlInput& input, const std::optional<CableVector>& holding_torque = {});

  [[nodiscard]] ControlStatus update(const ControlInput& input, ControlOutput& output);

  [[nodiscard]] const CellModel& cell() const { return cell_; }  // with the overrides applied
  [[nodiscard]] Architecture architecture() const { return cell_.control.architecture; }
  [[nodiscard]] ControllerKind controller() const { return cell_.control.controller; }
  [[nodiscard]] KinematicModel kinematic_model() const { return model_; }
  [[nodiscard]] const CableVector& home_lengths() const { return home_lengths_; }
  [[nodiscard]] double period() const { return period_; }
  [[nodiscard]] MassSource mass_source() const { return mass_source_; }

 private:
  // Everything up to (not including) the controller: q_d, feedforward, TDA for TC1.
  ControlStatus prepare(const ControlInput& input, ControlOutput& out);
  void select_body(const ControlInput& input, ControlOutput& out);

  CellModel cell_;             // copy with the overrides applied (non-RT construction)
  ControlCycleOptions options_;
  KinematicModel model_;
  MassSource mass_source_ = MassSource::kNone;
  double period_ = 0.002;      // [s]
  CableVector home_lengths_;   // [m]
  CableVector rho_;            // [m/rad] r_w / N
  CableVector torque_limit_;   // [N·m]
  CableVector t_min_, t_max_;  // [N]

  PdController pd_;
  SmlController sml_;
  CableLowPassFilter tension_filter_;
  TensionDistributor tda_;
  CableGeometry geometry_;
  JointReference reference_;
  PlatformDynamics dynamics_;
  MassProperties body_;
  PayloadState last_valid_payload_;
  bool has_valid_payload_ = false;
  CableVector previous_qdot_d_ = CableVector::Zero();
  bool has_previous_ = false;
  bool has_reference_ = false;
};

[[nodiscard]] const char* to_string(ControlStatus status);
[[nodiscard]] const char* architecture_name(Architecture architecture);  // "PC1" ... "TC2"

}  // namespace cdpr
