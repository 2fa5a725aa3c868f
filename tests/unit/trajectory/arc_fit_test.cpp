// Arc fitting of chord polylines (arc_fit.hpp) and the feed it lets a chord program reach.
#include "cdpr/trajectory/arc_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <string>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

constexpr double kPi = std::numbers::pi;

// Vertices of a circle of radius r about c in the x-z plane, from its bottom, counterclockwise
// seen from -y, `chords` chords over `sweep`.
std::vector<Vec3> circle_vertices(const Vec3& c, double r, int chords, double sweep) {
  std::vector<Vec3> v;
  for (int k = 0; k <= chords; ++k) {
    const double th = sweep * k / chords;
    v.emplace_back(c.x() + r * std::sin(th), c.y(), c.z() - r * std::cos(th));
  }
  return v;
}

std::vector<PlanStep> chord_steps(const std::vector<Vec3>& v, double tolerance, double feed = 0.1) {
  std::vector<PlanStep> steps;
  for (std::size_t k = 1; k < v.size(); ++k) {
    PlanStep st;
    st.line = static_cast<int>(k);
    st.segment = make_line(v[k - 1], v[k], Mat3::Identity(), Mat3::Identity(), 0.0, 0.0, AngularScale{},
                           static_cast<int>(k));
    st.limits = {feed, 0.2, 1.0};
    st.blend_tolerance = tolerance;
    steps.push_back(st);
  }
  return steps;
}

TEST(ArcFit, ChordsOfACircleBecomeArcsOnThatCircle) {
  const Vec3 c(1.5, 0.35, 1.0);
  const auto steps = chord_steps(circle_vertices(c, 0.2, 628, 2.0 * kPi), 1e-4);
  std::vector<PlanStep> merged;
  std::vector<int> origin;
  fit_arcs(steps, merged, origin);
  // A full circle: at most 3/2 pi per arc, at most 512 chords per arc.
  ASSERT_GE(merged.size(), 2u);
  ASSERT_LE(merged.size(), 3u);
  EXPECT_EQ(origin.front(), 0);
  double sweep = 0.0;
  for (std::size_t k = 0; k < merged.size(); ++k) {
    const PathSegment& s = merged[k].segment;
    ASSERT_EQ(s.kind, SegmentKind::kArc) << k;
    EXPECT_LT((s.center - c).norm(), 1e-9) << k;
    EXPECT_NEAR(s.radius_start, 0.2, 1e-9);
    EXPECT_NEAR(s.radius_end, 0.2, 1e-9);
    EXPECT_EQ(merged[k].line, steps[static_cast<std::size_t>(origin[k])].line);
    EXPECT_EQ(merged[k].blend_tolerance, 1e-4);
    sweep += s.sweep;
    if (k + 1 < merged.size()) {
      EXPECT_LT((s.end - merged[k + 1].segment.start).norm(), 1e-12) << "the arcs join";
    }
  }
  EXPECT_NEAR(sweep, 2.0 * kPi, 1e-9);
  EXPECT_LT((merged.back().segment.end - steps.back().segment.end).norm(), 1e-12);
}

TEST(ArcFit, LeavesCornersLinesEventsAndExactStopsAlone) {
  std::vector<PlanStep> merged;
  std::vector<int> origin;
  // A square's corners are not an arc (tolerance 0.1 mm).
  const std::vector<Vec3> square = {{0, 0, 1}, {0.01, 0, 1}, {0.01, 0, 1.01}, {0, 0, 1.01}, {0, 0, 1.0005}};
  fit_arcs(chord_steps(square, 1e-4), merged, origin);
  EXPECT_EQ(merged.size(), 4u);
  // Collinear chords stay lines (they blend at the feed already).
  std::vector<Vec3> straight;
  for (int k = 0; k <= 20; ++k) straight.emplace_back(0.001 * k, 0.0, 1.0);
  fit_arcs(chord_steps(straight, 1e-4), merged, origin);
  EXPECT_EQ(merged.size(), 20u);
  // Exact stop (G61: tolerance 0): no fit.
  const auto arc = circle_vertices(Vec3(1.5, 0.35, 1.0), 0.2, 40, 0.4);
  fit_arcs(chord_steps(arc, 0.0), merged, origin);
  EXPECT_EQ(merged.size(), 40u);
  // An event between chords 20 and 21 splits the run: two arcs, the event kept in between.
  auto steps = chord_steps(arc, 1e-4);
  PlanStep event;
  event.kind = StepKind::kEvent;
  event.event = EventKind::kJetOn;
  steps.insert(steps.begin() + 20, event);
  fit_arcs(steps, merged, origin);
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].segment.kind, SegmentKind::kArc);
  EXPECT_EQ(merged[1].kind, StepKind::kEvent);
  EXPECT_EQ(origin[1], 20);
  EXPECT_EQ(merged[2].segment.kind, SegmentKind::kArc);
  EXPECT_EQ(origin[2], 21);
  // A feed change splits the run too.
  steps = chord_steps(arc, 1e-4);
  for (std::size_t k = 20; k < steps.size(); ++k) steps[k].limits.speed = 0.05;
  fit_arcs(steps, merged, origin);
  EXPECT_EQ(merged.size(), 2u);
  // Chords farther from a common circle than the tolerance: a wavy line stays lines.
  std::vector<Vec3> wavy;
  for (int k = 0; k <= 40; ++k) wavy.emplace_back(0.002 * k, 0.0, 1.0 + 0.0005 * std::sin(0.9 * k));
  fit_arcs(chord_steps(wavy, 1e-4), merged, origin);
  EXPECT_GT(merged.size(), 30u);
}

