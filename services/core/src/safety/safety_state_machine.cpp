#include "cdpr/safety/safety_state_machine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace cdpr {
namespace {

constexpr double kNsPerS = 1e9;

double seconds(std::int64_t ns) { return static_cast<double>(ns) / kNsPerS; }
std::int64_t nanoseconds(double s) { return static_cast<std::int64_t>(std::llround(s * kNsPerS)); }

std::uint32_t code_key(SafetyCauseCode code, std::uint32_t subject) {
  return (static_cast<std::uint32_t>(code) << 24) | (subject & 0xFFFFFFu);
}

// Duration of a time-optimal stop from v0 (a0 = 0) under (j, a) [s].
double time_optimal_stop_duration(double v0, double j, double a) {
  if (v0 <= 0.0) {
    return 0.0;
  }
  if (v0 >= a * a / j) {
    return v0 / a + a / j;
  }
  return 2.0 * std::sqrt(v0 / j);
}

bool finite_pose(const Pose& p) { return p.position.allFinite() && p.rotation.allFinite(); }

}  // namespace

const char* to_string(ResetResult result) {
  switch (result) {
    case ResetResult::kNone: return "none";
    case ResetResult::kAccepted: return "accepted";
    case ResetResult::kNothingToReset: return "nothing to reset";
    case ResetResult::kRefusedCauseActive: return "refused: a cause is still present";
    case ResetResult::kRefusedStopInProgress: return "refused: the stop is still in progress";
    case ResetResult::kRefusedNoOperator: return "refused: no operator named";
  }
  return "?";
}

SafetyOptions SafetyOptions::from_cell(const CellModel& cell) {
  SafetyOptions o;
  const double five_cycles = 5.0 / cell.control.rate;  // [s] correctly rounded
  auto set = [&o](SafetyTopic topic, double deadline, bool monitored) {
    o.topic_deadline[static_cast<std::size_t>(topic)] = deadline;
    o.topic_monitored[static_cast<std::size_t>(topic)] = monitored;
  };
  set(SafetyTopic::kDriveState, five_cycles, true);
  set(SafetyTopic::kDriveCommand, five_cycles, true);
  set(SafetyTopic::kPlatformSetpoint, five_cycles, true);
  set(SafetyTopic::kCableTension, five_cycles, cell.force_sensors.present);
  set(SafetyTopic::kPayloadEstimate, 0.1, true);
  set(SafetyTopic::kTeleopCommand, 0.2, true);
  set(SafetyTopic::kPoseEstimate, 0.1, true);
  set(SafetyTopic::kControlStatus, five_cycles, true);
  o.service_monitored.fill(true);
  o.cable_failure = CableFailureOptions::from_cell(cell);
  o.safely_limited_speed = cell.stop.safely_limited_speed;
  o.safely_limited_angular_speed = 1.2 * cell.motion.angular_speed;
  if (cell.stop.profile == StopProfileKind::kFixedWindow) {
    o.ss1_window = cell.stop.window;
  } else {
    const double j = cell.stop.jerk_limit;
    const double a = cell.stop.deceleration_limit;
    o.ss1_window = time_optimal_stop_duration(o.safely_limited_speed + a * a / (2.0 * j), j, a) +
                   a / j;
  }
  return o;
}

std::size_t describe_reset(const SafetyOutput& out, std::span<char> buffer) {
  if (buffer.empty()) {
    return 0;
  }
  int n = 0;
  if (out.reset_result == ResetResult::kRefusedCauseActive && out.reset_blocking_cause >= 0 &&
      static_cast<std::size_t>(out.reset_blocking_cause) < out.cause_count) {
    std::array<char, 256> cause{};
    describe(out.causes[static_cast<std::size_t>(out.reset_blocking_cause)], cause);
    n = std::snprintf(buffer.data(), buffer.size(), "Reset refused: still present: %s",
                      cause.data());
  } else if (out.reset_result == ResetResult::kAccepted) {
    const std::string_view who = out.last_reset_by.view();
    n = std::snprintf(buffer.data(), buffer.size(), "Reset accepted from %.*s",
                      static_cast<int>(who.size()), who.data());
  } else {
    n = std::snprintf(buffer.data(), buffer.size(), "Reset %s", to_string(out.reset_result));
  }
  return n < 0 ? 0 : std::min(static_cast<std::size_t>(n), buffer.size() - 1);
}

