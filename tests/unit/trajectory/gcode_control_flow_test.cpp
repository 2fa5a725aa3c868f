// O-word control flow of the G-code interpreter (gcode_interpreter.hpp): subroutines with
// arguments and return values, conditionals and loops, against hand-counted steps, and the
// bounds that refuse a program that never ends at check time.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/gcode_interpreter.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

// x [mm] of the end of every motion step of `text` on ROMP (home x = 0).
std::vector<double> motion_x(const std::string& text, const GcodeOptions& options = {}) {
  const CellModel& cell = test::cell("romp");
  GcodeProgram program;
  const auto errors = interpret_gcode(text, "p", cell, cell.home, 0.0, options, program);
  EXPECT_TRUE(errors.empty()) << errors.front().to_string();
  std::vector<double> x;
  for (const PlanStep& st : program.steps) {
    if (st.kind == StepKind::kMotion) x.push_back(std::round(st.segment.end.x() * 1e6) / 1e3);
  }
  return x;
}

std::string first_error(const std::string& text, const GcodeOptions& options = {}) {
  const CellModel& cell = test::cell("romp");
  GcodeProgram program;
  const auto errors = interpret_gcode(text, "p", cell, cell.home, 0.0, options, program);
  return errors.empty() ? std::string("(accepted)") : errors.front().to_string();
}

using V = std::vector<double>;

TEST(GcodeControlFlow, WhileRunsWhileItsConditionHolds) {
  EXPECT_EQ(motion_x("F6000\n#1 = 1\no1 while [#1 LE 4]\nG1 X[#1 * 10]\n#1 = [#1 + 1]\no1 endwhile\nG1 X0\n"),
            (V{10, 20, 30, 40, 0}));
  // A false condition at the start: no pass.
  EXPECT_EQ(motion_x("F6000\no1 while [0]\nG1 X50\no1 endwhile\nG1 X5\n"), (V{5}));
}

TEST(GcodeControlFlow, DoWhileRunsAtLeastOnce) {
  EXPECT_EQ(motion_x("F6000\no2 do\nG1 X7\no2 while [0]\n"), (V{7}));
  EXPECT_EQ(motion_x("F6000\n#1 = 0\no2 do\n#1 = [#1 + 1]\nG1 X#1\no2 while [#1 LT 3]\n"), (V{1, 2, 3}));
}

