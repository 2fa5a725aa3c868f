#include "cdpr/trajectory/arc_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cdpr {

namespace {

// A step that may be part of a fitted run.
bool is_chord(const PlanStep& st) {
  return st.kind == StepKind::kMotion && st.segment.kind == SegmentKind::kLine && !st.duration &&
         st.blend_tolerance > 0.0 && st.segment.length > 0.0 && st.segment.rotation_vector.norm() <= 1e-12 &&
         st.segment.tool_start == st.segment.tool_end;
}

// `b` continues the run of `a` (same limits, tolerance, orientation and tool axis).
bool continues(const PlanStep& a, const PlanStep& b) {
  return a.limits.speed == b.limits.speed && a.limits.acceleration == b.limits.acceleration &&
         a.limits.jerk == b.limits.jerk && a.blend_tolerance == b.blend_tolerance &&
         a.segment.tool_end == b.segment.tool_start &&
         (a.segment.rotation_start - b.segment.rotation_start).cwiseAbs().maxCoeff() <= 1e-12 &&
         (a.segment.end - b.segment.start).norm() <= 1e-12;
}

struct ArcCandidate {
  Vec3 center = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double sweep = 0.0;
};

// Whether the vertices v[i..j] lie on one arc within `tolerance` (see the header).
bool fits(std::span<const Vec3> v, int i, int j, double tolerance, const ArcFitOptions& options, ArcCandidate& out) {
  const int mid = (i + j) / 2;
  Vec3 c;
  Vec3 n;
  if (!circle_through(v[static_cast<std::size_t>(i)], v[static_cast<std::size_t>(mid)], v[static_cast<std::size_t>(j)], c,
                      n)) {
    return false;
  }
  const Vec3 d0 = v[static_cast<std::size_t>(i)] - c;
  const double radius = d0.norm();
  const Vec3 e1 = d0 / radius;
  const Vec3 e2 = n.cross(e1);
  double previous = 0.0;
  double worst_vertex = 0.0;
  for (int k = i + 1; k <= j; ++k) {
    const Vec3 d = v[static_cast<std::size_t>(k)] - c;
    const double axial = n.dot(d);
    const Vec3 radial = d - n * axial;
    worst_vertex = std::max(worst_vertex, std::hypot(axial, radial.norm() - radius));
    double angle = std::atan2(e2.dot(d), e1.dot(d));
    if (angle < 0.0) angle += 2.0 * std::numbers::pi;
    if (k == j && angle < previous) angle += 2.0 * std::numbers::pi;  // a closing arc ends at 2 pi
    if (!(angle > previous)) return false;  // the run turns back or does not turn
    if (angle - previous >= std::numbers::pi) return false;
    // The chord's distance from the arc: its vertices' deviation plus its sagitta.
    const double half_chord = 0.5 * (v[static_cast<std::size_t>(k)] - v[static_cast<std::size_t>(k - 1)]).norm();
    const double sagitta = radius - std::sqrt(std::max(0.0, radius * radius - half_chord * half_chord));
    if (worst_vertex + sagitta > tolerance) return false;
    previous = angle;
  }
  if (previous > options.max_sweep || previous < options.min_sweep) return false;
  out.center = c;
  out.normal = n;
  out.sweep = previous;
  return true;
}

}  // namespace

void fit_arcs(std::span<const PlanStep> steps, std::vector<PlanStep>& merged, std::vector<int>& origin,
              const ArcFitOptions& options) {
  merged.clear();
  origin.clear();
  merged.reserve(steps.size());
  origin.reserve(steps.size());
  std::vector<Vec3> vertices;
  const int n = static_cast<int>(steps.size());
  int i = 0;
  while (i < n) {
    const PlanStep& first = steps[static_cast<std::size_t>(i)];
    // The run of chords starting at step i.
    int run_end = i;  // exclusive
    if (is_chord(first)) {
      run_end = i + 1;
      while (run_end < n && run_end - i < options.max_segments && is_chord(steps[static_cast<std::size_t>(run_end)]) &&
             continues(steps[static_cast<std::size_t>(run_end - 1)], steps[static_cast<std::size_t>(run_end)])) {
        ++run_end;
      }
    }
    const int count = run_end - i;
    int fitted = 0;  // segments replaced by the arc
    ArcCandidate best;
    if (count >= options.min_segments) {
      vertices.clear();
      vertices.push_back(first.segment.start);
      for (int k = i; k < run_end; ++k) vertices.push_back(steps[static_cast<std::size_t>(k)].segment.end);
      const double tolerance = options.tolerance_share * first.blend_tolerance;
      ArcCandidate candidate;
      for (int m = options.min_segments; m <= count; ++m) {
        if (!fits(vertices, 0, m, tolerance, options, candidate)) break;
        best = candidate;
        fitted = m;
      }
    }
    if (fitted == 0) {
      merged.push_back(first);
      origin.push_back(i);
      ++i;
      continue;
    }
    const PlanStep& last = steps[static_cast<std::size_t>(i + fitted - 1)];
    PlanStep arc = first;
    arc.segment = make_arc(first.segment.start, last.segment.end, best.center, best.normal, best.sweep,
                           first.segment.rotation_start, first.segment.rotation_start, first.segment.tool_start,
                           first.segment.tool_start, AngularScale{}, first.segment.line);
    arc.blend_tolerance = last.blend_tolerance;
    // Where each chord's line begins along the arc (chord lengths scaled to the arc length).
    double chords = 0.0;
    for (int k = i; k < i + fitted; ++k) chords += steps[static_cast<std::size_t>(k)].segment.length;
    arc.line_marks.clear();
    double along = 0.0;
    for (int k = i; k < i + fitted; ++k) {
      const PlanStep& chord = steps[static_cast<std::size_t>(k)];
      arc.line_marks.push_back(LineMark{arc.segment.length * along / chords, chord.line});
      along += chord.segment.length;
    }
    merged.push_back(arc);
    origin.push_back(i);
    i += fitted;
  }
}

}  // namespace cdpr