SafetyStateMachine::SafetyStateMachine(const CellModel& cell, const SafetyOptions& options)
    : cell_(cell),
      options_(options),
      table_(cell),
      cable_failure_(options.cable_failure, std::max(cell.control.rate, 1.0)) {
  const auto fail = [&cell](const std::string& field, double value, const char* range) {
    throw std::invalid_argument("cell " + cell.name + ": safety options: " + field + " = " +
                                std::to_string(value) + ", expected " + range);
  };
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    if (options.topic_monitored[i] && !(options.topic_deadline[i] > 0.0)) {
      fail(std::string("topic_deadline[") + to_string(static_cast<SafetyTopic>(i)) + "]",
           options.topic_deadline[i], "> 0 s");
    }
  }
  if (!(options.safely_limited_speed > 0.0)) {
    fail("safely_limited_speed", options.safely_limited_speed, "> 0 m/s (stops.safely_limited_speed_m_s)");
  }
  if (!(options.safely_limited_angular_speed > 0.0)) {
    fail("safely_limited_angular_speed", options.safely_limited_angular_speed, "> 0 rad/s");
  }
  if (!(options.ss1_window > 0.0)) {
    fail("ss1_window", options.ss1_window, "> 0 s");
  }
  if (!(options.ss1_margin >= 0.0) || !(options.rest_hold >= 0.0) ||
      !(options.rest_cable_speed > 0.0) || !(options.speed_window > 0.0) ||
      !(options.pose_invalid_tolerance >= 0.0) || !(options.slack_arming_delay >= 0.0) ||
      !(options.startup_grace >= 0.0) || !(options.workspace_margin >= 0.0) ||
      !(options.payload_tolerance >= 0.0)) {
    fail("timing, speed or tolerance option", 0.0, "non-negative (rest_cable_speed, speed_window > 0)");
  }
  if (!(options.ss1_min_time >= 0.0 && options.ss1_min_time <= options.ss1_window)) {
    fail("ss1_min_time", options.ss1_min_time, "in [0, ss1_window] s");
  }
  if (cell.magnets.size() > kMaxMagnets) {
    fail("magnets", static_cast<double>(cell.magnets.size()), "<= 8");
  }
  for (int i = 0; i < kCableCount; ++i) {
    length_per_radian_(i) = cell.drives[static_cast<std::size_t>(i)].length_per_radian();
  }
}

void SafetyStateMachine::raise(SafetyCause cause, std::uint32_t subject, Group group,
                               const SafetyInput& in) {
  const std::uint32_t key = code_key(cause.code, subject);
  for (std::size_t i = 0; i < count_; ++i) {
    if (causes_[i].key == key) {
      raised_now_[i] = true;
      if (!causes_[i].active) {
        causes_[i].active = true;
        ++causes_[i].occurrences;
      }
      return;
    }
  }
  if (count_ >= kMaxSafetyCauses - 1) {
    // Last slot: one "list full" entry (STO) stands for every cause that does not fit.
    if (count_ == kMaxSafetyCauses - 1) {
      SafetyCause full;
      full.code = SafetyCauseCode::kOther;
      full.other = OtherReason::kCauseListFull;
      full.category = SafetyStopCategory::kSto;
      full.key = code_key(SafetyCauseCode::kOther, 0xFFFFFFu);
      full.group = kGroupEvent;
      full.cycle = in.cycle;
      full.stamp_ns = in.stamp_ns;
      causes_[count_] = full;
      ++count_;
    }
    raised_now_[kMaxSafetyCauses - 1] = true;
    return;
  }
  cause.category = table_.resolve(cause);
  cause.key = key;
  cause.group = group;
  cause.cycle = in.cycle;
  cause.stamp_ns = in.stamp_ns;
  cause.active = true;
  cause.occurrences = 1;
  cause.acknowledged = false;
  causes_[count_] = cause;
  raised_now_[count_] = true;
  ++count_;
}

