#include "cdpr/trajectory_service/part_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr::trajectory_service {

const char* to_string(PartEventKind kind) {
  switch (kind) {
    case PartEventKind::kPicked: return "picked";
    case PartEventKind::kPlaced: return "placed";
    case PartEventKind::kDropped: return "dropped";
  }
  return "unknown";
}

PartTracker::PartTracker(const CellModel& cell, double rate_hz, Options options)
    : cell_(&cell), rate_(rate_hz), options_(options) {}

void PartTracker::on_payload(const PayloadSample& sample) {
  const std::optional<PayloadSample> previous = latest_;
  latest_ = sample;
  if (!holding_) {
    before_ = sample;
    return;
  }
  if (!current_ || settled_) return;
  const auto settle = static_cast<std::uint64_t>(std::llround(options_.settle * rate_));
  if (!lifted_cycle_ || sample.cycle < *lifted_cycle_ + settle) return;
  // A run of valid estimates within the band; a gap (invalid estimates between) restarts it.
  const double band = std::max(options_.min_stable_band, options_.stable_band * std::abs(sample.mass));
  const bool contiguous = previous && sample.cycle <= previous->cycle + kMaxGapCycles;
  if (!run_start_ || !contiguous || std::abs(sample.mass - run_start_->mass) > band) {
    run_start_ = sample;
    return;
  }
  const auto stable = static_cast<std::uint64_t>(std::llround(options_.stable_time * rate_));
  if (sample.cycle >= run_start_->cycle + stable) {
    settled_ = true;
    settled_sample_ = sample;
  }
}

void PartTracker::start_pick(std::uint64_t cycle, std::int64_t stamp_ns, const Pose& pose, int line) {
  PartRecord r;
  r.id = next_id_++;
  r.kind = PartEventKind::kPicked;
  r.cycle = cycle;
  r.stamp_ns = stamp_ns;
  r.pick_pose = pose;
  r.program_line = line;
  double best = std::numeric_limits<double>::infinity();
  for (const Plate& plate : cell_->plates) {
    const double d = (plate.position.head<2>() - pose.position.head<2>()).norm();
    if (d < best && d <= std::max(0.5 * plate.size.head<2>().norm(), 0.05)) {
      best = d;
      r.plate_id = plate.id;
      r.category = plate.category;
    }
  }
  current_ = std::move(r);
  lifted_cycle_.reset();
  pick_published_ = false;
  run_start_.reset();
  settled_ = false;
  settled_sample_.reset();
}

void PartTracker::estimate(PartRecord& record) const {
  const std::optional<PayloadSample>& after = settled_ ? settled_sample_ : latest_;
  if (!before_ || !after || after->cycle <= before_->cycle) return;
  const double m = after->mass - before_->mass;
  if (!(m > 0.0) || !std::isfinite(m)) return;
  record.mass = m;
  record.mass_estimated = true;
  record.mass_settled = settled_;
  record.center_of_mass = (after->mass * after->center_of_mass - before_->mass * before_->center_of_mass) / m;
}

std::optional<PartRecord> PartTracker::poll_pick(std::uint64_t cycle) {
  if (pick_published_ || !current_) return std::nullopt;
  const auto timeout = static_cast<std::uint64_t>(std::llround(options_.timeout * rate_));
  if (!settled_ && cycle < current_->cycle + timeout) return std::nullopt;
  estimate(*current_);
  pick_published_ = true;
  return current_;
}

std::optional<PartRecord> PartTracker::finish(std::uint64_t cycle, std::int64_t stamp_ns, const Pose& pose,
                                              bool commanded_on, int line) {
  if (!current_) return std::nullopt;
  // The pick's estimate, or a settled one that came after an unsettled pick record.
  if (!pick_published_ || (settled_ && !current_->mass_settled)) {
    estimate(*current_);
    pick_published_ = true;
  }
  PartRecord r = *current_;
  r.id = next_id_++;
  r.kind = commanded_on ? PartEventKind::kDropped : PartEventKind::kPlaced;
  r.cycle = cycle;
  r.stamp_ns = stamp_ns;
  r.place_pose = pose;
  r.program_line = line;
  current_.reset();
  before_.reset();  // the next pick's reference is the first estimate after this release
  return r;
}

}  // namespace cdpr::trajectory_service
