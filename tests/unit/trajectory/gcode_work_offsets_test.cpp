// Work offsets of the G-code interpreter (G54..G59.3 from the cell file, G10 L2/L20, G92,
// G53): positions after the offsets against hand-computed cell coordinates, the workspace check
// in cell coordinates, the active offset carried to the trajectory, and the cleaning raster as a
// subroutine for three panes planned to the same path as the three panes written out.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/gcode_interpreter.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

GcodeProgram run(const std::string& text, const std::string& cell_name) {
  const CellModel& cell = test::cell(cell_name);
  GcodeProgram program;
  const auto errors = interpret_gcode(text, "p", cell, cell.home, 0.0, GcodeOptions{}, program);
  EXPECT_TRUE(errors.empty()) << errors.front().to_string();
  return program;
}

std::string first_error(const std::string& text, const std::string& cell_name) {
  const CellModel& cell = test::cell(cell_name);
  GcodeProgram program;
  const auto errors = interpret_gcode(text, "p", cell, cell.home, 0.0, GcodeOptions{}, program);
  return errors.empty() ? std::string("(accepted)") : errors.front().to_string();
}

void expect_point(const Vec3& actual, const Vec3& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12) << actual.transpose() << " vs " << expected.transpose();
}

int system_of(const GcodeProgram& p, std::size_t step) {
  const int frame = p.steps[step].segment.frame;
  return frame < 0 ? -1 : p.frames[static_cast<std::size_t>(frame)].system;
}

TEST(GcodeWorkOffsets, PaneOffsetsFromTheCellFile) {
  // ROWC: home (1.5, 0.35, 0.59) m; G55 = pane 1 at (0.8, 0.35, 0.7) m.
  const GcodeProgram p = run("G55 G1 X100 Z50 F3000\nG53 G0 X1500\nG1 X0\nG54 G1 Z600\n", "rowc");
  ASSERT_EQ(p.steps.size(), 5u);
  expect_point(p.steps[0].segment.end, {0.9, 0.35, 0.75});
  expect_point(p.steps[1].segment.end, {1.5, 0.35, 0.75});  // G53: cell coordinates, this line only
  expect_point(p.steps[2].segment.end, {0.8, 0.35, 0.75});  // back in G55
  expect_point(p.steps[3].segment.end, {0.8, 0.35, 0.6});   // G54: no offset on this cell
  EXPECT_EQ(system_of(p, 0), 2);
  EXPECT_EQ(system_of(p, 1), 0);
  EXPECT_EQ(system_of(p, 2), 2);
  EXPECT_EQ(system_of(p, 3), 1);
  // The origins are parameters #5221 + 20 (n - 1), in millimetres.
  const GcodeProgram q = run("G1 X[#5241] Y[#5242] Z[#5243 + #5263 - #5283] F3000\n", "rowc");
  expect_point(q.steps[0].segment.end, {0.8, 0.35, 0.7});
}

TEST(GcodeWorkOffsets, G10L2SetsAnOriginAndARotationAboutZ) {
  // ROMP, G10 L2 P5 sets G58: origin (0.1, 0.2, 1.0) m, rotated 90 deg: work x along cell y.
  const GcodeProgram p = run("G10 L2 P5 X100 Y200 Z1000 R90\nG58 G1 X100 Y0 Z0 F3000\nG1 Y50\nG91 G1 X-20\n", "romp");
  ASSERT_EQ(p.steps.size(), 4u);
  expect_point(p.steps[0].segment.end, {0.1, 0.3, 1.0});
  expect_point(p.steps[1].segment.end, {0.05, 0.3, 1.0});
  expect_point(p.steps[2].segment.end, {0.05, 0.28, 1.0});  // incremental along the work x
  EXPECT_EQ(system_of(p, 0), 5);
  const WorkFrame& f = p.frames[static_cast<std::size_t>(p.steps[0].segment.frame)];
  EXPECT_NEAR(f.rotation, std::numbers::pi / 2.0, 1e-15);
  expect_point(f.origin, {0.1, 0.2, 1.0});
}

TEST(GcodeWorkOffsets, ArcsTurnWithTheRotatedFrame) {
  // Quarter circle CCW about the work origin (0, 0, 1) m in a frame rotated 90 deg.
  const GcodeProgram p = run("G10 L2 P5 X0 Y0 Z1000 R90\nG58 G0 X100 Y0 Z0\nG3 X0 Y100 I-100 J0 F3000\n", "romp");
  ASSERT_EQ(p.steps.size(), 3u);
  const PathSegment& arc = p.steps[1].segment;
  ASSERT_EQ(arc.kind, SegmentKind::kArc);
  expect_point(arc.start, {0.0, 0.1, 1.0});
  expect_point(arc.end, {-0.1, 0.0, 1.0});
  expect_point(arc.center, {0.0, 0.0, 1.0});
  expect_point(arc.normal, {0.0, 0.0, 1.0});
  EXPECT_NEAR(arc.sweep, std::numbers::pi / 2.0, 1e-12);
  PathPoint mid;
  arc.evaluate(0.5 * arc.length, mid);
  expect_point(mid.p, {-0.1 * std::sqrt(0.5), 0.1 * std::sqrt(0.5), 1.0});
}

