#pragma once
// Reader of one RS-274/NGC line (LinuxCNC spelling, docs/gcode.md): words "letter value"
// (case-insensitive, spaces allowed between the letter and the value), comments "( ... )" and
// "; ...", a line "%" (program delimiter). Numbers: [+-] digits [. digits] (no exponent: E is a
// word letter). Rejected: block delete '/', nested or unclosed comments, and any byte that is not
// printable ASCII, tab or CR (binary data).
//
// With parameters (read_gcode_line) a value may also be an expression, as in LinuxCNC:
//   value      := number | '[' expression ']' | '#' parameter | function | ('+' | '-') value
//   parameter  := number | '<' name '>' | '[' expression ']' | '#' parameter   (#1 .. #5602)
//   function   := ABS ACOS ASIN COS EXP FIX FUP LN ROUND SIN SQRT TAN '[' expression ']'
//               | ATAN '[' expression ']' '/' '[' expression ']' | EXISTS '[' '#<' name '>' ']'
//   expression := value { operator value }, evaluated left to right by precedence:
//                 ** > * / MOD > + - > EQ NE GT GE LT LE > AND OR XOR
// Angles in degrees; EQ / NE compare within 1e-4 (LinuxCNC's tolerance); MOD has the sign of its
// divisor's magnitude (result in [0, |b|)). Names are case-insensitive and spaces inside them are
// ignored. A line may assign parameters ("#1 = 2", "#<depth> = [#1 * 2]"): every value on the line
// is read with the values from before the line (the caller applies the assignments afterwards).
// An O-word line ("o100 sub", "o<raster> call [1] [2]", "o101 if [#1 GT 0]", ...) carries its
// label, its keyword and its values, and nothing else but comments.
// Without parameters (tokenize_gcode_line) '#' and '[' are rejected and O is a plain word letter.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cdpr {

struct GcodeWord {
  char letter = 0;         // upper case
  double value = 0.0;      // the value as written or evaluated
  int column = 0;          // 1-based column of the letter
  std::string_view text;   // the word as written, e.g. "X12.5" or "X[#1+2]" (view into the line)
};

enum class [[nodiscard]] TokenizeStatus { kOk, kError };

struct TokenizeError {
  int column = 0;          // 1-based
  std::string message;
};

// Parameter values seen by expressions. Names arrive in lower case without spaces.
class GcodeParameterReader {
 public:
  virtual ~GcodeParameterReader() = default;
  // Value of #index, index in [1, kGcodeParameterCount - 1] (checked by the reader).
  [[nodiscard]] virtual double numbered(int index) const = 0;
  // Value of #<name>; false when the parameter is not defined.
  [[nodiscard]] virtual bool named(std::string_view name, double& value) const = 0;
};

constexpr int kGcodeParameterCount = 5603;  // numbered parameters #1 .. #5602 (LinuxCNC)

enum class OwordKind : std::uint8_t {
  kNone, kSub, kEndsub, kCall, kReturn, kIf, kElseif, kElse, kEndif, kWhile, kEndwhile, kDo,
  kRepeat, kEndrepeat, kBreak, kContinue,
};
[[nodiscard]] const char* to_string(OwordKind kind);  // "sub", "endsub", ...

struct GcodeAssignment {
  int column = 0;          // 1-based column of '#'
  int index = 0;           // numbered parameter, 0 for a named one
  std::string name;        // named parameter (lower case, no spaces)
  double value = 0.0;
};

struct GcodeOword {
  OwordKind kind = OwordKind::kNone;
  std::string label;               // "o100" or "o<raster>" (lower case, no spaces)
  int column = 0;                  // 1-based column of the O
  bool has_value = false;          // if/elseif/while/repeat (always), return/endsub (optional)
  double value = 0.0;
  std::vector<double> arguments;   // call: the values of #1, #2, ... in the subroutine
};

struct GcodeLine {
  std::vector<GcodeWord> words;
  std::vector<GcodeAssignment> assignments;  // in the order written
  GcodeOword oword;
  void clear() {
    words.clear();
    assignments.clear();
    oword.kind = OwordKind::kNone;
    oword.arguments.clear();
  }
};

// Splits `line` into words (cleared first), literal numbers only. On an error, `error` names the
// column and the cause.
[[nodiscard]] TokenizeStatus tokenize_gcode_line(std::string_view line, std::vector<GcodeWord>& words,
                                                 TokenizeError& error);

// Reads `line` (out cleared first) with expressions, parameter assignments and O-words, values
// read through `parameters`. `parameters` null: structure only (every parameter reads 0, no
// arithmetic error is reported), for the scan of a program's O-word structure.
[[nodiscard]] TokenizeStatus read_gcode_line(std::string_view line,
                                             const GcodeParameterReader* parameters,
                                             GcodeLine& out, TokenizeError& error);

// True when the first item of `line` (after spaces and an optional N word) is an O-word: a cheap
// test that avoids reading plain lines twice.
[[nodiscard]] bool starts_with_oword(std::string_view line);

}  // namespace cdpr
