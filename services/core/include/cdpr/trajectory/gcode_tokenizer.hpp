#pragma once
// Lexer of one RS-274/NGC line (LinuxCNC spelling): words "letter number" (case-insensitive,
// spaces allowed between the letter and the number), comments "( ... )" and "; ...", a line "%"
// (program delimiter). Numbers: [+-] digits [. digits] (no exponent: E is a word letter).
// Rejected: block delete '/', expressions and parameters ('[', '#', ...), nested or unclosed
// comments, and any byte that is not printable ASCII, tab or CR (binary data).

#include <string>
#include <string_view>
#include <vector>

namespace cdpr {

struct GcodeWord {
  char letter = 0;         // upper case
  double value = 0.0;      // the number as written
  int column = 0;          // 1-based column of the letter
  std::string_view text;   // the word as written, e.g. "X12.5" (view into the source line)
};

enum class [[nodiscard]] TokenizeStatus { kOk, kError };

struct TokenizeError {
  int column = 0;          // 1-based
  std::string message;
};

// Splits `line` into words (cleared first). On an error, `error` names the column and the cause.
[[nodiscard]] TokenizeStatus tokenize_gcode_line(std::string_view line, std::vector<GcodeWord>& words,
                                                 TokenizeError& error);

}  // namespace cdpr