TEST(GcodeWorkOffsets, G10L20PutsTheCurrentPointAtTheGivenCoordinates) {
  // ROMP home (0, -0.12, 1.5175) m becomes G55 (0, 0, 0).
  const GcodeProgram p = run("G10 L20 P2 X0 Y0 Z0\nG55 G1 X50 F3000\nG1 X[#5243 - 1500]\n", "romp");
  ASSERT_EQ(p.steps.size(), 3u);
  expect_point(p.steps[0].segment.end, {0.05, -0.12, 1.5175});
  expect_point(p.steps[1].segment.end, {0.0175, -0.12, 1.5175});  // #5243 = 1517.5 mm
}

TEST(GcodeWorkOffsets, G92ShiftsTheProgramAxes) {
  // ROMP home x = 0: G92 X10 makes it x = 10 mm; #5211 holds the shift (-10 mm).
  const GcodeProgram p = run("G92 X10\nG1 X[#5211] F3000\nG1 X30\nG92.1\nG1 X30\nG92.3\nG1 X30\nG92.2\nG1 X30\n", "romp");
  ASSERT_EQ(p.steps.size(), 6u);
  EXPECT_NEAR(p.steps[0].segment.end.x(), -0.020, 1e-12);
  EXPECT_NEAR(p.steps[1].segment.end.x(), 0.020, 1e-12);
  EXPECT_NEAR(p.steps[2].segment.end.x(), 0.030, 1e-12);  // G92.1: shift and parameters cleared
  EXPECT_NEAR(p.steps[3].segment.end.x(), 0.030, 1e-12);  // G92.3: restores the cleared (zero) shift
  // G92 then G92.2 (shift off, parameters kept) then G92.3 (back on).
  const GcodeProgram q = run("G92 X10\nG92.2\nG1 X30 F3000\nG92.3\nG1 X30\n", "romp");
  EXPECT_NEAR(q.steps[0].segment.end.x(), 0.030, 1e-12);
  EXPECT_NEAR(q.steps[1].segment.end.x(), 0.020, 1e-12);
}

TEST(GcodeWorkOffsets, WorkspaceCheckRunsInCellCoordinates) {
  // ROWC pane 3 at x = 1.8 m: X700 is x = 2.5 m, outside [0.6, 2.4] m.
  EXPECT_EQ(first_error("G57 G1 X700 F3000\n", "rowc"),
            "p:1:8: X700: target x = 2.5 m is outside the workspace [0.6, 2.4] m (cell coordinates, in G57)");
  // ROMP, rotated 90 deg: X200 moves along the cell's y, to y = 2.1 m.
  EXPECT_EQ(first_error("G10 L2 P5 X0 Y1900 Z1000 R90\nG58 G1 X200 F3000\n", "romp"),
            "p:2:8: X200: target y = 2.1 m is outside the workspace [-2, 2] m (cell coordinates, in G58)");
}

TEST(GcodeWorkOffsets, OffsetWordErrors) {
  EXPECT_EQ(first_error("G10 L2 X100\n", "romp"), "p:1:1: G10: missing P word (coordinate system 1..9, 0 = active)");
  EXPECT_EQ(first_error("G10 P2 X100\n", "romp"), "p:1:1: G10: missing L word (L2 or L20)");
  EXPECT_EQ(first_error("G10 L1 P2 X100\n", "romp"),
            "p:1:5: G10 L1: unsupported (G10 L2 and G10 L20 set work offsets)");
  EXPECT_EQ(first_error("G10 L2 P10 X100\n", "romp"),
            "p:1:8: P10: coordinate system must be 0 (active) or 1..9 (G54..G59.3)");
  EXPECT_EQ(first_error("G10 L2 P1 A10\n", "romp"), "p:1:11: A10: unused word (G10 sets X Y Z and the rotation R)");
  EXPECT_EQ(first_error("G1 X10 L2 F100\n", "romp"), "p:1:8: L2: unused word (L goes with G10)");
  EXPECT_EQ(first_error("G92 G1 X10 F100\n", "romp"), "p:1:5: G1: motion on a line with G92 (its axis words set the offset)");
  EXPECT_EQ(first_error("G92\n", "romp"),
            "p:1:1: G92: missing axis word (X Y Z: the coordinates of the current point)");
  EXPECT_EQ(first_error("G91 G53 G0 X10\n", "romp"), "p:1:5: G53: not allowed in incremental mode (G91)");
  EXPECT_EQ(first_error("G53 G2 X10 R10 F100\n", "romp"), "p:1:1: G53: needs G0 or G1 (motion in cell coordinates)");
  EXPECT_EQ(first_error("G54 G55 X1\n", "romp"), "p:1:5: G55: same modal group as G54 on the line");
  EXPECT_EQ(first_error("G59.4\n", "romp"), "p:1:1: G59.4: unsupported G-code");
}

