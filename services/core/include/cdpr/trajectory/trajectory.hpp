#pragma once
// A planned trajectory: the (blended) path, its time law as a sequence of s-curve pieces and
// holds, and the I/O events. Sampled at any time by the trajectory service at the cell rate.
//
// Sampling is allocation-free; `TrajectoryCursor` makes sequential sampling O(1) per cycle and
// reports the events fired since the previous call.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cdpr/trajectory/path_segment.hpp"
#include "cdpr/trajectory/s_curve.hpp"

namespace cdpr {

enum class EventKind : std::uint8_t {
  kMagnetOn,    // index = magnet (0-based, order of cell.magnets)
  kMagnetOff,
  kJetOn,       // water jet on (M7/M8, or M62/M64 on the jet's output)
  kJetOff,
  kPause,       // M0: the service holds here until resumed (no time is planned for the pause)
  kProgramEnd,  // M2/M30 or the end of the program
};
[[nodiscard]] const char* to_string(EventKind kind);  // "magnet_on", "jet_off", ...

// Outputs driven by the program.
struct IoState {
  std::uint32_t magnets = 0;  // bit i: magnet i on
  bool jet = false;           // water jet on
};

struct TrajectoryEvent {
  double time = 0.0;  // [s] from the start of the trajectory
  int line = 0;       // program line
  EventKind kind = EventKind::kProgramEnd;
  int index = -1;     // magnet index (magnet events), digital output otherwise (-1 = none)
  int output = -1;    // digital output index driven (M62-M65 P / the jet's output)
  IoState io_after;   // outputs after the event
};

// One stretch of the path: the interior of a segment or the blend around a corner.
struct PathElement {
  int segment = 0;            // segment index (blend: the segment ending at the corner)
  bool blend = false;
  double segment_begin = 0.0; // [m] interior: start in the segment's own parameter
  double half_length = 0.0;   // [m] blend: d
  double length = 0.0;        // [m] path-parameter length
  double offset = 0.0;        // [m] start within its piece
};

// A timed piece: motion along elements [element_begin, element_end) with an s-curve over
// [0, length], or a hold (element_begin == element_end) at the end of element element_begin - 1
// (the start pose when element_begin == 0).
struct TimedPiece {
  double t0 = 0.0;        // [s] start time
  double duration = 0.0;  // [s]
  int element_begin = 0;
  int element_end = 0;
  double length = 0.0;    // [m]
  SCurveProfile profile;  // s(t - t0), motion pieces only
};

struct TrajectorySample {
  Pose pose;                              // desired pose
  Twist twist = Twist::Zero();            // [m/s, rad/s] F_b
  Twist acceleration = Twist::Zero();     // [m/s^2, rad/s^2] F_b
  Vec3 jerk = Vec3::Zero();               // [m/s^3] linear jerk (diagnostics)
  double tool_axis = 0.0;                 // [m]
  double tool_axis_speed = 0.0;           // [m/s]
  double path_speed = 0.0;                // [m/s] ds/dt
  int line = 0;                           // program line of the motion (0 = none)
  int frame = -1;                         // Trajectory::work_frames index of the motion, -1 none
  IoState io;                             // outputs in force at this time
};

// The work coordinate frame a program moved in (docs/gcode.md, work offsets): a point p of the
// program (metres) is at origin + Rz(rotation) (p + shift) in F_b.
struct WorkFrame {
  int system = 1;                // 1..9 = G54 G55 G56 G57 G58 G59 G59.1 G59.2 G59.3; 0 = G53
  Vec3 origin = Vec3::Zero();    // [m] the G54..G59.3 origin in F_b
  double rotation = 0.0;         // [rad] about z of F_b
  Vec3 shift = Vec3::Zero();     // [m] the G92 offset, program axes
};

// Where a program line begins along a segment fitted from several lines (arc_fit.hpp).
struct LineMark {
  double s = 0.0;  // [m] segment path parameter
  int line = 0;
};

class Trajectory {
 public:
  std::string name;
  Pose start_pose;
  double start_tool = 0.0;  // [m]
  IoState start_io;
  std::vector<PathSegment> segments;
  std::vector<PathElement> elements;
  std::vector<TimedPiece> pieces;
  std::vector<TrajectoryEvent> events;  // sorted by time
  std::vector<LineMark> line_marks;     // per segment [marks_begin, marks_end), sorted by s
  int line_count = 0;                   // lines of the source program
  std::vector<WorkFrame> work_frames;   // PathSegment::frame indexes it

  [[nodiscard]] double duration() const { return pieces.empty() ? 0.0 : pieces.back().t0 + pieces.back().duration; }
  [[nodiscard]] bool empty() const { return pieces.empty(); }

  // Sample at time t [s] (clamped to [0, duration]). Allocation-free; O(log n).
  void sample(double t, TrajectorySample& out) const;
  // Sample inside piece `piece` (used by the cursor).
  void sample_piece(int piece, double t, TrajectorySample& out) const;
  // Index of the piece active at t.
  [[nodiscard]] int piece_at(double t) const;
  // Outputs in force at t (after every event with time <= t).
  [[nodiscard]] IoState io_at(double t) const;
  // The path point of element `e` at its local parameter (blends: sigma + d).
  void evaluate_element(int e, double local, PathPoint& out) const;
  // [s] first time the path parameter of piece `piece` reaches `s` (bisection on the s-curve).
  [[nodiscard]] double time_at(int piece, double s) const;
};

// Sequential sampling for the service: O(1) per call while t increases; events with
// t_previous < time <= t are returned (a view into trajectory.events).
class TrajectoryCursor {
 public:
  explicit TrajectoryCursor(const Trajectory& trajectory) : trajectory_(&trajectory) {}
  // Samples at t and returns the events fired since the previous call (or since t = -inf for
  // the first call: the events at time 0 fire on the first sample).
  std::span<const TrajectoryEvent> advance(double t, TrajectorySample& out);
  void reset() { piece_ = 0; next_event_ = 0; }
  [[nodiscard]] bool finished(double t) const { return t >= trajectory_->duration(); }

 private:
  const Trajectory* trajectory_;
  int piece_ = 0;
  std::size_t next_event_ = 0;
};

// Extremes of a trajectory sampled at `rate` [Hz] (analytic values at the samples).
struct TrajectoryStatistics {
  double duration = 0.0;           // [s]
  double max_speed = 0.0;          // [m/s] |v| linear
  double max_acceleration = 0.0;   // [m/s^2] |a| linear
  double max_jerk = 0.0;           // [m/s^3] |j| linear
  double max_angular_speed = 0.0;  // [rad/s]
  double max_tool_speed = 0.0;     // [m/s]
  double path_length = 0.0;        // [m] sum of the segments' position lengths
};
[[nodiscard]] TrajectoryStatistics trajectory_statistics(const Trajectory& trajectory, double rate);

}  // namespace cdpr
