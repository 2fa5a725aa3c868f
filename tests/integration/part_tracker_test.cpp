// PartTracker (cdpr-trajectory's part traceability, pure logic): the plate's mass is taken from
// settled payload estimates, not from a snapshot during the lift.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory_service/part_tracker.hpp"

namespace cdpr::trajectory_service {
namespace {

constexpr double kRate = 500.0;  // [Hz] ROMP control rate

Pose at_first_plate(const CellModel& cell) {
  Pose p = cell.home;
  p.position.head<2>() = cell.plates.front().position.head<2>();
  return p;
}

// Feeds one cycle: a valid estimate of `mass` [kg] (unless nullopt) and the magnets' state.
std::optional<PartRecord> step(PartTracker& tracker, std::uint64_t cycle, std::optional<double> mass, bool holding,
                               const Pose& pose) {
  if (mass) tracker.on_payload(PayloadSample{cycle, *mass, Vec3::Zero()});
  return tracker.update(cycle, static_cast<std::int64_t>(cycle) * 2'000'000, holding, holding, 12,
                        [&] { return pose; });
}

// The platform `t` [s] after a pick at `pick`: at rest for 0.5 s (the magnets settle), then lifting
// at 50 mm/s (off the stand, PartTracker::Options::lift_off = 10 mm, at 0.7 s).
Pose during_lift(const Pose& pick, double t, double start = 0.5) {
  Pose p = pick;
  p.position.z() += std::min(0.2, 0.05 * std::max(0.0, t - start));
  return p;
}

// The estimate after a pick of a 122 kg plate on a 366 kg platform: invalid during the lift
// (0.5-1.2 s: too fast), then the filtered tensions' transient, 90 kg too high, decaying with 0.25 s.
std::optional<double> lifted_estimate(double t) {
  if (t < 0.5) return 366.0;  // the magnets hold, the cable tensions not yet taken up
  if (t < 1.2) return std::nullopt;
  return 488.0 + 90.0 * std::exp(-(t - 1.2) / 0.25) + 0.8 * std::sin(40.0 * t);
}

TEST(PartTracker, MassOfThePickIsTakenFromSettledEstimates) {
  const CellModel& cell = test::cell("romp");
  ASSERT_FALSE(cell.plates.empty());
  PartTracker tracker(cell, kRate);
  const Pose pose = at_first_plate(cell);
  std::uint64_t cycle = 1;
  for (; cycle < 500; ++cycle) ASSERT_FALSE(step(tracker, cycle, 366.0, false, pose));
  const std::uint64_t pick = cycle;
  std::optional<PartRecord> record;
  for (; cycle < pick + 10 * 500 && !record; ++cycle) {
    const double t = static_cast<double>(cycle - pick) / kRate;
    record = step(tracker, cycle, lifted_estimate(t), true, during_lift(pose, t));
  }
  ASSERT_TRUE(record) << "no pick record within 10 s";
  EXPECT_EQ(record->kind, PartEventKind::kPicked);
  EXPECT_EQ(record->plate_id, cell.plates.front().id);
  EXPECT_TRUE(record->mass_estimated);
  EXPECT_TRUE(record->mass_settled);
  EXPECT_NEAR(record->mass, 122.0, 3.0);
  // Published once the transient is within the band for the stable time: not at the first valid
  // estimate (1.2 s: 212 kg), and well before the timeout.
  const double published = static_cast<double>(cycle - 1 - pick) / kRate;  // [s] after the pick
  EXPECT_GT(published, 1.5);
  EXPECT_LT(published, 3.0);
}

TEST(PartTracker, UnsettledEstimatesArePublishedAtTheTimeoutAndFlagged) {
  const CellModel& cell = test::cell("romp");
  PartTracker tracker(cell, kRate);
  const Pose pose = at_first_plate(cell);
  std::uint64_t cycle = 1;
  for (; cycle < 500; ++cycle) ASSERT_FALSE(step(tracker, cycle, 366.0, false, pose));
  const std::uint64_t pick = cycle;
  std::optional<PartRecord> record;
  const auto horizon = static_cast<std::uint64_t>((PartTracker::Options{}.timeout + 2.0) * kRate);
  for (; cycle < pick + horizon && !record; ++cycle) {
    const double t = static_cast<double>(cycle - pick) / kRate;
    record = step(tracker, cycle, 488.0 + 30.0 * std::sin(2.0 * std::numbers::pi * 1.5 * t), true,
                  during_lift(pose, t));  // swinging
  }
  ASSERT_TRUE(record);
  EXPECT_FALSE(record->mass_settled);
  EXPECT_NEAR(static_cast<double>(cycle - 1 - pick) / kRate, PartTracker::Options{}.timeout, 0.01);
}

// The plate swings past the timeout (an unsettled pick record), then the estimate settles during
// the carry: the place record carries the settled mass.
TEST(PartTracker, APlaceAfterAnUnsettledPickCarriesTheEstimateThatSettledLater) {
  const CellModel& cell = test::cell("romp");
  PartTracker tracker(cell, kRate);
  const Pose pose = at_first_plate(cell);
  std::uint64_t cycle = 1;
  for (; cycle < 500; ++cycle) ASSERT_FALSE(step(tracker, cycle, 366.0, false, pose));
  const std::uint64_t pick = cycle;
  const auto swing_end = pick + static_cast<std::uint64_t>((PartTracker::Options{}.timeout + 1.0) * kRate);
  std::optional<PartRecord> picked;
  for (; cycle < swing_end + 2 * 500; ++cycle) {
    const double t = static_cast<double>(cycle - pick) / kRate;
    // (the magnets hold at the pick cycle; the estimate takes the plate up after it)
    const double mass = cycle == pick ? 366.0
                        : cycle < swing_end ? 488.0 + 30.0 * std::sin(2.0 * std::numbers::pi * 1.5 * t)
                                            : 488.0;
    if (auto r = step(tracker, cycle, mass, true, during_lift(pose, t))) picked = r;
  }
  ASSERT_TRUE(picked);
  EXPECT_FALSE(picked->mass_settled);
  EXPECT_GT(picked->mass, 0.0);
  const std::optional<PartRecord> placed = step(tracker, cycle++, 488.0, false, pose);
  ASSERT_TRUE(placed);
  EXPECT_EQ(placed->kind, PartEventKind::kPlaced);
  EXPECT_TRUE(placed->mass_settled);
  EXPECT_NEAR(placed->mass, 122.0, 1e-9);
}

// Picked on its stand, the plate stays there until the platform lifts: meanwhile the estimate
// reads the empty platform, steady (a settled run of 2.5 s). It is not taken for the plate's
// mass; the estimate after the lift-off is.
TEST(PartTracker, TheEstimateCountsFromTheLiftOffNotFromTheMagnetsSwitch) {
  const CellModel& cell = test::cell("romp");
  PartTracker tracker(cell, kRate);
  const Pose pose = at_first_plate(cell);
  std::uint64_t cycle = 1;
  for (; cycle < 500; ++cycle) ASSERT_FALSE(step(tracker, cycle, 366.0, false, pose));
  const std::uint64_t pick = cycle;
  std::optional<PartRecord> record;
  for (; cycle < pick + 10 * 500 && !record; ++cycle) {
    const double t = static_cast<double>(cycle - pick) / kRate;
    // On the stand for 3 s (the platform still), then lifted: the cables take the plate up.
    const double mass = t < 3.2 ? 366.4 : 488.0;
    record = step(tracker, cycle, mass, true, during_lift(pose, t, 3.0));
  }
  ASSERT_TRUE(record) << "no pick record within 10 s";
  EXPECT_TRUE(record->mass_settled);
  EXPECT_NEAR(record->mass, 488.0 - 366.4, 1e-9);  // from the estimate at the pick cycle
  const double published = static_cast<double>(cycle - 1 - pick) / kRate;  // [s] after the pick
  EXPECT_GT(published, 3.2 + 0.5);  // lift-off at 3.2 s + settle
}

TEST(PartTracker, PlaceAfterThePickEndsThePartAndRestartsTheReference) {
  const CellModel& cell = test::cell("romp");
  PartTracker tracker(cell, kRate);
  const Pose pose = at_first_plate(cell);
  std::uint64_t cycle = 1;
  for (; cycle < 500; ++cycle) (void)step(tracker, cycle, 366.0, false, pose);
  // The estimate takes up the plate after the pick (the tensions rise as the platform lifts).
  for (; cycle < 2000; ++cycle) (void)step(tracker, cycle, cycle < 600 ? 366.0 : 488.0, true, pose);
  const std::optional<PartRecord> placed = step(tracker, cycle++, 488.0, false, pose);
  ASSERT_TRUE(placed);
  EXPECT_EQ(placed->kind, PartEventKind::kPlaced);
  EXPECT_NEAR(placed->mass, 122.0, 1e-9);
  EXPECT_TRUE(placed->place_pose.has_value());
}

}  // namespace
}  // namespace cdpr::trajectory_service
