#include "cdpr/trajectory/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "cdpr/trajectory/corner_blend.hpp"

namespace cdpr {

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kMagnetOn: return "magnet_on";
    case EventKind::kMagnetOff: return "magnet_off";
    case EventKind::kJetOn: return "jet_on";
    case EventKind::kJetOff: return "jet_off";
    case EventKind::kPause: return "pause";
    case EventKind::kProgramEnd: return "program_end";
  }
  return "unknown";
}

void Trajectory::evaluate_element(int e, double local, PathPoint& out) const {
  const PathElement& el = elements[static_cast<std::size_t>(e)];
  const PathSegment& seg = segments[static_cast<std::size_t>(el.segment)];
  if (!el.blend) {
    seg.evaluate(el.segment_begin + std::clamp(local, 0.0, el.length), out);
  } else {
    const PathSegment& next = segments[static_cast<std::size_t>(el.segment) + 1];
    evaluate_blend(seg, next, el.half_length,
                   std::clamp(local, 0.0, el.length) - el.half_length, out);
  }
}

int Trajectory::piece_at(double t) const {
  if (pieces.empty()) return -1;
  // Last piece with t0 <= t.
  auto it = std::upper_bound(pieces.begin(), pieces.end(), t,
                             [](double value, const TimedPiece& p) { return value < p.t0; });
  if (it == pieces.begin()) return 0;
  return static_cast<int>(std::distance(pieces.begin(), it)) - 1;
}

IoState Trajectory::io_at(double t) const {
  auto it = std::upper_bound(events.begin(), events.end(), t,
                             [](double value, const TrajectoryEvent& ev) { return value < ev.time; });
  if (it == events.begin()) return start_io;
  return std::prev(it)->io_after;
}

void Trajectory::sample_piece(int index, double t, TrajectorySample& out) const {
  const TimedPiece& piece = pieces[static_cast<std::size_t>(index)];
  PathPoint pt;
  SCurveState s{};
  int element = -1;
  double local = 0.0;  // parameter within the element
  if (piece.element_begin == piece.element_end) {
    // Hold at the end of the previous element (or at the start pose).
    if (piece.element_begin == 0) {
      out.pose = start_pose;
      out.tool_axis = start_tool;
      out.twist.setZero();
      out.acceleration.setZero();
      out.jerk.setZero();
      out.tool_axis_speed = 0.0;
      out.path_speed = 0.0;
      out.line = 0;
      out.frame = -1;
      return;
    }
    element = piece.element_begin - 1;
    local = elements[static_cast<std::size_t>(element)].length;
    evaluate_element(element, local, pt);
  } else {
    s = piece.profile.sample(t - piece.t0);
    // Element containing s.
    auto first = elements.begin() + piece.element_begin;
    auto last = elements.begin() + piece.element_end;
    auto it = std::upper_bound(first, last, s.p,
                               [](double value, const PathElement& el) { return value < el.offset; });
    element = static_cast<int>(std::distance(elements.begin(), it == first ? first : std::prev(it)));
    const PathElement& el = elements[static_cast<std::size_t>(element)];
    local = s.p - el.offset;
    evaluate_element(element, local, pt);
  }
  const double sd = s.v;
  const double sdd = s.a;
  const double sddd = s.j;
  out.pose.position = pt.p;
  out.pose.rotation = pt.R;
  out.twist.head<3>() = pt.dp * sd;
  out.twist.tail<3>() = pt.omega * sd;
  out.acceleration.head<3>() = pt.ddp * (sd * sd) + pt.dp * sdd;
  out.acceleration.tail<3>() = pt.domega * (sd * sd) + pt.omega * sdd;
  out.jerk = pt.dddp * (sd * sd * sd) + pt.ddp * (3.0 * sd * sdd) + pt.dp * sddd;
  out.tool_axis = pt.w;
  out.tool_axis_speed = pt.dw * sd;
  out.path_speed = sd;
  const PathElement& el = elements[static_cast<std::size_t>(element)];
  int seg = el.segment;
  if (el.blend && (piece.element_begin == piece.element_end || s.p - el.offset >= el.half_length)) {
    seg += 1;
  }
  const PathSegment& segment = segments[static_cast<std::size_t>(seg)];
  out.line = segment.line;
  out.frame = segment.frame;
  if (segment.marks_end > segment.marks_begin) {
    // The segment's own parameter: interior elements from their start, blends across the corner.
    double s_seg = el.segment_begin + local;
    if (el.blend) s_seg = seg == el.segment ? segment.length - el.half_length + local : local - el.half_length;
    const auto first = line_marks.begin() + segment.marks_begin;
    const auto last = line_marks.begin() + segment.marks_end;
    const auto it = std::upper_bound(first, last, s_seg, [](double value, const LineMark& m) { return value < m.s; });
    if (it != first) out.line = std::prev(it)->line;
  }
}