TEST(GcodeWorkOffsets, TheTrajectoryKnowsTheActiveOffsetOfEverySample) {
  const LoadedProgram p =
      load_gcode_program("G21 G90 F3000\nG55 G1 X100 Z100\nG56 G1 X100 Z100\n", "panes.ngc", test::cell("rowc"));
  ASSERT_TRUE(p.ok()) << p.errors.front().to_string();
  const Trajectory& t = *p.trajectory;
  ASSERT_EQ(t.work_frames.size(), 2u);
  TrajectorySample s;
  t.sample(0.1 * t.duration(), s);
  ASSERT_GE(s.frame, 0);
  EXPECT_EQ(t.work_frames[static_cast<std::size_t>(s.frame)].system, 2);
  EXPECT_EQ(s.line, 2);
  t.sample(t.duration(), s);
  ASSERT_GE(s.frame, 0);
  EXPECT_EQ(t.work_frames[static_cast<std::size_t>(s.frame)].system, 3);
  expect_point(t.work_frames[static_cast<std::size_t>(s.frame)].origin, {1.3, 0.35, 0.7});
  expect_point(s.pose.position, {1.4, 0.35, 0.8});
}

// The cleaning raster of one pane (0.4 m x 0.5 m, six strokes) as a subroutine of the pane's
// width, height and stroke count, called for the three panes of ROWC in G55, G56, G57.
const char* kRasterSubroutine = R"((raster cleaning of three panes, one subroutine)
o<raster> sub
  G0 X0 Z0
  G1 W200 F6000
  M8
  #<pass> = 0
  o101 while [#<pass> LT #3]
    G1 Z[#<pass> * #2 / [#3 - 1]]
    o102 if [[#<pass> MOD 2] EQ 0]
      G1 X#1
    o102 else
      G1 X0
    o102 endif
    #<pass> = [#<pass> + 1]
  o101 endwhile
  M9
  G1 W0
o<raster> endsub
G21 G90 G64 P1
G55
o<raster> call [400] [500] [6]
G56
o<raster> call [400] [500] [6]
G57
o<raster> call [400] [500] [6]
G54 G0 X1500 Y350 Z590
M2
)";

std::string raster_written_out() {
  std::string text = "(raster cleaning of three panes, written out in cell coordinates)\nG21 G90 G64 P1\n";
  for (const int x0 : {800, 1300, 1800}) {  // [mm] pane corners, z0 = 700 mm
    text += "G0 X" + std::to_string(x0) + " Z700\nG1 W200 F6000\nM8\n";
    for (int pass = 0; pass < 6; ++pass) {
      text += "G1 Z" + std::to_string(700 + pass * 100) + "\n";
      text += "G1 X" + std::to_string(pass % 2 == 0 ? x0 + 400 : x0) + "\n";
    }
    text += "M9\nG1 W0\n";
  }
  text += "G0 X1500 Y350 Z590\nM2\n";
  return text;
}

TEST(GcodeWorkOffsets, RasterSubroutineForThreePanesPlansLikeTheThreePanesWrittenOut) {
  const CellModel& cell = test::cell("rowc");
  const LoadedProgram sub = load_gcode_program(kRasterSubroutine, "raster-sub.ngc", cell);
  const LoadedProgram flat = load_gcode_program(raster_written_out(), "raster-flat.ngc", cell);
  ASSERT_TRUE(sub.ok()) << sub.errors.front().to_string();
  ASSERT_TRUE(flat.ok()) << flat.errors.front().to_string();
  const Trajectory& a = *sub.trajectory;
  const Trajectory& b = *flat.trajectory;
  ASSERT_EQ(a.segments.size(), b.segments.size());
  // 3 panes x (approach, deploy, 6 strokes up and 6 across minus the first zero-length one,
  // retract) + the way home.
  EXPECT_EQ(a.segments.size(), 3u * (1 + 1 + 11 + 1) + 1);
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    EXPECT_NEAR((a.segments[i].start - b.segments[i].start).norm(), 0.0, 1e-12) << "segment " << i;
    EXPECT_NEAR((a.segments[i].end - b.segments[i].end).norm(), 0.0, 1e-12) << "segment " << i;
    EXPECT_NEAR(a.segments[i].tool_end, b.segments[i].tool_end, 1e-12) << "segment " << i;
  }
  EXPECT_NEAR(a.duration(), b.duration(), 1e-9);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].kind, b.events[i].kind);
    EXPECT_NEAR(a.events[i].time, b.events[i].time, 1e-9);
  }
  TrajectorySample sa, sb;
  for (int k = 0; k <= 400; ++k) {
    const double t = a.duration() * k / 400.0;
    a.sample(t, sa);
    b.sample(t, sb);
    EXPECT_NEAR((sa.pose.position - sb.pose.position).norm(), 0.0, 1e-9) << "t = " << t;
    EXPECT_NEAR(sa.tool_axis, sb.tool_axis, 1e-9) << "t = " << t;
  }
  // Each pane's strokes run in its own system.
  a.sample(a.events[0].time + 1.0, sa);  // after the first jet-on: the strokes of pane 1
  ASSERT_GE(sa.frame, 0);
  EXPECT_EQ(a.work_frames[static_cast<std::size_t>(sa.frame)].system, 2);
}

}  // namespace
}  // namespace cdpr