TEST(GcodeControlFlow, RepeatCountsAndNests) {
  EXPECT_EQ(motion_x("F6000 G91\no3 repeat [3]\nG1 X10\no3 endrepeat\n"), (V{10, 20, 30}));
  // 2 x 3 nested passes, the count evaluated once at the repeat line.
  EXPECT_EQ(motion_x("F6000 G91\n#1 = 2\no3 repeat [#1]\n#1 = 0\no4 repeat [3]\nG1 X1\no4 endrepeat\no3 endrepeat\n"),
            (V{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(motion_x("F6000\no3 repeat [0]\nG1 X10\no3 endrepeat\nG1 X1\n"), (V{1}));
}

TEST(GcodeControlFlow, IfElseifElseTakeOneBranch) {
  const std::string body =
      "F6000\no5 if [#1 EQ 1]\nG1 X1\no5 elseif [#1 EQ 2]\nG1 X2\no5 elseif [#1 / #1 EQ 1]\nG1 X3\no5 else\nG1 X4\n"
      "o5 endif\nG1 X9\n";
  EXPECT_EQ(motion_x("#1 = 1\n" + body), (V{1, 9}));
  EXPECT_EQ(motion_x("#1 = 2\n" + body), (V{2, 9}));
  EXPECT_EQ(motion_x("#1 = 3\n" + body), (V{3, 9}));
  // #1 = 0: the third condition divides by zero; it is evaluated, so it is an error.
  EXPECT_EQ(first_error("#1 = 0\n" + body), "p:7:15: division by zero");
  EXPECT_EQ(motion_x("F6000\no6 if [0]\nG1 X1\no6 endif\nG1 X2\n"), (V{2}));
}

TEST(GcodeControlFlow, BreakAndContinueNameTheirLoop) {
  // Odd passes skipped by continue, the loop left by break at 7.
  EXPECT_EQ(motion_x("F6000\n#1 = 0\no7 while [1]\n#1 = [#1 + 1]\no8 if [#1 MOD 2 EQ 1]\no7 continue\no8 endif\n"
                     "o9 if [#1 GT 7]\no7 break\no9 endif\nG1 X#1\no7 endwhile\nG1 X0\n"),
            (V{2, 4, 6, 0}));
  // break of an outer loop from an inner one.
  EXPECT_EQ(motion_x("F6000 G91\no1 repeat [5]\no2 repeat [5]\nG1 X1\no1 break\no2 endrepeat\no1 endrepeat\nG1 X10\n"),
            (V{1, 11}));
  // continue in a repeat: the rest of the pass skipped, the count kept.
  EXPECT_EQ(motion_x("F6000 G91\no1 repeat [4]\nG1 X1\no1 continue\nG1 X100\no1 endrepeat\n"), (V{1, 2, 3, 4}));
}

TEST(GcodeControlFlow, SubroutinesTakeArgumentsAndReturnValues) {
  // #1.. are the arguments; the caller's #1 is restored; the return value is #<_value>.
  EXPECT_EQ(motion_x("o<square> sub\no<square> return [#1 * #1]\no<square> endsub\n#1 = 2\nF6000\n"
                     "o<square> call [3]\nG1 X#<_value>\nG1 X#1\nG1 X[#<_value_returned> * 100]\n"),
            (V{9, 2, 100}));
  // Subroutines defined after the main program; named locals stay inside the call.
  EXPECT_EQ(motion_x("#<w> = 5\nF6000\no100 call [30] [4]\nG1 X#<w>\nM2\no100 sub\n#<w> = [#1 + #2]\nG1 X#<w>\n"
                     "o100 endsub\n"),
            (V{34, 5}));
  // _globals are shared; recursion within the call depth.
  EXPECT_EQ(motion_x("o<down> sub\no1 if [#1 GT 0]\nG1 X#1 F6000\no<down> call [#1 - 1]\no1 endif\no<down> endsub\n"
                     "o<down> call [3]\n"),
            (V{3, 2, 1}));
}

TEST(GcodeControlFlow, ErrorsInsideASubroutineNameItAndTheCall) {
  EXPECT_EQ(first_error("o<bad> sub\nG1 X5000 F100\no<bad> endsub\nG0 X0\no<bad> call\n"),
            "p:2:4: X5000: target x = 5 m is outside the workspace [-1, 1] m (in o<bad> called from line 5)");
  EXPECT_EQ(first_error("o<in> sub\nG1 X[1/0] F100\no<in> endsub\no<out> sub\no<in> call\no<out> endsub\n"
                        "o<out> call\n"),
            "p:2:7: division by zero (in o<in> called from line 5, in o<out> called from line 7)");
}

TEST(GcodeControlFlow, EndlessLoopsAreRefusedAtCheckTime) {
  EXPECT_EQ(first_error("G0 X0\no1 while [1]\no1 endwhile\n"),
            "p:2:1: o1 while: more than 100000 iterations (a loop that does not end?)");
  EXPECT_EQ(first_error("G0 X0\no1 do\no1 while [1]\n"),
            "p:2:1: o1 do: more than 100000 iterations (a loop that does not end?)");
  EXPECT_EQ(first_error("o1 repeat [1e9]\n"), "p:1:13: expected an operator or ']' (found 'e')");
  EXPECT_EQ(first_error("o1 repeat [1000000000]\nG0 X0\no1 endrepeat\n"),
            "p:1:1: o1 repeat: 1000000000 iterations exceed the limit of 100000");
  EXPECT_EQ(first_error("o<r> sub\no<r> call\no<r> endsub\no<r> call\n"),
            "p:2:1: o<r> call: calls nested deeper than 32 (a recursion that does not end?) (in o<r> called "
            "from line 2, in o<r> called from line 2, in o<r> called from line 2, and 29 more calls)");
  // Nested loops of 1000 x 1000 passes: within the iteration bound, above the executed lines.
  GcodeOptions options;
  options.max_executed_lines = 100000;
  EXPECT_EQ(first_error("G0 X0\no1 repeat [1000]\no2 repeat [1000]\no2 endrepeat\no1 endrepeat\n", options),
            "p:3:1: o2 repeat: the program runs more than 100000 lines (a loop that does not end?)");
}

TEST(GcodeControlFlow, EndlessWhileWithMotionIsRefusedByTheLoader) {
  // The whole pipeline: nothing is planned, the error names the while line.
  const std::string text = "G21 G91 F6000\no10 while [1]\nG1 X1\nG1 X-1\no10 endwhile\nM2\n";
  const LoadedProgram p = load_gcode_program(text, "endless.ngc", test::cell("romp"));
  EXPECT_EQ(p.trajectory, nullptr);
  ASSERT_FALSE(p.errors.empty());
  EXPECT_EQ(p.errors.front().to_string(),
            "endless.ngc:2:1: o10 while: more than 100000 iterations (a loop that does not end?)");
}

TEST(GcodeControlFlow, StructureErrorsNameTheLines) {
  EXPECT_EQ(first_error("o1 if [1]\nG1 X1 F100\n"), "p:1:1: o1 if: no matching o1 endif");
  EXPECT_EQ(first_error("G0 X0\no1 endwhile\n"), "p:2:1: o1 endwhile without o1 while");
  EXPECT_EQ(first_error("o1 while [1]\no2 endwhile\no1 endwhile\n"),
            "p:2:1: o2 endwhile without o2 while (the open block is o1 while at line 1)");
  EXPECT_EQ(first_error("G0 X0\no3 break\n"), "p:2:1: o3 break: not inside a loop o3");
  EXPECT_EQ(first_error("o1 sub\no2 return\no1 endsub\n"), "p:2:1: o2 return: not inside subroutine o2");
  EXPECT_EQ(first_error("o1 if [1]\no2 sub\no2 endsub\no1 endif\n"),
            "p:2:1: o2 sub: a subroutine must not be defined inside o1 if (line 1)");
  EXPECT_EQ(first_error("o1 sub\no1 endsub\no1 sub\no1 endsub\n"), "p:3:1: o1 sub: o1 is defined twice (first at line 1)");
  EXPECT_EQ(first_error("o1 if [1]\no1 else\no1 elseif [1]\no1 endif\n"), "p:3:1: o1 elseif after o1 else (line 2)");
  EXPECT_EQ(first_error("G0 X0\no<nothing> call [1]\n"),
            "p:2:1: o<nothing> call: no subroutine o<nothing> in the program (subroutine files are not supported)");
  GcodeOptions options;
  options.max_nesting = 2;
  EXPECT_EQ(first_error("o1 if [1]\no2 if [1]\no3 if [1]\no3 endif\no2 endif\no1 endif\n", options),
            "p:3:1: o3 if: blocks nested deeper than 2");
}

TEST(GcodeControlFlow, MotionAfterM2InsideASubroutineEndsTheProgram) {
  EXPECT_EQ(motion_x("o1 sub\nG1 X3 F6000\nM2\no1 endsub\no1 call\nG1 X9\n"), (V{3}));
}

}  // namespace
}  // namespace cdpr