bool SafetyStateMachine::check_finite(const SafetyInput& in) {
  bool ok = true;
  auto bad = [&](InputField field, int cable, Group skip) {
    SafetyCause c;
    c.code = SafetyCauseCode::kOther;
    c.other = OtherReason::kNonFiniteInput;
    c.field = field;
    c.cable = cable;
    raise(c, 0x100u | (static_cast<std::uint32_t>(field) << 4) | static_cast<std::uint32_t>(cable + 1),
          kGroupInternal, in);
    evaluated_[skip] = false;
    ok = false;
  };
  for (int i = 0; i < kCableCount; ++i) {
    if (!std::isfinite(in.drives.motor_speed(i))) {
      bad(InputField::kMotorSpeed, i, kGroupDrives);
    }
  }
  if (in.tensions) {
    for (int i = 0; i < kCableCount; ++i) {
      if (in.tensions->status[static_cast<std::size_t>(i)] != TensionStatus::kAbsent &&
          in.tensions->status[static_cast<std::size_t>(i)] != TensionStatus::kFault &&
          !std::isfinite(in.tensions->t(i))) {
        bad(InputField::kTension, i, kGroupTensions);
      }
    }
  }
  if (in.pose_estimate && in.pose_estimate->valid && !finite_pose(in.pose_estimate->pose)) {
    bad(InputField::kPoseEstimate, -1, kGroupPose);
    evaluated_[kGroupPoseValidity] = false;
  }
  if (in.setpoint && (!finite_pose(in.setpoint->pose) || !in.setpoint->twist.allFinite())) {
    bad(InputField::kSetpoint, -1, kGroupSetpoint);
  }
  if (in.payload && in.payload->valid &&
      !(std::isfinite(in.payload->mass) && std::isfinite(in.payload->payload_mass))) {
    bad(InputField::kPayload, -1, kGroupPayload);
  }
  return ok;
}

void SafetyStateMachine::check_liveness(const SafetyInput& in) {
  const std::int64_t now = in.stamp_ns;
  if (in.teleop_active && !teleop_was_active_) {
    teleop_since_ns_ = now;
  }
  teleop_was_active_ = in.teleop_active;
  for (std::size_t i = 0; i < kSafetyTopicCount; ++i) {
    const auto topic = static_cast<SafetyTopic>(i);
    if (!options_.topic_monitored[i] || (topic == SafetyTopic::kTeleopCommand && !in.teleop_active)) {
      continue;
    }
    const TopicInput& t = in.topics[i];
    const double deadline = options_.topic_deadline[i];
    std::int64_t since = t.last_seen_ns;
    double limit = deadline;
    if (topic == SafetyTopic::kTeleopCommand) {
      since = std::max(since, teleop_since_ns_);  // the teleop lease is its own grace
    } else if (since == kNeverSeen) {
      since = first_stamp_ns_;
      limit = std::max(deadline, options_.startup_grace);
    }
    const double age = seconds(now - since);
    if (t.deadline_missed || age > limit) {
      SafetyCause c;
      c.code = SafetyCauseCode::kDeadlineMissed;
      c.topic = topic;
      c.value = age > deadline ? age : -1.0;  // -1: reported by the middleware only
      c.limit = deadline;
      raise(c, static_cast<std::uint32_t>(i), kGroupLiveness, in);
    }
  }
  for (std::size_t i = 0; i < kSafetyServiceCount; ++i) {
    if (!options_.service_monitored[i]) {
      continue;
    }
    const ServiceInput& s = in.services[i];
    if (s.alive) {
      service_seen_[i] = true;
    }
    const bool lost = !s.alive && (service_seen_[i] || seconds(now - first_stamp_ns_) > options_.startup_grace);
    if (s.fault || lost) {
      SafetyCause c;
      c.code = SafetyCauseCode::kServiceLost;
      c.service = static_cast<SafetyService>(i);
      c.value = s.fault ? 1.0 : 0.0;
      raise(c, static_cast<std::uint32_t>(i), kGroupLiveness, in);
    }
  }
}

void SafetyStateMachine::check_drives(const SafetyInput& in) {
  for (int i = 0; i < kCableCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool powered = in.drives.enabled[k] && !in.drives.brake_engaged[k] && !in.drives.sto;
    if (powered && !powered_[k]) {
      powered_since_ns_[k] = in.stamp_ns;
    }
    powered_[k] = powered;
    if (in.drives.fault_bits[k] != 0u) {
      SafetyCause c;
      c.code = SafetyCauseCode::kDriveFault;
      c.cable = i;
      c.bits = in.drives.fault_bits[k];
      raise(c, k, kGroupDrives, in);
    }
  }
}

