#include "cdpr/trajectory/motion_planner.hpp"

#include <algorithm>
#include <cmath>

#include "cdpr/trajectory/arc_fit.hpp"
#include "cdpr/trajectory/corner_blend.hpp"
#include "cdpr/trajectory/look_ahead.hpp"

namespace cdpr {

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kInvalidLimits: return "invalid motion limits";
    case PlanStatus::kDurationTooShort: return "prescribed duration below the minimum duration";
    case PlanStatus::kProfileFailed: return "s-curve profile failed";
  }
  return "unknown";
}

namespace {

constexpr double kMinLength = 1e-9;  // [m] shorter motions are dropped
// Consecutive elements whose speed caps differ by less than this share form one piece (one
// s-curve, no forced zero-acceleration junction) with the lower cap: the caps of equal blends
// differ by rounding, and a run of blends cut into pieces of a few millimetres each would crawl.
constexpr double kCapMergeShare = 0.05;

struct SegmentInfo {
  int step = 0;
  PathLimits limits;
  double tolerance = 0.0;
  std::optional<double> duration;
};

// An action at a corner (after segment k; k = -1 before the first motion).
struct CornerAction {
  int after_segment = -1;
  int step = 0;
};

struct ElementLimits {
  double v = 0.0;
  double a = 0.0;
  double j = 0.0;
};

ElementLimits curved_limits(const PathLimits& base, double kappa, double kappa_rate) {
  ElementLimits lim{base.speed, base.acceleration, base.jerk};
  const double v = base.speed;
  const double normal_a = kappa * v * v;
  const double normal_j = kappa_rate * v * v * v + 3.0 * kappa * v * base.acceleration;
  if (normal_a <= 1e-3 * base.acceleration && normal_j <= 1e-3 * base.jerk) {
    return lim;
  }
  double cap = v;
  if (kappa > 0.0) cap = std::min(cap, std::sqrt(0.5 * base.acceleration / kappa));
  if (kappa_rate > 0.0) cap = std::min(cap, std::cbrt(0.25 * base.jerk / kappa_rate));
  lim.v = cap;
  lim.a = 0.5 * base.acceleration;
  if (kappa > 0.0 && cap > 0.0) lim.a = std::min(lim.a, base.jerk / (12.0 * kappa * cap));
  lim.j = 0.5 * base.jerk;
  return lim;
}

PathLimits min_limits(const PathLimits& a, const PathLimits& b) {
  return {std::min(a.speed, b.speed), std::min(a.acceleration, b.acceleration),
          std::min(a.jerk, b.jerk)};
}

PlanReport plan_steps(std::span<const PlanStep> steps, const Pose& start_pose, double start_tool,
                      const IoState& start_io, Trajectory& out) {
  PlanReport report;
  out.start_pose = start_pose;
  out.start_tool = start_tool;
  out.start_io = start_io;
  out.segments.clear();
  out.elements.clear();
  out.pieces.clear();
  out.events.clear();
  out.line_marks.clear();

  // 1. Segments, corner actions, synchronized events.
  std::vector<SegmentInfo> info;
  std::vector<CornerAction> actions;          // dwells, immediate events
  std::vector<std::pair<int, int>> synced;    // (segment it fires at, step)
  std::vector<int> pending_sync;
  std::vector<char> stop_after;               // per segment: exact stop at its end
  for (int i = 0; i < static_cast<int>(steps.size()); ++i) {
    const PlanStep& st = steps[static_cast<std::size_t>(i)];
    const int last = static_cast<int>(out.segments.size()) - 1;
    switch (st.kind) {
      case StepKind::kMotion: {
        const PathLimits& l = st.limits;
        if (!(l.speed > 0.0 && l.acceleration > 0.0 && l.jerk > 0.0) || !std::isfinite(l.speed) ||
            !std::isfinite(l.acceleration) || !std::isfinite(l.jerk)) {
          return {PlanStatus::kInvalidLimits, i};
        }
        if (!(st.segment.length > kMinLength)) break;  // nothing moves
        if (st.duration && last >= 0) stop_after[static_cast<std::size_t>(last)] = 1;
        out.segments.push_back(st.segment);
        out.segments.back().line = st.line;
        out.segments.back().marks_begin = static_cast<int>(out.line_marks.size());
        out.line_marks.insert(out.line_marks.end(), st.line_marks.begin(), st.line_marks.end());
        out.segments.back().marks_end = static_cast<int>(out.line_marks.size());
        info.push_back({i, st.limits, st.blend_tolerance, st.duration});
        stop_after.push_back(st.duration || !(st.blend_tolerance > 0.0) ? 1 : 0);
        const int idx = static_cast<int>(out.segments.size()) - 1;
        for (int s : pending_sync) synced.emplace_back(idx, s);
        pending_sync.clear();
        break;
      }
      case StepKind::kDwell:
        if (last >= 0) stop_after[static_cast<std::size_t>(last)] = 1;
        actions.push_back({last, i});
        break;
      case StepKind::kEvent:
        if (st.synchronized) {
          pending_sync.push_back(i);
        } else {
          if (last >= 0) stop_after[static_cast<std::size_t>(last)] = 1;
          actions.push_back({last, i});
        }
        break;
    }
  }
  const int n_seg = static_cast<int>(out.segments.size());
  for (int s : pending_sync) actions.push_back({n_seg - 1, s});  // no motion follows: at the end
  if (n_seg > 0) stop_after.back() = 1;

  // 2. Blends.
  std::vector<double> half(static_cast<std::size_t>(std::max(n_seg, 1)), 0.0);
  for (int k = 0; k + 1 < n_seg; ++k) {
    if (!stop_after[static_cast<std::size_t>(k)]) {
      half[static_cast<std::size_t>(k)] = blend_half_length(
          out.segments[static_cast<std::size_t>(k)], out.segments[static_cast<std::size_t>(k) + 1],
          info[static_cast<std::size_t>(k)].tolerance);
      if (half[static_cast<std::size_t>(k)] <= 0.0) stop_after[static_cast<std::size_t>(k)] = 1;
    }
  }

  // 3. Elements with their limits; segment k's start element (for synchronized events).
  std::vector<ElementLimits> limits;
  std::vector<int> block_end_after;  // element index after which a block ends (exact stop)
  std::vector<int> segment_start_element(static_cast<std::size_t>(n_seg), -1);
  std::vector<double> segment_start_local(static_cast<std::size_t>(n_seg), 0.0);
  std::vector<int> segment_last_element(static_cast<std::size_t>(n_seg), -1);
  for (int k = 0; k < n_seg; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const PathSegment& seg = out.segments[ku];
    const double begin = k > 0 ? half[ku - 1] : 0.0;
    const double end = seg.length - half[ku];
    if (k == 0 || half[ku - 1] <= 0.0) {
      segment_start_element[ku] = static_cast<int>(out.elements.size());
      segment_start_local[ku] = 0.0;
    }
    if (end - begin > 1e-12 || (half[ku] <= 0.0 && (k == 0 || half[ku - 1] <= 0.0))) {
      PathElement el;
      el.segment = k;
      el.segment_begin = begin;
      el.length = std::max(0.0, end - begin);
      out.elements.push_back(el);
      limits.push_back(curved_limits(info[ku].limits, seg.max_curvature(), seg.max_curvature_rate()));
    }
    if (half[ku] > 0.0) {
      const PathSegment& next = out.segments[ku + 1];
      PathElement el;
      el.segment = k;
      el.blend = true;
      el.half_length = half[ku];
      el.length = 2.0 * half[ku];
      segment_start_element[ku + 1] = static_cast<int>(out.elements.size());
      segment_start_local[ku + 1] = half[ku];
      out.elements.push_back(el);
      double kappa = 0.0;
      double kappa_rate = 0.0;
      PathPoint pt;
      constexpr int kSamples = 16;
      for (int i = 0; i <= kSamples; ++i) {
        evaluate_blend(seg, next, half[ku], -half[ku] + 2.0 * half[ku] * i / kSamples, pt);
        kappa = std::max(kappa, pt.ddp.norm());
        kappa_rate = std::max(kappa_rate, pt.dddp.norm());
      }
      limits.push_back(
          curved_limits(min_limits(info[ku].limits, info[ku + 1].limits), kappa, kappa_rate));
    }
    segment_last_element[ku] = static_cast<int>(out.elements.size()) - 1;
    if (stop_after[ku]) block_end_after.push_back(segment_last_element[ku]);
  }

  // 4. Time law, block by block, with the corner actions at the exact stops.
  double t = 0.0;
  std::vector<int> element_piece(out.elements.size(), -1);
  auto push_hold = [&](int element_after, double duration) {
    TimedPiece p;
    p.t0 = t;
    p.duration = duration;
    p.element_begin = p.element_end = element_after;
    out.pieces.push_back(p);
    t += duration;
  };
  auto push_event = [&](const PlanStep& st) {
    TrajectoryEvent ev;
    ev.time = t;
    ev.line = st.line;
    ev.kind = st.event;
    ev.index = st.index;
    ev.output = st.output;
    out.events.push_back(ev);
  };
  std::size_t action = 0;
  auto run_actions = [&](int after_segment) {
    while (action < actions.size() && actions[action].after_segment == after_segment) {
      const PlanStep& st = steps[static_cast<std::size_t>(actions[action].step)];
      const int element_after =
          after_segment < 0 ? 0 : segment_last_element[static_cast<std::size_t>(after_segment)] + 1;
      if (st.kind == StepKind::kDwell) {
        if (st.dwell > 0.0) push_hold(element_after, st.dwell);
      } else {
        push_event(st);
      }
      ++action;
    }
  };
  run_actions(-1);
  std::vector<LookAheadPiece> la;
  std::vector<std::pair<int, int>> piece_elements;  // [begin, end)
  std::vector<double> junction;
  int element = 0;
  int segment_cursor = 0;
  for (int block_last : block_end_after) {
    // Pieces: runs of elements with equal limits.
    la.clear();
    piece_elements.clear();
    for (int e = element; e <= block_last; ++e) {
      const auto eu = static_cast<std::size_t>(e);
      // Consecutive elements with the same speed cap form one piece (one s-curve), with the
      // smallest acceleration and jerk of its elements: no forced zero-acceleration junction
      // inside a run of short segments at the feed.
      if (!la.empty() && e > element &&
          std::abs(limits[eu].v - la.back().v_cap) <= kCapMergeShare * std::max(limits[eu].v, la.back().v_cap)) {
        la.back().v_cap = std::min(la.back().v_cap, limits[eu].v);
        la.back().length += out.elements[eu].length;
        la.back().a_max = std::min(la.back().a_max, limits[eu].a);
        la.back().j_max = std::min(la.back().j_max, limits[eu].j);
        piece_elements.back().second = e + 1;
      } else {
        la.push_back({out.elements[eu].length, limits[eu].v, limits[eu].a, limits[eu].j});
        piece_elements.emplace_back(e, e + 1);
      }
    }
    plan_junction_velocities(la, junction);
    for (std::size_t p = 0; p < la.size(); ++p) {
      TimedPiece piece;
      piece.t0 = t;
      piece.element_begin = piece_elements[p].first;
      piece.element_end = piece_elements[p].second;
      piece.length = la[p].length;
      double offset = 0.0;
      for (int e = piece.element_begin; e < piece.element_end; ++e) {
        out.elements[static_cast<std::size_t>(e)].offset = offset;
        offset += out.elements[static_cast<std::size_t>(e)].length;
        element_piece[static_cast<std::size_t>(e)] = static_cast<int>(out.pieces.size());
      }
      SCurveInput in;
      in.p0 = 0.0;
      in.p1 = la[p].length;
      in.v0 = junction[p];
      in.v1 = junction[p + 1];
      in.v_max = std::max(la[p].v_cap, std::max(in.v0, in.v1));
      in.a_max = la[p].a_max;
      in.j_max = la[p].j_max;
      const int seg = out.elements[static_cast<std::size_t>(piece.element_begin)].segment;
      const SegmentInfo& si = info[static_cast<std::size_t>(seg)];
      if (si.duration && la.size() == 1) in.duration = si.duration;
      const SCurveResult r = plan_s_curve(in, piece.profile);
      if (r != SCurveResult::kOk) {
        return {r == SCurveResult::kDurationTooShort ? PlanStatus::kDurationTooShort
                                                     : PlanStatus::kProfileFailed,
                si.step};
      }
      piece.duration = piece.profile.duration;
      t += piece.duration;
      out.pieces.push_back(piece);
    }
    element = block_last + 1;
    // The corner actions after the last segment of this block.
    const int seg_last = out.elements[static_cast<std::size_t>(block_last)].segment;
    for (; segment_cursor < seg_last; ++segment_cursor) run_actions(segment_cursor);
    run_actions(seg_last);
    segment_cursor = seg_last + 1;
  }
  while (action < actions.size()) {  // events after the last motion (or without motion)
    run_actions(actions[action].after_segment);
  }
  if (out.pieces.empty()) {
    push_hold(0, 0.0);
  }

  // 5. Synchronized events at the start of their segment.
  for (const auto& [segment, step] : synced) {
    const auto su = static_cast<std::size_t>(segment);
    const int e = segment_start_element[su];
    const int piece = element_piece[static_cast<std::size_t>(e)];
    const double s = out.elements[static_cast<std::size_t>(e)].offset + segment_start_local[su];
    const PlanStep& st = steps[static_cast<std::size_t>(step)];
    TrajectoryEvent ev;
    ev.time = out.time_at(piece, s);
    ev.line = st.line;
    ev.kind = st.event;
    ev.index = st.index;
    ev.output = st.output;
    out.events.push_back(ev);
  }
  std::stable_sort(out.events.begin(), out.events.end(),
                   [](const TrajectoryEvent& a, const TrajectoryEvent& b) { return a.time < b.time; });
  IoState io = start_io;
  for (TrajectoryEvent& ev : out.events) {
    switch (ev.kind) {
      case EventKind::kMagnetOn: io.magnets |= (1u << ev.index); break;
      case EventKind::kMagnetOff: io.magnets &= ~(1u << ev.index); break;
      case EventKind::kJetOn: io.jet = true; break;
      case EventKind::kJetOff: io.jet = false; break;
      default: break;
    }
    ev.io_after = io;
  }
  return report;
}

}  // namespace

PlanReport plan_motion(std::span<const PlanStep> steps, const Pose& start_pose, double start_tool,
                       const IoState& start_io, Trajectory& out) {
  std::vector<PlanStep> merged;
  std::vector<int> origin;
  fit_arcs(steps, merged, origin);
  PlanReport report = plan_steps(merged, start_pose, start_tool, start_io, out);
  if (report.failing_step >= 0) report.failing_step = origin[static_cast<std::size_t>(report.failing_step)];
  return report;
}

}  // namespace cdpr
