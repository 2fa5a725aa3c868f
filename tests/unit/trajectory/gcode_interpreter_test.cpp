#include "cdpr/trajectory/gcode_interpreter.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/gcode_tokenizer.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

std::string read_file(const std::string& relative) {
  std::ifstream in(std::string(CDPR_SOURCE_DIR) + "/" + relative, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string first_error(const std::string& text, const std::string& name, const std::string& cell) {
  const LoadedProgram p = load_gcode_program(text, name, test::cell(cell));
  EXPECT_EQ(p.trajectory, nullptr) << name << ": a rejected program must not produce motion";
  return p.errors.empty() ? std::string("(accepted)") : p.errors.front().to_string();
}

TEST(GcodeTokenizer, WordsCommentsAndColumns) {
  std::vector<GcodeWord> words;
  TokenizeError err;
  ASSERT_EQ(tokenize_gcode_line("n10 g1 x-1.5 Y .25 (comment) f 600 ; rest", words, err),
            TokenizeStatus::kOk);
  ASSERT_EQ(words.size(), 5u);
  EXPECT_EQ(words[0].letter, 'N');
  EXPECT_EQ(words[2].letter, 'X');
  EXPECT_DOUBLE_EQ(words[2].value, -1.5);
  EXPECT_EQ(words[2].column, 8);
  EXPECT_DOUBLE_EQ(words[3].value, 0.25);
  EXPECT_DOUBLE_EQ(words[4].value, 600.0);
  EXPECT_EQ(words[4].text, "f 600");
  EXPECT_EQ(tokenize_gcode_line("G1 X1 (open", words, err), TokenizeStatus::kError);
  EXPECT_EQ(err.column, 7);
  EXPECT_EQ(tokenize_gcode_line("G1 X#1", words, err), TokenizeStatus::kError);
  EXPECT_EQ(err.message, "word 'X' has no number (found '#')");
  EXPECT_EQ(tokenize_gcode_line("  %  ", words, err), TokenizeStatus::kOk);
  EXPECT_TRUE(words.empty());
}

struct BadCase {
  const char* file;
  const char* cell;
  const char* error;
};

TEST(GcodeBadPrograms, EachIsRejectedWithItsExactError) {
  const BadCase cases[] = {
      {"unknown_word.ngc", "romp", "unknown_word.ngc:2:15: S500: unsupported word (letter S)"},
      {"missing_feed.ngc", "romp",
       "missing_feed.ngc:2:1: G1: missing feed rate (no F word programmed before this G1)"},
      {"inconsistent_arc.ngc", "romp",
       "inconsistent_arc.ngc:3:1: G2: radius to the end of the arc (70 mm) differs from the "
       "radius to its start (30 mm)"},
      {"out_of_workspace.ngc", "romp",
       "out_of_workspace.ngc:2:4: X2500: target x = 2.5 m is outside the workspace [-1, 1] m"},
      {"through_infeasible_region.ngc", "romp", ""},
      {"tension_infeasible.ngc", "rowc",
       "tension_infeasible.ngc:5:1: G1: pose (1.5000, 0.3500, 1.0585) m at t = 33.840 s is outside the "
       "feasible workspace: no feasible tension distribution in [17, 143] N for 14 kg (cables 3 5 6)"},
      {"absurd_feed.ngc", "romp",
       "absurd_feed.ngc:2:9: F600000: feed 10 m/s exceeds the cell's speed limit 1 m/s"},
      {"binary_garbage.ngc", "romp",
       "binary_garbage.ngc:1:1: invalid byte 0x7F (not a G-code text file?)"},
      {"empty.ngc", "romp", "empty.ngc:1:1: empty program: no motion, dwell or output"},
  };
  for (const BadCase& c : cases) {
    const std::string text = read_file(std::string("tests/data/gcode/bad/") + c.file);
    const std::string error = first_error(text, c.file, c.cell);
    if (std::string(c.error).empty()) {
      // The sampled path leaves the feasible workspace in the middle of the arc.
      EXPECT_EQ(error.rfind(std::string(c.file) + ":4:1: G3: pose (", 0), 0u) << error;
      EXPECT_NE(error.find("is outside the feasible workspace: outside the workspace box"),
                std::string::npos)
          << error;
    } else {
      EXPECT_EQ(error, c.error);
    }
  }
}

TEST(GcodeBadPrograms, MoreErrorsNameTheirWord) {
  struct Case { const char* text; const char* error; };
  const Case cases[] = {
      {"G1 X10 X20 F100", "p:1:8: X20: X given twice on the line (first X10)"},
      {"G1 G0 X10", "p:1:4: G0: same modal group as G1 on the line"},
      {"G43 X1", "p:1:1: G43: unsupported G-code"},
      {"M3", "p:1:1: M3: unsupported M-code"},
      {"X10", "p:1:1: X10: axis word without motion mode (G0, G1, G2 or G3)"},
      {"G1 X10 F100 P2", "p:1:13: P2: unused word (P goes with G4, G64 or M62-M65)"},
      {"G4", "p:1:1: G4: missing P word (dwell time in seconds)"},
      {"M64 P9", "p:1:5: M64 P9: output 9 is not mapped by the cell; mapped: 0 (magnet) 1 (magnet) 2 "
                 "(magnet) 3 (magnet) 4 (magnet)"},
      {"M8", "p:1:1: M8: the cell has no water jet"},
      {"G1 W10 F100", "p:1:4: W10: the cell has no tool axis"},
      {"G2 X10 Y-120 R2 F100", "p:1:14: R2: radius 0.002 m is smaller than half the chord 0.005 m"},
      {"G1 X1 F0", "p:1:7: F0: feed rate must be > 0"},
      {"/G1 X1", "p:1:1: block delete '/' is not supported"},
      {"G1 X1 F100 (unclosed", "p:1:12: unclosed comment: '(' without ')'"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(first_error(c.text, "p", "romp"), c.error);
  }
}

TEST(GcodeBadPrograms, HundredThousandLinesWithAnErrorAtTheEnd) {
  // 99 999 valid short moves of 1 mm back and forth, then an out-of-workspace target on line
  // 100 000: the error is found and nothing is planned.
  std::string text = "G21 G90 G64 P0.1 F6000\n";
  for (int i = 2; i < 100000; ++i) text += (i % 2 == 0) ? "G1 X1 Y-120\n" : "G1 X0 Y-120\n";
  text += "G1 Z3000\n";
  EXPECT_EQ(first_error(text, "long.ngc", "romp"),
            "long.ngc:100000:4: Z3000: target z = 3 m is outside the workspace [0.5, 2.4] m");
  // The same program with a line limit is rejected on its length.
  ProgramOptions options;
  options.gcode.max_lines = 50000;
  const LoadedProgram p = load_gcode_program(text, "long.ngc", test::cell("romp"), options);
  ASSERT_FALSE(p.errors.empty());
  EXPECT_EQ(p.errors.front().to_string(), "long.ngc:50001:1: program longer than 50000 lines");
}

TEST(GcodeInterpreter, ModalStateUnitsAndIncrementalMoves) {
  const CellModel& cell = test::cell("romp");
  GcodeProgram program;
  const auto errors = interpret_gcode("G20 G91 G1 X1 F60\nG21 G90 Y-100\n", "p", cell, cell.home,
                                      0.0, GcodeOptions{}, program);
  ASSERT_TRUE(errors.empty()) << errors.front().to_string();
  ASSERT_EQ(program.steps.size(), 3u);  // two motions and the implicit end
  EXPECT_NEAR(program.steps[0].segment.end.x(), 0.0254, 1e-12);
  EXPECT_NEAR(program.steps[0].limits.speed, 0.0254, 1e-12);  // 60 in/min = 1 in/s
  EXPECT_NEAR(program.steps[1].segment.end.y(), -0.1, 1e-12);
  EXPECT_NEAR(program.steps[1].segment.end.x(), 0.0254, 1e-12);
  EXPECT_EQ(program.steps[2].event, EventKind::kProgramEnd);
}

}  // namespace
}  // namespace cdpr