void SafetyStateMachine::check_tensions(const SafetyInput& in) {
  const TensionInput& tension = *in.tensions;
  std::array<bool, kCableCount> usable{};
  for (std::size_t k = 0; k < kCableCount; ++k) {
    const TensionStatus s = tension.status[k];
    usable[k] = s == TensionStatus::kOk || s == TensionStatus::kOutOfRange;
    if (s == TensionStatus::kFault && tension.from_sensors) {
      SafetyCause c;
      c.code = SafetyCauseCode::kSensorFault;
      c.cable = static_cast<int>(k);
      raise(c, k, kGroupTensions, in);
    }
  }
  CableFailureResult failure;
  cable_failure_.update(in.stamp_ns, tension.t, usable, failure);
  const double armed_ns = static_cast<double>(nanoseconds(options_.slack_arming_delay));
  for (int i = 0; i < kCableCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!usable[k]) {
      continue;
    }
    const double t = tension.t(i);
    if (t > cell_.tension.trip ||
        (tension.status[k] == TensionStatus::kOutOfRange && t >= cell_.tension.trip)) {
      SafetyCause c;
      c.code = SafetyCauseCode::kTensionHigh;
      c.cable = i;
      c.value = t;
      c.limit = cell_.tension.trip;
      raise(c, k, kGroupTensions, in);
    }
    if (failure.failed[k]) {
      SafetyCause c;
      c.code = SafetyCauseCode::kCableFailure;
      c.cable = i;
      c.value = t;
      c.reference = failure.reference(i);
      c.limit = options_.cable_failure.window;
      raise(c, k, kGroupTensions, in);
    } else if (powered_[k] &&
               static_cast<double>(in.stamp_ns - powered_since_ns_[k]) >= armed_ns &&
               t < cell_.tension.slack_alarm) {
      SafetyCause c;
      c.code = SafetyCauseCode::kTensionLow;
      c.cable = i;
      c.value = t;
      c.limit = cell_.tension.slack_alarm;
      raise(c, k, kGroupTensions, in);
    }
  }
}

void SafetyStateMachine::check_box(const Vec3& p, MotionSource source, const SafetyInput& in) {
  for (int k = 0; k < 3; ++k) {
    const double lo = cell_.workspace.min(k);
    const double hi = cell_.workspace.max(k);
    const bool below = p(k) < lo - options_.workspace_margin;
    const bool above = p(k) > hi + options_.workspace_margin;
    if (below || above) {
      SafetyCause c;
      c.code = SafetyCauseCode::kWorkspace;
      c.source = source;
      c.axis = k;
      c.value = p(k);
      c.limit = above ? hi : lo;
      c.reference = above ? lo : hi;
      raise(c, static_cast<std::uint32_t>(source), source == MotionSource::kSetpoint ? kGroupSetpoint : kGroupPose, in);
      return;  // one entry per source: the first axis out
    }
  }
}

void SafetyStateMachine::check_speed(double linear, double angular, MotionSource source,
                                     const SafetyInput& in) {
  const Group group = source == MotionSource::kSetpoint ? kGroupSetpoint : kGroupPose;
  const auto subject = static_cast<std::uint32_t>(source) * 2u;
  if (linear > options_.safely_limited_speed) {
    SafetyCause c;
    c.code = SafetyCauseCode::kSpeed;
    c.source = source;
    c.axis = 0;
    c.value = linear;
    c.limit = options_.safely_limited_speed;
    raise(c, subject, group, in);
  }
  if (angular > options_.safely_limited_angular_speed) {
    SafetyCause c;
    c.code = SafetyCauseCode::kSpeed;
    c.source = source;
    c.axis = 1;
    c.value = angular;
    c.limit = options_.safely_limited_angular_speed;
    raise(c, subject + 1u, group, in);
  }
}