void Trajectory::sample(double t, TrajectorySample& out) const {
  if (pieces.empty()) {
    out = TrajectorySample{};
    out.pose = start_pose;
    out.tool_axis = start_tool;
    out.io = start_io;
    return;
  }
  const double tc = std::clamp(t, 0.0, duration());
  sample_piece(piece_at(tc), tc, out);
  out.io = io_at(tc);
}

double Trajectory::time_at(int index, double s) const {
  const TimedPiece& piece = pieces[static_cast<std::size_t>(index)];
  if (piece.element_begin == piece.element_end || s <= 0.0) return piece.t0;
  if (s >= piece.length) return piece.t0 + piece.duration;
  double lo = 0.0;
  double hi = piece.duration;
  for (int it = 0; it < 100 && hi - lo > 1e-12; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (piece.profile.sample(mid).p < s) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return piece.t0 + hi;
}

std::span<const TrajectoryEvent> TrajectoryCursor::advance(double t, TrajectorySample& out) {
  const Trajectory& tr = *trajectory_;
  const std::size_t first_event = next_event_;
  if (tr.pieces.empty()) {
    tr.sample(t, out);
  } else {
    const double tc = std::clamp(t, 0.0, tr.duration());
    const int n = static_cast<int>(tr.pieces.size());
    if (piece_ >= n || tr.pieces[static_cast<std::size_t>(piece_)].t0 > tc) {
      piece_ = tr.piece_at(tc);  // time went backwards: search
    }
    while (piece_ + 1 < n && tr.pieces[static_cast<std::size_t>(piece_) + 1].t0 <= tc) {
      ++piece_;
    }
    tr.sample_piece(piece_, tc, out);
  }
  while (next_event_ < tr.events.size() && tr.events[next_event_].time <= t) {
    ++next_event_;
  }
  out.io = next_event_ > 0 ? tr.events[next_event_ - 1].io_after : tr.start_io;
  return {tr.events.data() + first_event, next_event_ - first_event};
}

TrajectoryStatistics trajectory_statistics(const Trajectory& trajectory, double rate) {
  TrajectoryStatistics st;
  st.duration = trajectory.duration();
  for (const PathSegment& seg : trajectory.segments) st.path_length += seg.position_length;
  if (trajectory.empty() || !(rate > 0.0)) return st;
  TrajectoryCursor cursor(trajectory);
  TrajectorySample s;
  const auto n = static_cast<long>(std::ceil(st.duration * rate));
  for (long k = 0; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) / rate, st.duration);
    (void)cursor.advance(t, s);
    st.max_speed = std::max(st.max_speed, s.twist.head<3>().norm());
    st.max_acceleration = std::max(st.max_acceleration, s.acceleration.head<3>().norm());
    st.max_jerk = std::max(st.max_jerk, s.jerk.norm());
    st.max_angular_speed = std::max(st.max_angular_speed, s.twist.tail<3>().norm());
    st.max_tool_speed = std::max(st.max_tool_speed, std::abs(s.tool_axis_speed));
  }
  return st;
}

}  // namespace cdpr
