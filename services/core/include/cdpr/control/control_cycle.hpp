#pragma once
// One control cycle of the real-time loop (docs/design/control.md "Architectures"): desired joint motion from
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
//         delta_q_E = (N/r_w) delta_l_E, delta_l_E = (l_d + L_WA)(t - t_cal)/(E S), by default
//         with t = t_d = W+ w_ff, the tensions the feedforward asks for (Options::pce_tensions).
//         The textbook PCE uses the measured tensions; fed back through a stiff position loop they
//         form a unit-gain loop on the internal-tension modes (null(W)): a tension change
//         changes q_d by exactly the elongation that reproduces it, so those modes integrate noise
//         and drift (full ROMP stack, MP and MP+M1 along the test trajectory: a cable from 184 N
//         to 49 N within 2 s, safety stop). kMeasured keeps that variant (low-pass
//         Options::tension_filter_cutoff) for experiments.
//   TC1   tau = tau_c + tau_da + tau_fc with tau_da = (r_w/N) t_d, t_d = TDA(w_ff), and
//         q_d += delta_q_t = clamp(k_t (t_d - t), +-limit) (outer tension loop on the filtered
//         measured tensions; k_t = control.tension_loop_gain, limit = control.tension_loop_limit)
//   TC2   w_c = W (N/r_w) tau_c, w = I_p vdot_d + C v_d - w_g - w_e + w_c, t_d = TDA(w),
//         tau = tau_tension + tau_fc + tau_J with tau_tension = (r_w/N) clamp(t_d + t_null, t_min,
//         t_max) and tau_J = I_q qddot_d, the motor inertia of the desired joint acceleration
//         (tau_c enters through w_c; its null-space part t_null below).
//         tau_J is an addition to the textbook TC2: the torque that reaches the cable is tau minus
//         the winch's inertia and friction, and TC2 is there to deliver t_d in [t_min, t_max].
//         Without it ROWC's winches (I_q 5e-4 kg m^2, r_w/N 8 mm) take up to I_q a / rho^2 = 3.9 N
//         of cable tension per 0.5 m/s^2 of cable acceleration (closed loop with the plant, a
//         0.5 m move at the machine limits: lowest true tension 19.1 N without, 21.5 N with it).
//         Two more additions, both needed for the internal-tension modes (the 2
//         directions of null(W) that no platform wrench sees; measured on ROWC, see
//         control_cycle_closed_loop_test):
//          - q_d += delta_q_E(t_d): the elastic elongation (l_d + L_WA)(t_d - t_cal)/(E S) of the
//            previous cycle's distribution, so that q_d is the motor angle at which the cables
//            carry t_d (the encoders are referenced at the calibration tensions); only where the
//            loop t_d -> q_d -> PD -> t_d is contracting, Kp / (k rho^2) < 0.5 with
//            k = E S / (l_home + L_WA) (ROWC 0.31; ROMP about 60: off). Without it the
//            PD error never vanishes when the TDA moves the internal tensions away from t_cal
//            (ROWC, SOTDA nu = 0.9: 21 deg on the lower motors) and W of that error is a
//            spurious platform wrench (the platform rose 0.4-1 mm);
//          - t_null = (I - W+ W)(N/r_w) tau_c: the part of the controller torque that W drops.
//            With it every motor keeps its PD damping; without it the internal modes are damped
//            only by friction and cable damping (ROWC: zeta about 3 %), and a step of the TDA
//            (at start: calibration tensions -> SOTDA, -63 N on cables 2, 3, 6, 7) overshoots to
//            zero tension. W t_null = 0: the platform wrench is that of the TDA.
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

