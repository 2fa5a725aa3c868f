#include "cdpr/trajectory/gcode_tokenizer.hpp"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3 (GCC bug 105329).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <charconv>
#include <cstdio>

namespace cdpr {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool is_binary(unsigned char c) { return (c < 0x20 && c != '\t' && c != '\r') || c >= 0x7f; }

std::string hex_byte(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(c));
  return buf;
}

}  // namespace

TokenizeStatus tokenize_gcode_line(std::string_view line, std::vector<GcodeWord>& words,
                                   TokenizeError& error) {
  words.clear();
  const std::size_t n = line.size();
  // Binary data anywhere on the line (even in a comment) is rejected first.
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (is_binary(c)) {
      error = {static_cast<int>(i) + 1,
               "invalid byte " + hex_byte(c) + " (not a G-code text file?)"};
      return TokenizeStatus::kError;
    }
  }
  std::size_t i = 0;
  while (i < n && is_space(line[i])) ++i;
  if (i < n && line[i] == '%') {
    std::size_t j = i + 1;
    while (j < n && is_space(line[j])) ++j;
    if (j == n) return TokenizeStatus::kOk;  // program delimiter line
    error = {static_cast<int>(i) + 1, "'%' must be alone on its line"};
    return TokenizeStatus::kError;
  }
  while (i < n) {
    const char c = line[i];
    const int column = static_cast<int>(i) + 1;
    if (is_space(c)) {
      ++i;
      continue;
    }
    if (c == ';') break;
    if (c == '(') {
      std::size_t j = i + 1;
      while (j < n && line[j] != ')') {
        if (line[j] == '(') {
          error = {static_cast<int>(j) + 1, "nested comment '(' inside a comment"};
          return TokenizeStatus::kError;
        }
        ++j;
      }
      if (j == n) {
        error = {column, "unclosed comment: '(' without ')'"};
        return TokenizeStatus::kError;
      }
      i = j + 1;
      continue;
    }
    if (c == ')') {
      error = {column, "')' without '('"};
      return TokenizeStatus::kError;
    }
    if (c == '/') {
      error = {column, "block delete '/' is not supported"};
      return TokenizeStatus::kError;
    }
    if (!is_letter(c)) {
      error = {column, std::string("unexpected character '") + c + "'"};
      return TokenizeStatus::kError;
    }
    const char letter = static_cast<char>(c >= 'a' ? c - 'a' + 'A' : c);
    std::size_t j = i + 1;
    while (j < n && is_space(line[j])) ++j;
    const std::size_t number_begin = j;
    bool negative = false;
    if (j < n && (line[j] == '+' || line[j] == '-')) {
      negative = line[j] == '-';
      ++j;
      while (j < n && is_space(line[j])) ++j;
    }
    const std::size_t digits_begin = j;
    std::size_t digits = 0;
    while (j < n && is_digit(line[j])) {
      ++j;
      ++digits;
    }
    if (j < n && line[j] == '.') {
      ++j;
      while (j < n && is_digit(line[j])) {
        ++j;
        ++digits;
      }
    }
    if (digits == 0) {
      error = {column, std::string("word '") + letter + "' has no number" +
                           (number_begin < n ? std::string(" (found '") + line[number_begin] + "')"
                                             : std::string())};
      return TokenizeStatus::kError;
    }
    double value = 0.0;
    // from_chars accepts "1.", ".5" and "12".
    const auto result = std::from_chars(line.data() + digits_begin, line.data() + j, value);
    if (result.ec != std::errc() || result.ptr != line.data() + j) {
      error = {column, std::string("word '") + letter + "': number out of range"};
      return TokenizeStatus::kError;
    }
    GcodeWord w;
    w.letter = letter;
    w.value = negative ? -value : value;
    w.column = column;
    w.text = line.substr(i, j - i);
    words.push_back(w);
    i = j;
  }
  return TokenizeStatus::kOk;
}

}  // namespace cdpr
