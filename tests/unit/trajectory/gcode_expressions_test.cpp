// Expressions and parameters of the G-code reader (gcode_tokenizer.hpp) and the interpreter's
// parameter semantics (gcode_interpreter.hpp), against hand-computed values.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/gcode_interpreter.hpp"
#include "cdpr/trajectory/gcode_tokenizer.hpp"
#include "cdpr/trajectory/program_loader.hpp"

namespace cdpr {
namespace {

class MapParameters final : public GcodeParameterReader {
 public:
  std::map<int, double> numbers;
  std::map<std::string, double, std::less<>> names;
  [[nodiscard]] double numbered(int index) const override {
    const auto it = numbers.find(index);
    return it == numbers.end() ? 0.0 : it->second;
  }
  [[nodiscard]] bool named(std::string_view name, double& value) const override {
    const auto it = names.find(name);
    if (it == names.end()) return false;
    value = it->second;
    return true;
  }
};

// The value of "X<expression>" read with `p`.
double x_of(const std::string& expression, const MapParameters& p = {}) {
  GcodeLine line;
  TokenizeError error;
  const TokenizeStatus status = read_gcode_line("X" + expression, &p, line, error);
  EXPECT_EQ(status, TokenizeStatus::kOk) << expression << ": " << error.message;
  if (status != TokenizeStatus::kOk || line.words.size() != 1) return std::nan("");
  return line.words[0].value;
}

std::string error_of(const std::string& text, const MapParameters& p = {}) {
  GcodeLine line;
  TokenizeError error;
  if (read_gcode_line(text, &p, line, error) == TokenizeStatus::kOk) return "(accepted)";
  return std::to_string(error.column) + ": " + error.message;
}

TEST(GcodeExpressions, OperatorsAssociateLeftByPrecedence) {
  EXPECT_DOUBLE_EQ(x_of("[1 + 2 * 3]"), 7.0);
  EXPECT_DOUBLE_EQ(x_of("[[1 + 2] * 3]"), 9.0);
  EXPECT_DOUBLE_EQ(x_of("[2 ** 3 ** 2]"), 64.0);  // (2^3)^2, left to right
  EXPECT_DOUBLE_EQ(x_of("[10 - 4 - 3]"), 3.0);
  EXPECT_DOUBLE_EQ(x_of("[12 / 3 / 2]"), 2.0);
  EXPECT_DOUBLE_EQ(x_of("[2 * 3 ** 2]"), 18.0);
  EXPECT_DOUBLE_EQ(x_of("[-5 MOD 3]"), 1.0);   // result in [0, |b|)
  EXPECT_DOUBLE_EQ(x_of("[7 mod 3]"), 1.0);
  EXPECT_DOUBLE_EQ(x_of("[1 + 1 EQ 2]"), 1.0);  // + before EQ
  EXPECT_DOUBLE_EQ(x_of("[1 EQ 1.00005]"), 1.0);  // within LinuxCNC's 1e-4
  EXPECT_DOUBLE_EQ(x_of("[1 EQ 1.001]"), 0.0);
  EXPECT_DOUBLE_EQ(x_of("[1 NE 1.001]"), 1.0);
  EXPECT_DOUBLE_EQ(x_of("[2 GT 1 AND 3 LT 2]"), 0.0);
  EXPECT_DOUBLE_EQ(x_of("[1 OR 0 XOR 1]"), 0.0);  // (1 OR 0) XOR 1
  EXPECT_DOUBLE_EQ(x_of("[3 GE 3]"), 1.0);
  EXPECT_DOUBLE_EQ(x_of("[3 LE 2.9]"), 0.0);
  EXPECT_DOUBLE_EQ(x_of("-[2 + 3]"), -5.0);
  EXPECT_DOUBLE_EQ(x_of("[-[2] * -3]"), 6.0);
}

TEST(GcodeExpressions, FunctionsInDegrees) {
  EXPECT_NEAR(x_of("[SIN[30]]"), 0.5, 1e-15);
  EXPECT_NEAR(x_of("COS[60]"), 0.5, 1e-15);
  EXPECT_NEAR(x_of("[TAN[45]]"), 1.0, 1e-15);
  EXPECT_NEAR(x_of("[ATAN[1]/[1]]"), 45.0, 1e-12);
  EXPECT_NEAR(x_of("[ATAN[1]/[-1]]"), 135.0, 1e-12);  // both signs: atan2
  EXPECT_NEAR(x_of("[ASIN[0.5]]"), 30.0, 1e-12);
  EXPECT_NEAR(x_of("[ACOS[0.5]]"), 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(x_of("[SQRT[16] + ABS[-2]]"), 6.0);
  EXPECT_DOUBLE_EQ(x_of("[FIX[-1.5]]"), -2.0);
  EXPECT_DOUBLE_EQ(x_of("[FUP[1.2]]"), 2.0);
  EXPECT_DOUBLE_EQ(x_of("[ROUND[2.5]]"), 3.0);
  EXPECT_NEAR(x_of("[LN[EXP[2]]]"), 2.0, 1e-15);
  MapParameters p;
  p.names["depth"] = 3.0;
  EXPECT_DOUBLE_EQ(x_of("[EXISTS[#<depth>] + EXISTS[#<nothing>]]", p), 1.0);
}

TEST(GcodeExpressions, ParametersNumberedNamedAndIndirect) {
  MapParameters p;
  p.numbers[1] = 2.0;
  p.numbers[2] = 7.5;
  p.numbers[5221] = 800.0;
  p.names["depth"] = -4.0;
  p.names["_global"] = 11.0;
  EXPECT_DOUBLE_EQ(x_of("#2", p), 7.5);
  EXPECT_DOUBLE_EQ(x_of("##1", p), 7.5);            // #[#1] = #2
  EXPECT_DOUBLE_EQ(x_of("#[#1 + 5219]", p), 800.0);  // #5221
  EXPECT_DOUBLE_EQ(x_of("-#2", p), -7.5);
  EXPECT_DOUBLE_EQ(x_of("#<Depth>", p), -4.0);       // case-insensitive
  EXPECT_DOUBLE_EQ(x_of("#< de pth >", p), -4.0);    // spaces ignored
  EXPECT_DOUBLE_EQ(x_of("[#<_global> - #<depth>]", p), 15.0);
  EXPECT_DOUBLE_EQ(x_of("#3", p), 0.0);  // numbered parameters start at 0
}

TEST(GcodeExpressions, AssignmentsAndOwordsAreRead) {
  MapParameters p;
  p.numbers[1] = 4.0;
  GcodeLine line;
  TokenizeError error;
  ASSERT_EQ(read_gcode_line("#1 = [#1 + 1] #<a> = #1 G1 X#1", &p, line, error), TokenizeStatus::kOk)
      << error.message;
  ASSERT_EQ(line.assignments.size(), 2u);
  EXPECT_EQ(line.assignments[0].index, 1);
  EXPECT_DOUBLE_EQ(line.assignments[0].value, 5.0);
  EXPECT_EQ(line.assignments[1].name, "a");
  EXPECT_DOUBLE_EQ(line.assignments[1].value, 4.0);  // the values from before the line
  ASSERT_EQ(line.words.size(), 2u);
  EXPECT_DOUBLE_EQ(line.words[1].value, 4.0);
  EXPECT_EQ(line.words[1].text, "X#1");
  ASSERT_EQ(read_gcode_line("N10 o<Raster> call [1] [#1 * 2] (three panes)", &p, line, error),
            TokenizeStatus::kOk)
      << error.message;
  EXPECT_EQ(line.oword.kind, OwordKind::kCall);
  EXPECT_EQ(line.oword.label, "o<raster>");
  EXPECT_EQ(line.oword.column, 5);
  ASSERT_EQ(line.oword.arguments.size(), 2u);
  EXPECT_DOUBLE_EQ(line.oword.arguments[1], 8.0);
  ASSERT_EQ(read_gcode_line("o0100 while [#1 LT 10]", &p, line, error), TokenizeStatus::kOk);
  EXPECT_EQ(line.oword.label, "o100");
  EXPECT_EQ(line.oword.kind, OwordKind::kWhile);
  EXPECT_DOUBLE_EQ(line.oword.value, 1.0);
}

TEST(GcodeExpressions, ErrorsNameTheColumnAndTheCause) {
  MapParameters p;
  EXPECT_EQ(error_of("G1 X[1/0]", p), "7: division by zero");
  EXPECT_EQ(error_of("G1 X[SQRT[-1]]", p), "6: SQRT of the negative number -1");
  EXPECT_EQ(error_of("G1 X#<depth>", p), "5: #<depth> is not defined");
  EXPECT_EQ(error_of("G1 X[1 +]", p), "9: expected a number (found ']')");
  EXPECT_EQ(error_of("G1 X[1 + 2", p), "5: unclosed '[': no matching ']'");
  EXPECT_EQ(error_of("G1 X#6000", p), "6: parameter number 6000 outside [1, 5602]");
  EXPECT_EQ(error_of("G1 X[FOO[1]]", p), "6: unknown function 'FOO'");
  EXPECT_EQ(error_of("#1 5", p), "1: a parameter outside a value must be assigned: expected '=' after it");
  EXPECT_EQ(error_of("G1 o100 call", p), "4: the O-word must be the first word of the line");
  EXPECT_EQ(error_of("o100 jump", p),
            "6: o100: unknown keyword 'jump' (sub endsub call return if elseif else endif while endwhile do "
            "repeat endrepeat break continue)");
  EXPECT_EQ(error_of("o100 if", p), "1: o100 if: missing its value [ ... ]");
  EXPECT_EQ(error_of("o100 endif G1", p),
            "12: o100 endif: unexpected 'G' (an O-word line holds nothing else but comments)");
  // Structure scan (no parameters): no arithmetic error, undefined names read 0.
  GcodeLine line;
  TokenizeError error;
  EXPECT_EQ(read_gcode_line("o1 if [#<later> / 0]", nullptr, line, error), TokenizeStatus::kOk);
}

// --- The interpreter: parameters set and read across lines ---------------------------------

GcodeProgram run(const std::string& text, const std::string& cell_name, std::vector<GcodeError>* errors_out = nullptr) {
  const CellModel& cell = test::cell(cell_name);
  GcodeProgram program;
  const auto errors = interpret_gcode(text, "p", cell, cell.home, 0.0, GcodeOptions{}, program);
  if (errors_out != nullptr) {
    *errors_out = errors;
  } else {
    EXPECT_TRUE(errors.empty()) << errors.front().to_string();
  }
  return program;
}

TEST(GcodeParameters, AssignedValuesDriveTheTargets) {
  // ROMP home (0, -0.12, 1.5175) m.
  const GcodeProgram p = run("#1 = 100\n#<depth> = [#1 * 2]\nG1 X#1 Y[#<depth> - 320] F6000\n", "romp");
  ASSERT_EQ(p.steps.size(), 2u);
  EXPECT_NEAR(p.steps[0].segment.end.x(), 0.1, 1e-12);
  EXPECT_NEAR(p.steps[0].segment.end.y(), -0.12, 1e-12);
  EXPECT_NEAR(p.steps[0].segment.end.z(), 1.5175, 1e-12);
}

TEST(GcodeParameters, AnAssignmentTakesEffectAfterItsLine) {
  const GcodeProgram p = run("#1 = 5\n#1 = 10 G1 X#1 F6000\nG1 X#1\n", "romp");
  ASSERT_EQ(p.steps.size(), 3u);
  EXPECT_NEAR(p.steps[0].segment.end.x(), 0.005, 1e-12);  // the old #1
  EXPECT_NEAR(p.steps[1].segment.end.x(), 0.010, 1e-12);
}

TEST(GcodeParameters, InchUnitsApplyToParameterValues) {
  const GcodeProgram p = run("#<x> = 2\nG20 G1 X#<x> F60\n", "romp");
  EXPECT_NEAR(p.steps[0].segment.end.x(), 0.0508, 1e-12);
}

TEST(GcodeParameters, CurrentPositionParameters) {
  // #5420..#5422: the current point in program coordinates and units.
  const GcodeProgram p = run("G1 X250 F6000\nG1 Y[#5420 - 370]\n", "romp");
  EXPECT_NEAR(p.steps[1].segment.end.y(), -0.12, 1e-12);
}

TEST(GcodeParameters, UndefinedNamedParameterIsAnErrorOfItsLine) {
  std::vector<GcodeError> errors;
  (void)run("G1 X10 F6000\nG1 X#<width>\n", "romp", &errors);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.front().to_string(), "p:2:5: #<width> is not defined");
}

TEST(GcodeParameters, UnsupportedWordsStayNamed) {
  std::vector<GcodeError> errors;
  (void)run("#1 = 3\nG1 X#1 S[#1 * 100] F6000\n", "romp", &errors);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.front().to_string(), "p:2:8: S[#1 * 100]: unsupported word (letter S)");
  (void)run("G43 H#1\n", "romp", &errors);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.front().to_string(), "p:1:5: H#1: unsupported word (letter H)");
  (void)run("G[40 + 3] X1\n", "romp", &errors);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.front().to_string(), "p:1:1: G[40 + 3]: unsupported G-code");
}

}  // namespace
}  // namespace cdpr
