#pragma once
// RS-274/NGC subset (docs/design/control.md "Trajectories"; LinuxCNC spelling) -> canonical plan steps (motion_planner.hpp).
// The dialect is documented word by word in docs/gcode.md.
//
// Words: G0 G1 G2 G3 (I J K centre offsets, always relative to the start, or R: R > 0 the short
// arc, R < 0 the long one; helical motion along the plane normal allowed), G4 P<seconds>,
// G17 (XY, normal +z) G18 (ZX, normal +y) G19 (YZ, normal +x) — G2 is clockwise seen from the
// normal's positive end, G20 (inch) G21 (mm, default), G90 (default) G91, G61 exact stop,
// G64 [P<tolerance>] blending (default mode; no P: Options::default_blend_tolerance), F feed
// (units/min; G0 moves at the speed limit), X Y Z position, A B C orientation in degrees:
// R = Rz(C) Ry(B) Rx(A) (the pose convention, roll/pitch/yaw), W tool axis (length units),
// M62/M63 P<output> synchronized outputs (at the start of the next motion), M64/M65 P<output>
// immediate outputs (after an exact stop), outputs mapped to magnets / the water jet by the cell
// (cell.magnet_outputs, cell.water_jet.output), M7/M8 jet on and M9 jet off (immediate), M0 pause,
// M2/M30 end (the rest of the file is ignored), N line numbers, ( ) and ; comments, % lines.
// Work offsets: G54 (default) .. G59 G59.1 G59.2 G59.3 select a work coordinate system (origins and
// rotations about z from cell.work_offsets, in parameters #5221 ..), G10 L2 / L20 P R set one,
// G92 G92.1 G92.2 G92.3 shift the program axes, G53 moves in cell coordinates for its line:
// cell = origin + Rz(rotation) (program + G92 shift) for X Y Z and I J K; A B C and W are not
// offset. Parameters #1..#5602 and #<name>, [ ] expressions (gcode_tokenizer.hpp) and O-words
// (sub endsub call return if elseif else endif while endwhile do repeat endrepeat break continue)
// are executed here, so loops and calls are unrolled into steps; Options bound the iterations,
// the nesting, the call depth and the executed lines, so a program that never ends is refused.
// Execution order within a line: parameter assignments (after every value of the line is read),
// G17-G19, G20/G21, G54-G59.3, G90/G91, G61/G64 (so this line's units apply to its own words), F,
// outputs (M62-M65, then M7-M9), G4, G10 / G92, motion (G53 for this line), M0/M2/M30.
// While the water jet is on, moves use the cell's cleaning limits (cell.cleaning_motion: speed,
// acceleration, jerk) — the only way G-code can select a process acceleration.
//
// Checks (every error is "FILE:LINE:COL: message" naming the word; inside a subroutine the
// message ends with "(in o<name> called from line N ...)"): syntax, unknown or
// unsupported words, a letter twice, two words of one modal group, unused words (P, I J K R L),
// axis words without motion mode, missing feed (G1/G2/G3 without a previous F), feed <= 0 or above
// the speed limit (the cell's cleaning limit while the jet is on), targets outside cell.workspace
// (in cell coordinates, after the offsets),
// W outside [0, stroke] or on a cell without tool axis, arcs: zero radius, radii of start and end
// differing by more than 0.02 mm and 0.1 %, R too small for the chord, R with start = end,
// unmapped outputs, jet words on a cell without jet, dwell < 0 or > Options::max_dwell,
// expression errors (division by zero, undefined #<name>, domain errors), O-word structure
// (unmatched blocks, labels, break/continue outside their loop), the bounds of Options.

#include <string>
#include <string_view>
#include <vector>

#include "cdpr/trajectory/motion_planner.hpp"

namespace cdpr {

struct GcodeError {
  std::string file;
  int line = 0;    // 1-based
  int column = 0;  // 1-based
  std::string message;
  // "FILE:LINE:COL: message"
  [[nodiscard]] std::string to_string() const;
};

// Where a plan step comes from (for errors found later, e.g. by the workspace check).
struct StepSource {
  int line = 0;
  int column = 0;
  std::string word;  // the word that the error names, e.g. "G1" or "X250"
};

struct GcodeProgram {
  std::string name;
  int line_count = 0;
  std::vector<PlanStep> steps;
  std::vector<StepSource> sources;  // one per step
  std::vector<WorkFrame> frames;    // work frames of the motions (PathSegment::frame)
};

struct GcodeOptions {
  double default_blend_tolerance = 1e-4;  // [m] G64 without P (0.1 mm)
  bool start_blending = true;             // mode at program start: G64 (true) or G61 (false)
  double max_dwell = 3600.0;              // [s]
  int max_lines = 1000000;                // longer programs are rejected
  std::size_t max_line_length = 1024;     // [bytes]
  int max_errors = 20;                    // stop collecting after this many errors
  int max_loop_iterations = 100000;       // per loop entry (while, do, repeat)
  long max_executed_lines = 5000000;      // lines executed, loops and calls unrolled
  std::size_t max_steps = 2000000;        // plan steps produced
  int max_call_depth = 32;                // nested o-word calls (recursion included)
  int max_nesting = 64;                   // nested if / while / do / repeat blocks
};

// "G54" .. "G59", "G59.1" .. "G59.3" for 1..9, "G53" for 0.
[[nodiscard]] const char* work_offset_code(int system);

// Interprets `text` (the program `name`, used in the errors) for `cell` from the start pose and
// tool axis. Returns the errors (empty on success) and fills `program`.
[[nodiscard]] std::vector<GcodeError> interpret_gcode(std::string_view text, std::string_view name,
                                                      const CellModel& cell, const Pose& start,
                                                      double start_tool, const GcodeOptions& options,
                                                      GcodeProgram& program);

}  // namespace cdpr
