#pragma once
// Part traceability of pick-and-place (ROCKET brief): from the magnets' holding flags of IoState,
// a pick is the rising edge of "any magnet holding", a place the falling edge while the magnets
// are commanded off, a drop the falling edge while a magnet is still commanded on. The plate is the
// cell plate whose top-face centre is nearest (in x, y) to the platform at the pick; the mass and
// centre of mass are those of the change of PayloadEstimate across the pick: from the last valid
// estimate before the pick to the first settled one after it, i.e. once the valid estimates (from
// `settle` after the lift-off on: the platform `lift_off` away from its pick pose, the plate off
// its stand; before it the stand, not the cables, carries the plate and the estimate still reads
// the empty platform) have stayed within `stable_band` of each other for `stable_time`
// (the lift's inertial forces and the filter's transient gone: a snapshot during the lift read
// 214 kg for a 122 kg plate), or the last one at the timeout (then flagged as not settled; the
// place or drop record then carries the settled estimate if one came later).
// Pure logic (no DDS, no I/O); called on events, never per cycle with allocation.

#include <cstdint>
#include <optional>
#include <string>

#include "cdpr/model/cell_model.hpp"

namespace cdpr::trajectory_service {

enum class PartEventKind : std::uint8_t { kPicked, kPlaced, kDropped };
[[nodiscard]] const char* to_string(PartEventKind kind);  // "picked", "placed", "dropped"

struct PartRecord {
  std::uint64_t id = 0;
  PartEventKind kind = PartEventKind::kPicked;
  std::uint64_t cycle = 0;        // drive cycle of the event
  std::int64_t stamp_ns = 0;      // [ns] drive stamp
  std::string plate_id;           // "" if no plate of the cell is near
  std::string category;
  double mass = 0.0;              // [kg] estimated plate mass (0 when no estimate)
  bool mass_estimated = false;    // a PayloadEstimate change gave the mass
  bool mass_settled = false;      // ... from settled estimates (false: the last one at the timeout)
  Vec3 center_of_mass = Vec3::Zero();  // [m] plate centre of mass in F_p
  Pose pick_pose;
  std::optional<Pose> place_pose;
  int program_line = 0;
};

struct PayloadSample {
  std::uint64_t cycle = 0;
  double mass = 0.0;               // [kg] total
  Vec3 center_of_mass = Vec3::Zero();  // [m] F_p
};

class PartTracker {
 public:
  struct Options {
    double lift_off = 0.01;     // [m] from the pick pose: the plate is off its stand
    double settle = 0.5;        // [s] after the lift-off before the estimate is used
    double stable_time = 0.3;   // [s] the valid estimates within stable_band for this long
    double stable_band = 0.01;  // [-] of the total mass (at least min_stable_band)
    double min_stable_band = 3.0;  // [kg] (force-sensor noise: the ROMP estimate's std is ~1 kg)
    // [s] after the pick: publish with what is known. Long enough for a lift and a carry to the
    // first rest (the built-in pick-and-place program first dwells about 10 s after a pick).
    double timeout = 20.0;
  };
  PartTracker(const CellModel& cell, double rate_hz, Options options);
  explicit PartTracker(const CellModel& cell, double rate_hz) : PartTracker(cell, rate_hz, Options{}) {}

  // A valid PayloadEstimate (call whenever one arrives).
  void on_payload(const PayloadSample& sample);
  // Every cycle with the holding / commanded state (cheap when nothing changes). `pose` is
  // evaluated on an edge and, after a pick, every cycle until the lift-off. Returns a record when
  // an event completes (PICKED once settled or at the timeout, PLACED / DROPPED at the edge).
  template <class PoseFn>
  std::optional<PartRecord> update(std::uint64_t cycle, std::int64_t stamp_ns, bool holding,
                                   bool commanded_on, int program_line, PoseFn&& pose) {
    std::optional<PartRecord> out;
    if (holding && !holding_) {
      start_pick(cycle, stamp_ns, pose(), program_line);
    } else if (!holding && holding_) {
      out = finish(cycle, stamp_ns, pose(), commanded_on, program_line);
    }
    holding_ = holding;
    if (holding && current_ && !lifted_cycle_ &&
        (pose().position - current_->pick_pose.position).norm() >= options_.lift_off) {
      lifted_cycle_ = cycle;
    }
    if (!out) out = poll_pick(cycle);
    return out;
  }
  [[nodiscard]] bool holding() const { return holding_; }

 private:
  void start_pick(std::uint64_t cycle, std::int64_t stamp_ns, const Pose& pose, int line);
  std::optional<PartRecord> poll_pick(std::uint64_t cycle);
  std::optional<PartRecord> finish(std::uint64_t cycle, std::int64_t stamp_ns, const Pose& pose,
                                   bool commanded_on, int line);
  void estimate(PartRecord& record) const;

  const CellModel* cell_;
  double rate_;
  static constexpr std::uint64_t kMaxGapCycles = 5;  // [cycles] between valid estimates of one run
  Options options_;
  bool holding_ = false;
  std::optional<PayloadSample> before_;  // last valid estimate while nothing was held
  std::optional<PayloadSample> latest_;  // last valid estimate
  std::optional<PayloadSample> run_start_;  // first estimate of the current run within the band
  bool settled_ = false;                 // the current pick's estimate has settled
  std::optional<PayloadSample> settled_sample_;  // the estimate that completed the stable run
  std::optional<PartRecord> current_;    // the part on the magnets
  std::optional<std::uint64_t> lifted_cycle_;  // the current part's lift-off
  bool pick_published_ = true;
  std::uint64_t next_id_ = 1;
};

}  // namespace cdpr::trajectory_service