void SafetyStateMachine::check_pose(const SafetyInput& in) {
  const PoseEstimateInput& pe = *in.pose_estimate;
  if (!pe.valid) {
    evaluated_[kGroupPose] = false;  // workspace / speed from the estimate: no news
    have_anchor_ = false;
    have_estimated_speed_ = false;
    if (pose_invalid_since_ns_ == kNeverSeen) {
      pose_invalid_since_ns_ = in.stamp_ns;
    }
    const double invalid_for = seconds(in.stamp_ns - pose_invalid_since_ns_);
    if (invalid_for > options_.pose_invalid_tolerance) {
      SafetyCause c;
      c.code = SafetyCauseCode::kPoseEstimate;
      c.value = invalid_for;
      c.limit = options_.pose_invalid_tolerance;
      raise(c, 0, kGroupPoseValidity, in);
    }
    return;
  }
  pose_invalid_since_ns_ = kNeverSeen;
  check_box(pe.pose.position, MotionSource::kPoseEstimate, in);
  if (pe.stamp_ns > last_pose_stamp_ns_) {
    last_pose_stamp_ns_ = pe.stamp_ns;
    if (!have_anchor_) {
      have_anchor_ = true;
      anchor_pose_ = pe.pose;
      anchor_stamp_ns_ = pe.stamp_ns;
    } else if (seconds(pe.stamp_ns - anchor_stamp_ns_) >= options_.speed_window) {
      const double dt = seconds(pe.stamp_ns - anchor_stamp_ns_);
      estimated_speed_ = (pe.pose.position - anchor_pose_.position).norm() / dt;
      const Mat3 dR = pe.pose.rotation * anchor_pose_.rotation.transpose();
      // Rotation angle from the trace (no allocation, robust near identity).
      const double cos_angle = std::clamp(0.5 * (dR.trace() - 1.0), -1.0, 1.0);
      estimated_angular_speed_ = std::acos(cos_angle) / dt;
      have_estimated_speed_ = true;
      anchor_pose_ = pe.pose;
      anchor_stamp_ns_ = pe.stamp_ns;
    }
  }
  if (have_estimated_speed_) {
    check_speed(estimated_speed_, estimated_angular_speed_, MotionSource::kPoseEstimate, in);
  }
}

void SafetyStateMachine::check_setpoint(const SafetyInput& in) {
  const SetpointInput& sp = *in.setpoint;
  check_box(sp.pose.position, MotionSource::kSetpoint, in);
  check_speed(sp.twist.head<3>().norm(), sp.twist.tail<3>().norm(), MotionSource::kSetpoint, in);
}

void SafetyStateMachine::check_payload(const SafetyInput& in) {
  const PayloadInput& pl = *in.payload;
  if (!pl.valid) {
    evaluated_[kGroupPayload] = false;
    return;
  }
  if (pl.mass > cell_.payload_limit + options_.payload_tolerance) {
    SafetyCause c;
    c.code = SafetyCauseCode::kPayload;
    c.payload_check = PayloadCheck::kPayloadLimit;
    c.value = pl.mass;
    c.limit = cell_.payload_limit;
    raise(c, 0, kGroupPayload, in);
  }
  double capacity = 0.0;  // [kg]
  std::uint32_t active = 0;
  for (std::size_t m = 0; m < cell_.magnets.size(); ++m) {
    if (in.magnet_on[m]) {
      capacity += cell_.magnets[m].capacity;
      ++active;
    }
  }
  if (active > 0 && pl.payload_mass > capacity + options_.payload_tolerance) {
    SafetyCause c;
    c.code = SafetyCauseCode::kPayload;
    c.payload_check = PayloadCheck::kMagnetCapacity;
    c.value = pl.payload_mass;
    c.limit = capacity;
    c.bits = active;
    raise(c, 1, kGroupPayload, in);
  }
}

bool SafetyStateMachine::at_rest(const SafetyInput& in) {
  bool slow = true;
  for (int i = 0; i < kCableCount; ++i) {
    const double v = std::abs(in.drives.motor_speed(i)) * length_per_radian_(i);  // [m/s]
    if (!(v < options_.rest_cable_speed)) {  // NaN: not at rest
      slow = false;
    }
  }
  if (!slow) {
    rest_since_ns_ = kNeverSeen;
    return false;
  }
  if (rest_since_ns_ == kNeverSeen) {
    rest_since_ns_ = in.stamp_ns;
  }
  return seconds(in.stamp_ns - rest_since_ns_) >= options_.rest_hold;
}