// The whole chain: a 200 mm radius circle written as 628 chords of 2 mm at F6000 with G64 P0.1
// on ROWC (1 m/s^3): blended chord by chord it crawled at about 2 mm/s (664 s); as arcs it runs
// at the feed, within the limits and within 0.1 mm of the programmed chords.
TEST(ArcFit, AChordCircleRunsAtTheFeedWithinTheTolerance) {
  const CellModel& cell = test::cell("rowc");
  const Vec3 c(1.5, 0.35, 1.0);
  const auto v = circle_vertices(c, 0.2, 628, 2.0 * kPi);
  std::string text = "G21 G90 G64 P0.1\nG1 X1500 Y350 Z800 F3000\n";
  char line[96];
  for (std::size_t k = 1; k < v.size(); ++k) {
    std::snprintf(line, sizeof line, "G1 X%.4f Z%.4f F6000\n", 1e3 * v[k].x(), 1e3 * v[k].z());
    text += line;
  }
  text += "M2\n";
  ProgramOptions options;
  options.start = cell.home;
  const LoadedProgram p = load_gcode_program(text, "chord-circle.ngc", cell, options);
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  const Trajectory& tr = *p.trajectory;
  std::vector<Vec3> polyline = {cell.home.position};
  polyline.insert(polyline.end(), v.begin(), v.end());
  const double circumference = 2.0 * kPi * 0.2;
  double max_speed = 0.0;
  double worst = 0.0;
  double time_on_circle = 0.0;
  int worst_line_offset = 0;
  int previous_line = 0;
  bool lines_monotonic = true;
  std::set<int> lines;
  TrajectorySample s;
  TrajectorySample prev;
  tr.sample(0.0, prev);
  const double dt = 1.0 / 500.0;
  for (double t = dt; t <= tr.duration(); t += dt) {
    tr.sample(t, s);
    const double speed = s.twist.head<3>().norm();
    max_speed = std::max(max_speed, speed);
    ASSERT_LE(s.acceleration.head<3>().norm(), cell.motion.linear_acceleration * 1.002 + 1e-9) << "t=" << t;
    ASSERT_LE(s.jerk.norm(), cell.motion.linear_jerk * 1.002 + 1e-9) << "t=" << t;
    ASSERT_LE((s.twist.head<3>() - prev.twist.head<3>()).norm(),
              cell.motion.linear_acceleration * dt * 1.01 + 1e-9) << "t=" << t;
    prev = s;
    // Distance to the programmed polyline (the approach line and the chords), and the line of
    // the nearest one (polyline segment k is program line k + 2).
    const Vec3& x = s.pose.position;
    double dist = 1e9;
    int nearest_line = 0;
    for (std::size_t k = 0; k < polyline.size() - 1; ++k) {
      const Vec3 ab = polyline[k + 1] - polyline[k];
      const double f = std::clamp((x - polyline[k]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      const double d = (x - (polyline[k] + f * ab)).norm();
      if (d < dist) {
        dist = d;
        nearest_line = static_cast<int>(k) + 2;
      }
    }
    worst = std::max(worst, dist);
    // The reported line is the chord being run (within one line at the chord ends).
    if (s.line > 0) {
      worst_line_offset = std::max(worst_line_offset, std::abs(s.line - nearest_line));
      lines_monotonic = lines_monotonic && s.line >= previous_line;
      previous_line = s.line;
      lines.insert(s.line);
    }
    if (x.z() > 0.8 + 1e-4 || std::abs(x.x() - 1.5) > 1e-4) time_on_circle += dt;
  }
  std::printf("[arc-fit] chord circle: %.2f s on the circle (%.2f s at the feed), max speed %.4f m/s, "
              "max deviation %.4f mm\n",
              time_on_circle, circumference / 0.1, max_speed, 1e3 * worst);
  EXPECT_GT(max_speed, 0.1 * 0.999);
  EXPECT_LE(max_speed, 0.1 * 1.001);
  EXPECT_LT(time_on_circle, 1.25 * circumference / 0.1);
  EXPECT_LE(worst, 1e-4 * (1.0 + 1e-6));
  EXPECT_LE(worst_line_offset, 1) << "the line reported along the arcs is the chord's";
  EXPECT_TRUE(lines_monotonic);
  EXPECT_GE(lines.size(), v.size() - 1) << "every chord's line is reported while it runs";
}

}  // namespace
}  // namespace cdpr
