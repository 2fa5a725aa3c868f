#include "cdpr/sim/fault_injector.hpp"

#include <cmath>
#include <string>

namespace cdpr::sim {
namespace {

std::string cable_name(int index) { return index < 0 ? "every cable" : "cable " + std::to_string(index + 1); }

}  // namespace

FaultInjector::FaultInjector(double period) : period_(period) {}

std::uint64_t FaultInjector::expiry(double duration, std::uint64_t cycle) const noexcept {
  if (!(duration > 0.0) || !std::isfinite(duration)) return 0;
  const auto cycles = static_cast<std::uint64_t>(std::ceil(duration / period_ - 1e-9));
  return cycle + (cycles > 0 ? cycles : 1);
}

void FaultInjector::clear_index(int index) noexcept {
  const auto u = static_cast<std::size_t>(index);
  faults_.cable_break[u] = false;
  faults_.stuck_sensor[u] = false;
  faults_.sensor_noise_sigma(index) = 0.0;
  faults_.motor_fault[u] = false;
  for (auto& kind : expiry_) kind[u] = 0;
}

FaultRequestResult FaultInjector::apply(const cdpr_SimCommand& command, std::uint64_t cycle,
                                        const Mat3& platform_rotation) {
  const int index = command.index;
  const bool all = index < 0;
  if (index >= kCableCount) {
    return {false, "index " + std::to_string(index) + " out of range, expected -1 .. " + std::to_string(kCableCount - 1)};
  }
  const std::uint64_t until = expiry(command.duration, cycle);
  const std::string lasting = until > 0 ? " for " + std::to_string(command.duration) + " s" : " until cleared";
  const auto for_each = [&](Kind kind, auto&& set) {
    for (int i = 0; i < kCableCount; ++i) {
      if (all || i == index) {
        set(i);
        expiry_[kind][static_cast<std::size_t>(i)] = until;
      }
    }
  };

  switch (command.fault) {
    case cdpr_SIM_FAULT_CABLE_BREAK:
      if (all) return {false, "CABLE_BREAK needs a cable index 0 .. 7"};
      for_each(kBreak, [&](int i) { faults_.cable_break[static_cast<std::size_t>(i)] = true; });
      return {true, cable_name(index) + " breaks (permanent in the plant)"};
    case cdpr_SIM_FAULT_STUCK_SENSOR:
      for_each(kStuck, [&](int i) { faults_.stuck_sensor[static_cast<std::size_t>(i)] = true; });
      return {true, "force sensor of " + cable_name(index) + " stuck" + lasting};
    case cdpr_SIM_FAULT_NOISY_SENSOR:
      if (!(command.noise_stddev > 0.0) || !std::isfinite(command.noise_stddev)) {
        return {false, "NOISY_SENSOR noise_stddev = " + std::to_string(command.noise_stddev) + " N, expected > 0"};
      }
      for_each(kNoisy, [&](int i) { faults_.sensor_noise_sigma(i) = command.noise_stddev; });
      return {true, "force sensor of " + cable_name(index) + " noisy, sigma " + std::to_string(command.noise_stddev) +
                        " N" + lasting};
    case cdpr_SIM_FAULT_MOTOR_FAULT:
      for_each(kMotor, [&](int i) { faults_.motor_fault[static_cast<std::size_t>(i)] = true; });
      return {true, "motor fault on drive " + (all ? std::string("of every cable") : std::to_string(index + 1)) + lasting};
    case cdpr_SIM_FAULT_PLATE_DROP:
      faults_.plate_drop = true;
      drop_expiry_ = until;
      drop_request_ = true;
      return {true, "plate drop" + lasting};
    case cdpr_SIM_FAULT_PUSH_WRENCH_RAMP: {
      const Vec3 force(command.wrench[0], command.wrench[1], command.wrench[2]);
      const Vec3 moment(command.wrench[3], command.wrench[4], command.wrench[5]);
      if (!force.allFinite() || !moment.allFinite() || !std::isfinite(command.ramp_rate) || command.ramp_rate < 0.0) {
        return {false, "PUSH_WRENCH_RAMP: wrench and ramp_rate must be finite, ramp_rate >= 0"};
      }
      const double magnitude = force.norm();
      if (magnitude == 0.0) {
        if (moment.norm() > 0.0) return {false, "PUSH_WRENCH_RAMP: a pure moment cannot be applied (zero force)"};
        faults_.push = PushFault{};
        push_expiry_ = 0;
        return {true, "push ended (zero wrench)"};
      }
      PushFault push;
      push.active = true;
      push.direction = force / magnitude;
      // The point (in F_b at the push start, kept fixed in F_p by the plant) whose moment arm gives
      // the moment component perpendicular to the force.
      push.point_platform = platform_rotation.transpose() * (force.cross(moment) / (magnitude * magnitude));
      push.max_force = magnitude;
      push.ramp_rate = command.ramp_rate > 0.0 ? command.ramp_rate * magnitude : magnitude * 1e9;  // [N/s]
      push.duration = until > 0 ? command.duration : 0.0;
      faults_.push = push;
      push_expiry_ = until;
      const double dropped = std::abs(moment.dot(push.direction));
      return {true, "push " + std::to_string(magnitude) + " N" +
                        (dropped > 1e-9 ? ", moment along the force dropped (" + std::to_string(dropped) + " N·m)" : "") +
                        lasting};
    }
    case cdpr_SIM_FAULT_CLEAR:
      if (all) {
        for (int i = 0; i < kCableCount; ++i) clear_index(i);
        faults_.push = PushFault{};
        faults_.plate_drop = false;
        push_expiry_ = 0;
        drop_expiry_ = 0;
        return {true, "every fault cleared (broken cables stay broken)"};
      }
      clear_index(index);
      return {true, "faults of " + cable_name(index) + " cleared"};
  }
  return {false, "unknown fault kind " + std::to_string(static_cast<int>(command.fault))};
}

void FaultInjector::update(std::uint64_t cycle) noexcept {
  for (int i = 0; i < kCableCount; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (expiry_[kStuck][u] != 0 && cycle >= expiry_[kStuck][u]) {
      faults_.stuck_sensor[u] = false;
      expiry_[kStuck][u] = 0;
    }
    if (expiry_[kNoisy][u] != 0 && cycle >= expiry_[kNoisy][u]) {
      faults_.sensor_noise_sigma(i) = 0.0;
      expiry_[kNoisy][u] = 0;
    }
    if (expiry_[kMotor][u] != 0 && cycle >= expiry_[kMotor][u]) {
      faults_.motor_fault[u] = false;
      expiry_[kMotor][u] = 0;
    }
    if (expiry_[kBreak][u] != 0 && cycle >= expiry_[kBreak][u]) {
      faults_.cable_break[u] = false;  // the plant keeps the cable broken
      expiry_[kBreak][u] = 0;
    }
  }
  if (push_expiry_ != 0 && cycle >= push_expiry_) {
    faults_.push = PushFault{};
    push_expiry_ = 0;
  }
  if (drop_expiry_ != 0 && cycle >= drop_expiry_) {
    faults_.plate_drop = false;
    drop_expiry_ = 0;
  }
}

bool FaultInjector::take_plate_drop_request() noexcept {
  const bool request = drop_request_;
  drop_request_ = false;
  return request;
}

}  // namespace cdpr::sim