void SafetyStateMachine::handle_reset(const SafetyInput& in, SafetyOutput& out) {
  out.reset_result = ResetResult::kNone;
  out.reset_blocking_cause = -1;
  if (!in.requests.reset) {
    return;
  }
  const ResetRequest& r = *in.requests.reset;
  if (count_ == 0) {
    out.reset_result = ResetResult::kNothingToReset;
    return;
  }
  if (r.by.empty()) {
    out.reset_result = ResetResult::kRefusedNoOperator;
    return;
  }
  if (state_ == SafetyStateKind::kStopping) {
    out.reset_result = ResetResult::kRefusedStopInProgress;
    return;
  }
  for (std::size_t i = 0; i < count_; ++i) {
    if (causes_[i].active) {
      out.reset_result = ResetResult::kRefusedCauseActive;
      out.reset_blocking_cause = static_cast<int>(i);
      return;
    }
  }
  count_ = 0;
  state_ = SafetyStateKind::kNormal;
  escalated_ = false;
  last_reset_by_ = r.by;
  last_reset_cycle_ = in.cycle;
  last_reset_stamp_ns_ = in.stamp_ns;
  out.reset_result = ResetResult::kAccepted;
}

SafetyUpdateStatus SafetyStateMachine::update(const SafetyInput& in, SafetyOutput& out) {
  SafetyUpdateStatus status = SafetyUpdateStatus::kOk;
  raised_now_.fill(false);
  evaluated_.fill(false);
  evaluated_[kGroupEvent] = true;
  evaluated_[kGroupDrives] = true;
  evaluated_[kGroupLiveness] = true;
  evaluated_[kGroupInternal] = true;
  evaluated_[kGroupTensions] = in.tensions.has_value();
  evaluated_[kGroupPose] = in.pose_estimate.has_value();
  evaluated_[kGroupPoseValidity] = in.pose_estimate.has_value();
  evaluated_[kGroupSetpoint] = in.setpoint.has_value();
  evaluated_[kGroupPayload] = in.payload.has_value();
  evaluated_[kGroupTda] = in.tda_feasible.has_value();

  // The one clock.
  if (!started_) {
    started_ = true;
    first_stamp_ns_ = in.stamp_ns;
    last_cycle_ = in.cycle;
    last_stamp_ns_ = in.stamp_ns;
    state_ = SafetyStateKind::kNormal;
    if (options_.require_reset_at_startup) {
      SafetyCause c;
      c.code = SafetyCauseCode::kOther;
      c.other = OtherReason::kStartup;
      raise(c, 0, kGroupEvent, in);
    }
  } else if (in.cycle < last_cycle_ || in.stamp_ns < last_stamp_ns_) {
    SafetyCause c;
    c.code = SafetyCauseCode::kOther;
    c.other = OtherReason::kClockBackwards;
    c.value = seconds(in.stamp_ns);
    c.reference = seconds(last_stamp_ns_);
    raise(c, 0x200u, kGroupInternal, in);
    status = SafetyUpdateStatus::kInputRejected;
  }
  last_cycle_ = std::max(last_cycle_, in.cycle);
  last_stamp_ns_ = std::max(last_stamp_ns_, in.stamp_ns);

  if (!check_finite(in)) {
    status = SafetyUpdateStatus::kInputRejected;
  }

  if (in.requests.emergency_stop) {
    SafetyCause c;
    c.code = SafetyCauseCode::kEmergencyStop;
    c.category = in.requests.emergency_stop->category;
    c.operator_name = in.requests.emergency_stop->by;
    raise(c, static_cast<std::uint32_t>(c.category), kGroupEvent, in);
  }
  check_liveness(in);
  if (evaluated_[kGroupDrives]) {
    check_drives(in);
  }
  if (evaluated_[kGroupTensions]) {
    check_tensions(in);
  }
  if (evaluated_[kGroupPoseValidity]) {
    check_pose(in);
  }
  if (evaluated_[kGroupSetpoint]) {
    check_setpoint(in);
  }
  if (evaluated_[kGroupPayload]) {
    check_payload(in);
  }
  if (in.tda_feasible && !*in.tda_feasible) {
    SafetyCause c;
    c.code = SafetyCauseCode::kTdaInfeasible;
    raise(c, 0, kGroupTda, in);
  }

  // Conditions that were evaluated and not raised have cleared.
  for (std::size_t i = 0; i < count_; ++i) {
    SafetyCause& c = causes_[i];
    if (c.active && !raised_now_[i] && evaluated_[c.group]) {
      c.active = false;
      c.cleared_cycle = in.cycle;
      c.cleared_stamp_ns = in.stamp_ns;
    }
  }

  // Stop state machine.
  const bool rest = at_rest(in);
  SafetyStopCategory category = SafetyStopCategory::kNone;
  bool internal_fault = false;
  for (std::size_t i = 0; i < count_; ++i) {
    category = most_severe(category, causes_[i].category);
    internal_fault = internal_fault || (causes_[i].code == SafetyCauseCode::kOther &&
                                        (causes_[i].other == OtherReason::kNonFiniteInput ||
                                         causes_[i].other == OtherReason::kClockBackwards));
  }
  const std::int64_t now = last_stamp_ns_;
  const double time_limit = options_.ss1_window + options_.ss1_margin;
  switch (state_) {
    case SafetyStateKind::kNormal:
      if (category == SafetyStopCategory::kSto) {
        state_ = SafetyStateKind::kStopped;
        stop_started_ns_ = now;
      } else if (category == SafetyStopCategory::kSs1) {
        state_ = rest && options_.ss1_min_time <= 0.0 ? SafetyStateKind::kStopped
                                                      : SafetyStateKind::kStopping;
        stop_started_ns_ = now;
      }
      break;
    case SafetyStateKind::kStopping:
      if (category == SafetyStopCategory::kSto) {
        state_ = SafetyStateKind::kStopped;
        escalated_ = true;
      } else if (rest && seconds(now - stop_started_ns_) >= options_.ss1_min_time) {
        state_ = SafetyStateKind::kStopped;
      } else if (seconds(now - stop_started_ns_) > time_limit) {
        SafetyCause c;
        c.code = SafetyCauseCode::kOther;
        c.other = OtherReason::kStopTimeout;
        c.limit = time_limit;
        raise(c, 1, kGroupEvent, in);
        state_ = SafetyStateKind::kStopped;
        escalated_ = true;
        category = SafetyStopCategory::kSto;
      }
      break;
    case SafetyStateKind::kStopped:
    case SafetyStateKind::kFault:
      break;
  }
  if (internal_fault) {
    state_ = SafetyStateKind::kFault;
  }

  handle_reset(in, out);
  if (out.reset_result == ResetResult::kAccepted) {
    category = SafetyStopCategory::kNone;
  }
  if (in.requests.acknowledge) {
    for (std::size_t i = 0; i < count_; ++i) {
      causes_[i].acknowledged = true;
    }
    last_acknowledge_by_ = *in.requests.acknowledge;
  }

  out.seq = ++seq_;
  out.cycle = in.cycle;
  out.stamp_ns = in.stamp_ns;
  out.state = state_;
  out.stop_category = state_ == SafetyStateKind::kNormal ? SafetyStopCategory::kNone : category;
  switch (state_) {
    case SafetyStateKind::kNormal: out.drive_action = DriveAction::kRun; break;
    case SafetyStateKind::kStopping: out.drive_action = DriveAction::kSs1Decelerate; break;
    case SafetyStateKind::kStopped:
    case SafetyStateKind::kFault: out.drive_action = DriveAction::kStoBrake; break;
  }
  bool any_active = false;
  for (std::size_t i = 0; i < count_; ++i) {
    any_active = any_active || causes_[i].active;
  }
  out.latched = count_ > 0;
  out.reset_allowed = count_ > 0 && !any_active && state_ != SafetyStateKind::kStopping;
  out.stop_started_ns = state_ == SafetyStateKind::kNormal ? 0 : stop_started_ns_;
  out.stop_time_limit = time_limit;
  out.escalated = escalated_;
  out.last_reset_by = last_reset_by_;
  out.last_reset_cycle = last_reset_cycle_;
  out.last_reset_stamp_ns = last_reset_stamp_ns_;
  out.last_acknowledge_by = last_acknowledge_by_;
  std::copy_n(causes_.begin(), count_, out.causes.begin());
  out.cause_count = count_;
  return status;
}

}  // namespace cdpr
