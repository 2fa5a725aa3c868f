#pragma once
// FaultInjector: turns SimCommand requests (idl/dds/sim.idl) into the plant's FaultInjection and
// expires faults that have a duration, on the drive clock.
//
// Mapping (index is 0-based, -1 = every cable / motor where that makes sense):
//   CABLE_BREAK       cable_break[index]; the plant latches it: the cable stays broken until the sim
//                     restarts (CLEAR only clears the request flag)
//   STUCK_SENSOR      stuck_sensor[index]: the force sensor holds its last reading (reported OK: it
//                     is for supervision to detect)
//   NOISY_SENSOR      sensor_noise_sigma[index] = noise_stddev [N] (> 0)
//   PUSH_WRENCH_RAMP  applied = wrench * min(1, ramp_rate t) (ramp_rate 0 = step). The plant pushes
//                     with a force at a point of the platform: the force is wrench[0..2], the point
//                     r = f x m / |f|^2 reproduces the moment component perpendicular to f; the
//                     moment component along f cannot be produced and is dropped (message says so).
//                     A zero force with a non-zero moment is rejected; an all-zero wrench ends the push.
//   PLATE_DROP        the carried plate falls (plate_drop; no plate can be picked while it is set);
//                     a plate attached at start with --load is dropped by the service
//   MOTOR_FAULT       motor_fault[index]: no torque, DRIVE_FAULT_MOTOR
//   CLEAR             every fault of `index` (-1: all faults, including the push and the plate drop)
// duration > 0: the fault clears itself after that many seconds of drive time.

#include <array>
#include <cstdint>
#include <string>

#include "cdpr/plant/plant_io.hpp"
#include "idl/dds/sim.h"

namespace cdpr::sim {

struct FaultRequestResult {
  bool accepted = false;
  std::string message;  // what was done or why it was rejected (for the log)
};

class FaultInjector {
 public:
  // `period` [s] of the drive cycle (durations -> cycles).
  explicit FaultInjector(double period);

  // Applies a request received at drive cycle `cycle`, the platform having the orientation
  // `platform_rotation` (F_p -> F_b; the push point is fixed in F_p). Event code: may allocate.
  FaultRequestResult apply(const cdpr_SimCommand& command, std::uint64_t cycle,
                           const Mat3& platform_rotation = Mat3::Identity());
  // Clears the faults whose duration has elapsed at `cycle`. Allocation-free.
  void update(std::uint64_t cycle) noexcept;

  [[nodiscard]] const FaultInjection& faults() const noexcept { return faults_; }
  // True once per PLATE_DROP request (the service drops a plate attached at start).
  [[nodiscard]] bool take_plate_drop_request() noexcept;

 private:
  enum Kind { kBreak, kStuck, kNoisy, kMotor, kKindCount };
  [[nodiscard]] std::uint64_t expiry(double duration, std::uint64_t cycle) const noexcept;
  void clear_index(int index) noexcept;

  double period_;
  FaultInjection faults_;
  std::array<std::array<std::uint64_t, kCableCount>, kKindCount> expiry_{};  // 0 = no expiry
  std::uint64_t push_expiry_ = 0;
  std::uint64_t drop_expiry_ = 0;
  bool drop_request_ = false;
};

}  // namespace cdpr::sim