// The tensions PCE computes the cable elongation from.
enum class PceTensions : std::uint8_t {
  kFeedforward,  // t_d = W+ w_ff of the cycle (no feedback loop; works without force sensors)
  kMeasured,     // low-pass measured tensions (docs/design/control.md "Architectures"; marginal)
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
  PceTensions pce_tensions = PceTensions::kFeedforward;  // tensions of the PCE elongation
  double tension_filter_cutoff = 10.0;  // [Hz] low-pass of the measured tensions (PCE, TC1); 0 = none
  // TC1/TC2: distribute within [t_min + m, t_max - m], m_i = F_c,i N / r_w (the Coulomb friction
  // of motor i at the cable). A motor at rest sticks while |tau - (r_w/N) t| <= F_c, so the cable
  // tension of a torque-set cable is only known to +-m (ROWC: 6.25 N); with the margin the true
  // tension stays inside [t_min, t_max]. When the narrowed polygon is empty the cell's bounds are
  // used (infeasibility is still judged on the cell's bounds).
  bool tda_friction_margin = true;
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
  // A stop is under way (SafetyState STOPPING): TC1/TC2 distribute within [min, max], the
  // tension.stop_reserve_n kept until then is the stop's.
  bool stopping = false;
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
  CableVector delta_l_E = CableVector::Zero();   // [m] PCE elastic elongation (TC2: of t_d)
  CableVector delta_q_E = CableVector::Zero();   // [rad] PCE / TC2 correction (N/r_w) delta_l_E
  CableVector delta_q_t = CableVector::Zero();   // [rad] TC1 tension-loop correction
  CableVector e_q = CableVector::Zero();         // [rad] q_d - q
  CableVector e_qdot = CableVector::Zero();      // [rad/s] qdot_d - qdot

  // Torque terms [N·m], motor side, positive winds in
  CableVector tau_c = CableVector::Zero();       // controller
  CableVector tau_da = CableVector::Zero();      // dynamic feedforward (TC1: (r_w/N) t_d)
  CableVector tau_fc = CableVector::Zero();      // friction compensation
  CableVector tau_tension = CableVector::Zero(); // TC2: (r_w/N) clamp(t_d + t_null, t_min, t_max)
  CableVector tau_inertia = CableVector::Zero(); // TC2: I_q qddot_d, the winches' inertia
  CableVector t_null = CableVector::Zero();      // [N] TC2: null-space part of (N/r_w) tau_c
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
  // TDA of `wrench` within the friction-margin bounds, else the cell's; t_lo/t_hi = bounds used.
  TdaStatus distribute(const Wrench& wrench, ControlOutput& out, CableVector& t_lo, CableVector& t_hi);
  void select_body(const ControlInput& input, ControlOutput& out);

  CellModel cell_;             // copy with the overrides applied (non-RT construction)
  ControlCycleOptions options_;
  KinematicModel model_;
  MassSource mass_source_ = MassSource::kNone;
  double period_ = 0.002;      // [s]
  CableVector home_lengths_;   // [m]
  CableVector rho_;            // [m/rad] r_w / N
  CableVector inertia_q_;      // [kg·m^2] I_q of the drives, motor side
  CableVector torque_limit_;   // [N·m]
  // TC1/TC2 distribution bounds [N]: t_min_/t_max_ and with the friction margin, of this cycle:
  // `operating_` (within the stop reserve) or, while stopping, `stopping_` (the whole range).
  struct DistributionBounds {
    CableVector lo, hi, lo_margin, hi_margin;
  };
  DistributionBounds operating_, stopping_;
  void use_bounds(const DistributionBounds& b);
  CableVector t_min_, t_max_;
  CableVector t_min_margin_, t_max_margin_;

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
  CableVector previous_t_d_ = CableVector::Zero();  // [N] TC2: last distribution (delta_q_E)
  bool tc2_elastic_ = false;   // TC2 with delta_q_E(t_d) (loop gain Kp / (k rho^2) < 0.5)
  bool has_previous_ = false;
  bool has_reference_ = false;
};

[[nodiscard]] const char* to_string(ControlStatus status);
[[nodiscard]] const char* architecture_name(Architecture architecture);  // "PC1" ... "TC2"

}  // namespace cdpr
