#include "cdpr/control/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "cdpr/control/dynamic_feedforward.hpp"
#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/model/friction_model.hpp"

namespace cdpr {

namespace {

// Bisection steps of the controller-wrench saturation when the distribution is infeasible (TC2):
// the share of w_c is found within 2^-12.
constexpr int kWrenchSaturationIterations = 12;

MassSource default_mass_source(Architecture a, MassSource pce) {
  switch (a) {
    case Architecture::kPC1: return MassSource::kNone;
    case Architecture::kPC2: return MassSource::kPlatform;
    case Architecture::kPC2Plus: return MassSource::kKnown;
    case Architecture::kPC3: return MassSource::kEstimate;
    case Architecture::kPCE: return pce;
    case Architecture::kTC1:
    case Architecture::kTC2: return MassSource::kKnown;
  }
  return MassSource::kPlatform;
}

bool uses_tda(Architecture a) { return a == Architecture::kTC1 || a == Architecture::kTC2; }

bool hard_failure(GeometryStatus s) {
  return s == GeometryStatus::kInsideSheave || s == GeometryStatus::kDegenerate;
}

// Status priority: geometry > TDA > singular > missing tensions > ok.
ControlStatus worse(ControlStatus a, ControlStatus b) {
  auto rank = [](ControlStatus s) {
    switch (s) {
      case ControlStatus::kGeometryFailure: return 4;
      case ControlStatus::kTdaInfeasible: return 3;
      case ControlStatus::kSingularPose: return 2;
      case ControlStatus::kMissingTensions: return 1;
      case ControlStatus::kOk: return 0;
    }
    return 0;
  };
  return rank(a) >= rank(b) ? a : b;
}

}  // namespace

ControlCycle::ControlCycle(const CellModel& cell, const ControlCycleOptions& options)
    : cell_(cell), options_(options) {
  ControlSettings& c = cell_.control;
  if (options.architecture) c.architecture = *options.architecture;
  if (options.controller) c.controller = *options.controller;
  if (options.pd) c.pd = *options.pd;
  if (options.sml) c.sml = *options.sml;
  if (options.tda) c.tda = *options.tda;
  model_ = options.kinematic_model ? *options.kinematic_model : cell_.kinematic_model;
  if (!(c.rate > 0.0) || !std::isfinite(c.rate)) {
    throw std::invalid_argument("control cycle: cell " + cell_.name +
                                ": control.rate = " + std::to_string(c.rate) + " Hz, expected > 0");
  }
  period_ = 1.0 / c.rate;
  for (int i = 0; i < kCableCount; ++i) {
    const DriveParameters& d = cell_.drives[static_cast<std::size_t>(i)];
    if (!(d.winch_radius > 0.0) || !(d.gear_ratio > 0.0) || !(d.torque_limit > 0.0)) {
      throw std::invalid_argument("control cycle: cell " + cell_.name + ": drive " +
                                  std::to_string(i + 1) +
                                  ": winch_radius, gear_ratio and torque_limit must be > 0");
    }
    rho_(i) = d.length_per_radian();
    torque_limit_(i) = d.torque_limit;
    inertia_q_(i) = d.inertia;
  }
  const auto bounds = [&](double lo, double hi) {
    DistributionBounds b;
    b.lo.setConstant(lo);
    b.hi.setConstant(hi);
    b.lo_margin = b.lo;
    b.hi_margin = b.hi;
    if (options.tda_friction_margin) {
      for (int i = 0; i < kCableCount; ++i) {
        const double m = cell_.drives[static_cast<std::size_t>(i)].coulomb_friction / rho_(i);  // [N]
        if (b.hi(i) - b.lo(i) > 2.0 * m) {
          b.lo_margin(i) = b.lo(i) + m;
          b.hi_margin(i) = b.hi(i) - m;
        }
      }
    }
    return b;
  };
  operating_ = bounds(cell_.tension.distribution_min(), cell_.tension.distribution_max());
  stopping_ = bounds(cell_.tension.min, cell_.tension.max);
  use_bounds(operating_);
  if (uses_tda(c.architecture) && !(cell_.tension.distribution_max() > cell_.tension.distribution_min())) {
    throw std::invalid_argument("control cycle: cell " + cell_.name + ": tension.max - stop_reserve = " +
                                std::to_string(cell_.tension.distribution_max()) +
                                " N, expected > tension.min + stop_reserve");
  }
  if (c.architecture == Architecture::kTC1 && !(c.tension_loop_gain >= 0.0)) {
    throw std::invalid_argument("control cycle: control.tension_loop_gain = " +
                                std::to_string(c.tension_loop_gain) + " rad/N, expected >= 0");
  }
  if (options.pce_mass_source != MassSource::kKnown &&
      options.pce_mass_source != MassSource::kEstimate) {
    throw std::invalid_argument("control cycle: pce_mass_source must be kKnown or kEstimate");
  }
  mass_source_ = default_mass_source(c.architecture, options.pce_mass_source);
  pd_ = PdController(PdControllerGains::uniform(c.pd));
  if (c.controller == ControllerKind::kSML) {
    sml_ = SmlController(c.sml, period_, torque_limit_);
  }
  tension_filter_ = CableLowPassFilter(options.tension_filter_cutoff, period_);
  geometry_.reset(cell_);
  home_lengths_ = home_cable_lengths(cell_, model_);
  body_ = cell_.platform;
  previous_t_d_ = cell_.calibration_tensions;
  // TC2's elastic term closes a loop t_d -> q_d -> PD -> w_c -> t_d whose gain is the ratio of the
  // PD stiffness to the cable stiffness at the motor, Kp / (k rho^2), k = E S / (l + L_WA): 0.31 on
  // ROWC, about 60 on ROMP (stiff PD, long steel cables), where it would diverge. Only below 0.5.
  double loop_gain = 0.0;
  for (int i = 0; i < kCableCount; ++i) {
    const CableParameters& cable = cell_.cables[static_cast<std::size_t>(i)];
    const double k = cable.axial_stiffness() / (home_lengths_(i) + cable.dead_length);  // [N/m]
    loop_gain = std::max(loop_gain, c.pd.kp / (k * rho_(i) * rho_(i)));
  }
  tc2_elastic_ = c.architecture == Architecture::kTC2 && loop_gain < 0.5;
}

void ControlCycle::select_body(const ControlInput& in, ControlOutput& out) {
  if (in.payload && in.payload->valid && in.payload->mass > 0.0) {
    last_valid_payload_ = *in.payload;
    has_valid_payload_ = true;
  }
  out.mass_used = MassUsed::kPlatform;
  body_ = cell_.platform;
  switch (mass_source_) {
    case MassSource::kNone:
      out.mass_used = MassUsed::kNone;
      break;
    case MassSource::kPlatform:
      break;
    case MassSource::kKnown:
      if (in.known_mass && in.known_mass->mass > 0.0) {
        body_ = *in.known_mass;
        out.mass_used = MassUsed::kKnown;
      }
      break;
    case MassSource::kEstimate:
      if (has_valid_payload_) {
        const bool current = in.payload && in.payload->valid && in.payload->mass > 0.0;
        const double scale =
            cell_.platform.mass > 0.0 ? last_valid_payload_.mass / cell_.platform.mass : 1.0;
        body_.mass = last_valid_payload_.mass;
        body_.center_of_mass = last_valid_payload_.center_of_mass;
        body_.inertia_at_com = scale * cell_.platform.inertia_at_com;
        out.mass_used = current ? MassUsed::kEstimate : MassUsed::kLastValidEstimate;
      }
      break;
  }
  out.mass = out.mass_used == MassUsed::kNone ? 0.0 : body_.mass;
  out.center_of_mass = out.mass_used == MassUsed::kNone ? Vec3::Zero() : body_.center_of_mass;
}

void ControlCycle::use_bounds(const DistributionBounds& b) {
  t_min_ = b.lo;
  t_max_ = b.hi;
  t_min_margin_ = b.lo_margin;
  t_max_margin_ = b.hi_margin;
}

ControlStatus ControlCycle::prepare(const ControlInput& in, ControlOutput& out) {
  const Architecture arch = cell_.control.architecture;
  ControlStatus status = ControlStatus::kOk;
  use_bounds(in.stopping ? stopping_ : operating_);
  out.cycle = in.cycle;
  out.architecture = arch;
  out.controller = cell_.control.controller;
  out.tda_used = false;

  // 1. Desired joint motion (held on an IGM failure).
  out.geometry_status = compute_joint_reference(cell_, model_, home_lengths_, in.setpoint_pose,
                                                in.setpoint_twist, geometry_, reference_);
  if (hard_failure(out.geometry_status)) {
    status = ControlStatus::kGeometryFailure;
    if (!has_reference_) {
      // Nothing to hold yet: hold the measured position.
      reference_.angles = in.q;
      reference_.speeds.setZero();
      reference_.lengths = home_lengths_;
    }
  } else {
    has_reference_ = true;
  }
  out.l_d = reference_.lengths;
  out.qdot_d = reference_.speeds;
  out.qddot_d = has_previous_ ? CableVector((out.qdot_d - previous_qdot_d_) / period_)
                              : CableVector(CableVector::Zero());
  previous_qdot_d_ = out.qdot_d;
  has_previous_ = true;

  // 2. Measured tensions, filtered (PCE, TC1).
  if (in.measured_tensions) {
    out.tensions_filtered = tension_filter_.update(*in.measured_tensions);
  }

  // 3. Body and feedforward wrench.
  select_body(in, out);
  out.tau_da.setZero();
  out.tau_fc.setZero();
  out.tau_tension.setZero();
  out.tau_inertia.setZero();
  out.t_null.setZero();
  out.wrench_controller.setZero();
  out.wrench_total.setZero();
  out.wrench_feedforward.setZero();
  out.t_desired.setZero();
  if (mass_source_ != MassSource::kNone) {
    compute_platform_dynamics(body_, in.setpoint_pose, in.setpoint_twist, dynamics_);
    out.wrench_feedforward =
        required_cable_wrench(dynamics_, in.setpoint_acceleration, in.external_wrench);
    out.tau_fc = smoothed_friction_torque(cell_, out.qdot_d, cell_.control.friction_sign_speed);
  }

  // 4. Feedforward torques (PC2..PCE: W+; TC1: TDA; TC2: later, with w_c).
  if (mass_source_ != MassSource::kNone && arch != Architecture::kTC2) {
    if (arch == Architecture::kTC1) {
      out.wrench_total = out.wrench_feedforward;
      CableVector t_lo, t_hi;
      if (distribute(out.wrench_total, out, t_lo, t_hi) == TdaStatus::kOk) {
        out.t_desired = out.tda.tensions;
      } else {
        status = worse(status, ControlStatus::kTdaInfeasible);
        if (!pseudo_inverse_tensions(geometry_.W, out.wrench_total, out.t_desired)) {
          status = worse(status, ControlStatus::kSingularPose);
        }
        out.t_desired = out.t_desired.cwiseMax(t_min_).cwiseMin(t_max_);
      }
    } else if (!pseudo_inverse_tensions(geometry_.W, out.wrench_feedforward, out.t_desired)) {
      status = worse(status, ControlStatus::kSingularPose);
    }
    out.tau_da = rho_.cwiseProduct(out.t_desired);
  }

  // 5. Corrections of q_d.
  out.delta_l_E.setZero();
  out.delta_q_E.setZero();
  out.delta_q_t.setZero();
  if (arch == Architecture::kPCE) {
    if (options_.pce_tensions == PceTensions::kFeedforward) {
      out.delta_l_E = elastic_elongations(cell_, out.l_d, out.t_desired, cell_.calibration_tensions);
      out.delta_q_E = out.delta_l_E.cwiseQuotient(rho_);
    } else if (in.measured_tensions) {
      out.delta_l_E = elastic_elongations(cell_, out.l_d, out.tensions_filtered,
                                          cell_.calibration_tensions);
      out.delta_q_E = out.delta_l_E.cwiseQuotient(rho_);
    } else {
      status = worse(status, ControlStatus::kMissingTensions);
    }
  }
  if (tc2_elastic_) {
    // The motor angles at which the cables carry the distribution of the previous cycle.
    out.delta_l_E = elastic_elongations(cell_, out.l_d, previous_t_d_, cell_.calibration_tensions);
    out.delta_q_E = out.delta_l_E.cwiseQuotient(rho_);
  }
  if (arch == Architecture::kTC1) {
    if (in.measured_tensions) {
      const double k = cell_.control.tension_loop_gain;
      const double lim = cell_.control.tension_loop_limit;
      out.delta_q_t = (k * (out.t_desired - out.tensions_filtered)).cwiseMax(-lim).cwiseMin(lim);
    } else {
      status = worse(status, ControlStatus::kMissingTensions);
    }
  }
  out.q_d = reference_.angles + out.delta_q_E + out.delta_q_t;
  out.e_q = out.q_d - in.q;
  out.e_qdot = out.qdot_d - in.qdot;
  return status;
}

TdaStatus ControlCycle::distribute(const Wrench& wrench, ControlOutput& out, CableVector& t_lo,
                                   CableVector& t_hi) {
  TdaInput tin = make_tda_input(cell_, geometry_, wrench);
  out.tda_used = true;
  tin.t_min = t_min_margin_;
  tin.t_max = t_max_margin_;
  t_lo = t_min_margin_;
  t_hi = t_max_margin_;
  TdaStatus status = tda_.solve(tin, out.tda);
  if (status != TdaStatus::kOk && (t_min_margin_ != t_min_ || t_max_margin_ != t_max_)) {
    tin.t_min = t_min_;
    tin.t_max = t_max_;
    t_lo = t_min_;
    t_hi = t_max_;
    status = tda_.solve(tin, out.tda);
  }
  return status;
}

void ControlCycle::reset(const ControlInput& input, const std::optional<CableVector>& holding) {
  tda_.reset();
  geometry_.reset(cell_);
  has_previous_ = false;
  has_reference_ = false;
  has_valid_payload_ = false;
  tension_filter_ = CableLowPassFilter(options_.tension_filter_cutoff, period_);
  if (input.measured_tensions) tension_filter_.reset(*input.measured_tensions);
  // TC2: q_d starts at the IGM (the encoders are referenced at the calibration tensions).
  previous_t_d_ = cell_.calibration_tensions;
  ControlOutput out;
  (void)prepare(input, out);
  if (cell_.control.controller == ControllerKind::kSML) {
    CableVector tau0 = CableVector::Zero();
    if (cell_.control.architecture != Architecture::kTC2) {
      std::optional<CableVector> hold = holding;
      if (!hold && input.measured_tensions) hold = rho_.cwiseProduct(*input.measured_tensions);
      if (hold) tau0 = *hold - out.tau_da - out.tau_fc;
    }
    sml_.reset(out.e_q, out.e_qdot, tau0);
  }
  has_previous_ = false;  // qddot_d restarts at the first update
}

ControlStatus ControlCycle::update(const ControlInput& in, ControlOutput& out) {
  ControlStatus status = prepare(in, out);
  const Architecture arch = cell_.control.architecture;

  // Controller.
  out.controller_saturated = 0;
  if (cell_.control.controller == ControllerKind::kSML) {
    SmlOutput sml_out;
    (void)sml_.update(out.e_q, out.e_qdot, sml_out);
    out.tau_c = sml_out.tau_c;
    out.alpha = sml_out.alpha;
    out.sigma = sml_out.sigma;
    out.sigma_dot = sml_out.sigma_dot;
    out.controller_saturated = sml_out.saturated;
  } else {
    out.tau_c = pd_.update(out.e_q, out.e_qdot);
    out.alpha.setOnes();
    out.sigma.setZero();
    out.sigma_dot.setZero();
  }

  // Torque of the architecture.
  if (arch == Architecture::kTC2) {
    out.wrench_controller.noalias() = geometry_.W * out.tau_c.cwiseQuotient(rho_);
    out.wrench_total = out.wrench_feedforward + out.wrench_controller;
    CableVector t_lo = t_min_, t_hi = t_max_;
    if (distribute(out.wrench_total, out, t_lo, t_hi) == TdaStatus::kOk) {
      out.t_desired = out.tda.tensions;
    } else {
      status = worse(status, ControlStatus::kTdaInfeasible);
      // Saturate the controller's wrench: the largest share of w_c (bisection) for which the
      // distribution exists, so the tensions stay continuous at the edge of the feasible set
      // instead of jumping to clamped pseudo-inverse tensions (which let the platform go).
      if (distribute(out.wrench_feedforward, out, t_lo, t_hi) == TdaStatus::kOk) {
        out.t_desired = out.tda.tensions;
        double feasible = 0.0;
        double infeasible = 1.0;
        bool last_ok = true;
        for (int it = 0; it < kWrenchSaturationIterations; ++it) {
          const double share = 0.5 * (feasible + infeasible);
          last_ok = distribute(out.wrench_feedforward + share * out.wrench_controller, out, t_lo, t_hi) ==
                    TdaStatus::kOk;
          (last_ok ? feasible : infeasible) = share;
        }
        out.wrench_total = out.wrench_feedforward + feasible * out.wrench_controller;
        // The published distribution is the one applied.
        if (!last_ok) (void)distribute(out.wrench_total, out, t_lo, t_hi);
        out.t_desired = out.tda.tensions;
      } else {
        if (!pseudo_inverse_tensions(geometry_.W, out.wrench_total, out.t_desired)) {
          status = worse(status, ControlStatus::kSingularPose);
        }
        out.t_desired = out.t_desired.cwiseMax(t_min_).cwiseMin(t_max_);
      }
    }
    previous_t_d_ = out.t_desired;
    // Null-space part of the controller: t_c - W+ W t_c (W t_null = 0).
    const CableVector t_c = out.tau_c.cwiseQuotient(rho_);
    CableVector t_range;
    if (pseudo_inverse_tensions(geometry_.W, out.wrench_controller, t_range)) {
      out.t_null = t_c - t_range;
    } else {
      out.t_null.setZero();
    }
    out.tau_tension = rho_.cwiseProduct((out.t_desired + out.t_null).cwiseMax(t_lo).cwiseMin(t_hi));
    out.tau_inertia = inertia_q_.cwiseProduct(out.qddot_d);
    out.tau_unlimited = out.tau_tension + out.tau_fc + out.tau_inertia;
  } else {
    out.tau_unlimited = out.tau_c + out.tau_da + out.tau_fc;
  }

  // Torque limits.
  out.saturated = 0;
  for (int i = 0; i < kCableCount; ++i) {
    const double lim = torque_limit_(i);
    double tau = out.tau_unlimited(i);
    if (!std::isfinite(tau)) tau = 0.0;
    if (tau > lim) {
      tau = lim;
      out.saturated |= (1u << i);
    } else if (tau < -lim) {
      tau = -lim;
      out.saturated |= (1u << i);
    }
    out.tau(i) = tau;
  }
  out.status = status;
  return status;
}

const char* to_string(ControlStatus s) {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kGeometryFailure: return "inverse geometric model failed at the setpoint";
    case ControlStatus::kTdaInfeasible: return "tension distribution infeasible";
    case ControlStatus::kMissingTensions: return "measured tensions missing";
    case ControlStatus::kSingularPose: return "singular wrench matrix";
  }
  return "unknown";
}

const char* architecture_name(Architecture a) {
  switch (a) {
    case Architecture::kPC1: return "PC1";
    case Architecture::kPC2: return "PC2";
    case Architecture::kPC2Plus: return "PC2+";
    case Architecture::kPC3: return "PC3";
    case Architecture::kPCE: return "PCE";
    case Architecture::kTC1: return "TC1";
    case Architecture::kTC2: return "TC2";
  }
  return "unknown";
}

}  // namespace cdpr
