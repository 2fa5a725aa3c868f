#include "cdpr/trajectory/gcode_tokenizer.hpp"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3 (GCC bug 105329).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace cdpr {

const char* to_string(OwordKind kind) {
  switch (kind) {
    case OwordKind::kNone: return "none";
    case OwordKind::kSub: return "sub";
    case OwordKind::kEndsub: return "endsub";
    case OwordKind::kCall: return "call";
    case OwordKind::kReturn: return "return";
    case OwordKind::kIf: return "if";
    case OwordKind::kElseif: return "elseif";
    case OwordKind::kElse: return "else";
    case OwordKind::kEndif: return "endif";
    case OwordKind::kWhile: return "while";
    case OwordKind::kEndwhile: return "endwhile";
    case OwordKind::kDo: return "do";
    case OwordKind::kRepeat: return "repeat";
    case OwordKind::kEndrepeat: return "endrepeat";
    case OwordKind::kBreak: return "break";
    case OwordKind::kContinue: return "continue";
  }
  return "?";
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;  // [rad/deg]
constexpr double kEqualTolerance = 1e-4;            // EQ / NE (LinuxCNC TOLERANCE_EQUAL)

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool is_binary(unsigned char c) { return (c < 0x20 && c != '\t' && c != '\r') || c >= 0x7f; }
char lower(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }
char upper(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }

std::string hex_byte(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(c));
  return buf;
}

std::string fmt(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

// Case-insensitive comparison of `text` with the lower-case `word`.
bool equals_word(std::string_view text, std::string_view word) {
  if (text.size() != word.size()) return false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    if (lower(text[k]) != word[k]) return false;
  }
  return true;
}

enum class Op : std::uint8_t {
  kNone, kPower, kTimes, kDivide, kMod, kPlus, kMinus, kEq, kNe, kGt, kGe, kLt, kLe, kAnd, kOr, kXor,
};

int precedence(Op op) {
  switch (op) {
    case Op::kPower: return 6;
    case Op::kTimes: case Op::kDivide: case Op::kMod: return 5;
    case Op::kPlus: case Op::kMinus: return 4;
    case Op::kEq: case Op::kNe: case Op::kGt: case Op::kGe: case Op::kLt: case Op::kLe: return 3;
    case Op::kAnd: case Op::kOr: case Op::kXor: return 2;
    case Op::kNone: return 0;
  }
  return 0;
}

class LineReader {
 public:
  LineReader(std::string_view line, const GcodeParameterReader* parameters, bool expressions,
             TokenizeError& error)
      : line_(line), n_(line.size()), parameters_(parameters), expressions_(expressions),
        error_(error) {}

  TokenizeStatus read(std::vector<GcodeWord>& words, GcodeLine* out);

 private:
  bool fail(std::size_t pos, std::string message) {
    error_ = {static_cast<int>(pos) + 1, std::move(message)};
    return false;
  }
  // An arithmetic error: reported when evaluating, ignored (value 0) when scanning structure.
  bool math_fail(std::size_t pos, std::string message, double& out) {
    out = 0.0;
    if (parameters_ == nullptr) return true;
    return fail(pos, std::move(message));
  }
  void skip_spaces() {
    while (i_ < n_ && is_space(line_[i_])) ++i_;
  }
  [[nodiscard]] char peek() const { return i_ < n_ ? line_[i_] : '\0'; }
  bool number(double& out, const char* what);
  bool value(double& out);
  bool bracket(double& out);
  bool expression(double& out);
  bool binary(int min_precedence, double& out);
  Op peek_operator(std::size_t& length);
  bool apply(Op op, std::size_t pos, double& left, double right);
  bool function(double& out);
  bool parameter_name(std::string& name);
  bool parameter_index(int& index);
  bool parameter(double& out);
  bool assignment(GcodeLine& out);
  bool oword(GcodeLine& out, bool first);

  std::string_view line_;
  std::size_t n_;
  std::size_t i_ = 0;
  const GcodeParameterReader* parameters_;
  bool expressions_;
  TokenizeError& error_;
  int depth_ = 0;  // nesting of brackets and parameter references
};

constexpr int kMaxDepth = 64;  // nested brackets / parameter references on one line

// [+-] digits [. digits], spaces allowed after the sign. `what` names the word for messages.
bool LineReader::number(double& out, const char* what) {
  std::size_t j = i_;
  bool negative = false;
  if (j < n_ && (line_[j] == '+' || line_[j] == '-')) {
    negative = line_[j] == '-';
    ++j;
    while (j < n_ && is_space(line_[j])) ++j;
  }
  const std::size_t digits_begin = j;
  std::size_t digits = 0;
  while (j < n_ && is_digit(line_[j])) {
    ++j;
    ++digits;
  }
  if (j < n_ && line_[j] == '.') {
    ++j;
    while (j < n_ && is_digit(line_[j])) {
      ++j;
      ++digits;
    }
  }
  if (digits == 0) {
    return fail(i_, std::string("expected a number") +
                        (i_ < n_ ? std::string(" (found '") + line_[i_] + "')" : std::string()) +
                        (what != nullptr ? std::string(" in ") + what : std::string()));
  }
  double v = 0.0;
  // from_chars accepts "1.", ".5" and "12".
  const auto result = std::from_chars(line_.data() + digits_begin, line_.data() + j, v);
  if (result.ec != std::errc() || result.ptr != line_.data() + j) {
    return fail(i_, "number out of range");
  }
  out = negative ? -v : v;
  i_ = j;
  return true;
}

bool LineReader::bracket(double& out) {
  skip_spaces();
  if (peek() != '[') return fail(i_, std::string("expected '['") +
                                         (i_ < n_ ? std::string(" (found '") + line_[i_] + "')"
                                                  : std::string(" (end of line)")));
  const std::size_t open = i_;
  ++i_;
  if (++depth_ > kMaxDepth) return fail(open, "expression nested deeper than 64 levels");
  if (!expression(out)) return false;
  skip_spaces();
  if (peek() != ']') {
    return fail(i_ < n_ ? i_ : open, i_ < n_ ? std::string("expected ']' or an operator (found '") +
                                                   line_[i_] + "')"
                                             : std::string("unclosed '[': no matching ']'"));
  }
  ++i_;
  --depth_;
  return true;
}

bool LineReader::expression(double& out) { return binary(1, out); }

Op LineReader::peek_operator(std::size_t& length) {
  skip_spaces();
  length = 1;
  if (i_ >= n_) return Op::kNone;
  const char c = line_[i_];
  switch (c) {
    case '*':
      if (i_ + 1 < n_ && line_[i_ + 1] == '*') {
        length = 2;
        return Op::kPower;
      }
      return Op::kTimes;
    case '/': return Op::kDivide;
    case '+': return Op::kPlus;
    case '-': return Op::kMinus;
    default: break;
  }
  if (!is_letter(c)) return Op::kNone;
  std::size_t j = i_;
  while (j < n_ && is_letter(line_[j])) ++j;
  const std::string_view w = line_.substr(i_, j - i_);
  length = w.size();
  static constexpr std::pair<std::string_view, Op> kWords[] = {
      {"mod", Op::kMod}, {"eq", Op::kEq}, {"ne", Op::kNe}, {"gt", Op::kGt}, {"ge", Op::kGe},
      {"lt", Op::kLt},   {"le", Op::kLe}, {"and", Op::kAnd}, {"or", Op::kOr}, {"xor", Op::kXor},
  };
  for (const auto& [name, op] : kWords) {
    if (equals_word(w, name)) return op;
  }
  return Op::kNone;
}

bool LineReader::apply(Op op, std::size_t pos, double& left, double right) {
  switch (op) {
    case Op::kPower:
      if (left < 0.0 && right != std::floor(right)) {
        return math_fail(pos, "negative number " + fmt(left) + " raised to the non-integer power " +
                                  fmt(right), left);
      }
      if (left == 0.0 && right < 0.0) return math_fail(pos, "zero raised to a negative power", left);
      left = std::pow(left, right);
      break;
    case Op::kTimes: left *= right; break;
    case Op::kDivide:
      if (right == 0.0) return math_fail(pos, "division by zero", left);
      left /= right;
      break;
    case Op::kMod:
      if (right == 0.0) return math_fail(pos, "MOD by zero", left);
      left = std::fmod(left, right);
      if (left < 0.0) left += std::abs(right);
      break;
    case Op::kPlus: left += right; break;
    case Op::kMinus: left -= right; break;
    case Op::kEq: left = std::abs(left - right) < kEqualTolerance ? 1.0 : 0.0; break;
    case Op::kNe: left = std::abs(left - right) >= kEqualTolerance ? 1.0 : 0.0; break;
    case Op::kGt: left = left > right ? 1.0 : 0.0; break;
    case Op::kGe: left = left >= right ? 1.0 : 0.0; break;
    case Op::kLt: left = left < right ? 1.0 : 0.0; break;
    case Op::kLe: left = left <= right ? 1.0 : 0.0; break;
    case Op::kAnd: left = (left != 0.0 && right != 0.0) ? 1.0 : 0.0; break;
    case Op::kOr: left = (left != 0.0 || right != 0.0) ? 1.0 : 0.0; break;
    case Op::kXor: left = ((left != 0.0) != (right != 0.0)) ? 1.0 : 0.0; break;
    case Op::kNone: break;
  }
  if (!std::isfinite(left)) return math_fail(pos, "result out of range", left);
  return true;
}

// Precedence climbing; operators of one precedence associate to the left.
bool LineReader::binary(int min_precedence, double& out) {
  if (!value(out)) return false;
  for (;;) {
    std::size_t length = 0;
    const Op op = peek_operator(length);
    if (op == Op::kNone) {
      skip_spaces();
      if (i_ < n_ && line_[i_] != ']') {
        return fail(i_, std::string("expected an operator or ']' (found '") + line_[i_] + "')");
      }
      return true;
    }
    const int p = precedence(op);
    if (p < min_precedence) return true;
    const std::size_t pos = i_;
    i_ += length;
    double right = 0.0;
    if (!binary(p + 1, right)) return false;
    if (!apply(op, pos, out, right)) return false;
  }
}

bool LineReader::function(double& out) {
  const std::size_t begin = i_;
  std::size_t j = i_;
  while (j < n_ && is_letter(line_[j])) ++j;
  const std::string_view w = line_.substr(i_, j - i_);
  i_ = j;
  enum F { kAbs, kAcos, kAsin, kAtan, kCos, kExp, kFix, kFup, kLn, kRound, kSin, kSqrt, kTan, kExists };
  static constexpr std::pair<std::string_view, F> kNames[] = {
      {"abs", kAbs},     {"acos", kAcos}, {"asin", kAsin}, {"atan", kAtan},  {"cos", kCos},
      {"exp", kExp},     {"fix", kFix},   {"fup", kFup},   {"ln", kLn},      {"round", kRound},
      {"sin", kSin},     {"sqrt", kSqrt}, {"tan", kTan},   {"exists", kExists},
  };
  int which = -1;
  for (const auto& [name, f] : kNames) {
    if (equals_word(w, name)) which = f;
  }
  if (which < 0) return fail(begin, "unknown function '" + std::string(w) + "'");
  if (which == kExists) {
    skip_spaces();
    if (peek() != '[') return fail(i_, "EXISTS needs '[#<name>]'");
    ++i_;
    skip_spaces();
    if (peek() != '#') return fail(i_, "EXISTS needs '[#<name>]'");
    ++i_;
    skip_spaces();
    std::string name;
    if (peek() != '<') return fail(i_, "EXISTS needs a named parameter '#<name>'");
    if (!parameter_name(name)) return false;
    skip_spaces();
    if (peek() != ']') return fail(i_, "EXISTS: expected ']'");
    ++i_;
    double v = 0.0;
    out = parameters_ != nullptr && parameters_->named(name, v) ? 1.0 : 0.0;
    return true;
  }
  double a = 0.0;
  if (!bracket(a)) return false;
  switch (which) {
    case kAbs: out = std::abs(a); break;
    case kAcos:
      if (a < -1.0 || a > 1.0) return math_fail(begin, "ACOS of " + fmt(a) + " outside [-1, 1]", out);
      out = std::acos(a) / kDeg;
      break;
    case kAsin:
      if (a < -1.0 || a > 1.0) return math_fail(begin, "ASIN of " + fmt(a) + " outside [-1, 1]", out);
      out = std::asin(a) / kDeg;
      break;
    case kAtan: {
      skip_spaces();
      if (peek() != '/') return fail(i_, "ATAN needs two arguments: ATAN[y]/[x]");
      ++i_;
      double b = 0.0;
      if (!bracket(b)) return false;
      out = std::atan2(a, b) / kDeg;
      break;
    }
    case kCos: out = std::cos(a * kDeg); break;
    case kExp: out = std::exp(a); break;
    case kFix: out = std::floor(a); break;
    case kFup: out = std::ceil(a); break;
    case kLn:
      if (!(a > 0.0)) return math_fail(begin, "LN of " + fmt(a) + " (needs > 0)", out);
      out = std::log(a);
      break;
    case kRound: out = std::round(a); break;
    case kSin: out = std::sin(a * kDeg); break;
    case kSqrt:
      if (a < 0.0) return math_fail(begin, "SQRT of the negative number " + fmt(a), out);
      out = std::sqrt(a);
      break;
    case kTan: out = std::tan(a * kDeg); break;
    default: break;
  }
  if (!std::isfinite(out)) return math_fail(begin, "result out of range", out);
  return true;
}

// At '<': reads "<name>" (lower case, spaces removed).
bool LineReader::parameter_name(std::string& name) {
  const std::size_t open = i_;
  ++i_;
  name.clear();
  while (i_ < n_ && line_[i_] != '>') {
    const char c = line_[i_];
    if (is_space(c)) {
      ++i_;
      continue;
    }
    if (!(is_letter(c) || is_digit(c) || c == '_' || c == '.')) {
      return fail(i_, std::string("character '") + c + "' in a parameter name");
    }
    name += lower(c);
    ++i_;
  }
  if (i_ >= n_) return fail(open, "unclosed parameter name: '<' without '>'");
  ++i_;
  if (name.empty()) return fail(open, "empty parameter name '<>'");
  return true;
}

// After '#' of a numbered parameter: its index (a number, an expression or another parameter).
bool LineReader::parameter_index(int& index) {
  const std::size_t pos = i_;
  double v = 0.0;
  if (!value(v)) return false;
  if (parameters_ == nullptr) {
    index = 1;
    return true;
  }
  const double r = std::round(v);
  if (std::abs(v - r) > 1e-4) return fail(pos, "parameter number " + fmt(v) + " is not an integer");
  if (!(r >= 1.0 && r < kGcodeParameterCount)) {
    return fail(pos, "parameter number " + fmt(r) + " outside [1, " +
                         std::to_string(kGcodeParameterCount - 1) + "]");
  }
  index = static_cast<int>(r);
  return true;
}

// At '#': the value of a parameter.
bool LineReader::parameter(double& out) {
  const std::size_t hash = i_;
  ++i_;
  if (++depth_ > kMaxDepth) return fail(hash, "parameter references nested deeper than 64 levels");
  skip_spaces();
  if (peek() == '<') {
    std::string name;
    if (!parameter_name(name)) return false;
    out = 0.0;
    if (parameters_ != nullptr && !parameters_->named(name, out)) {
      return fail(hash, "#<" + name + "> is not defined");
    }
  } else {
    int index = 0;
    if (!parameter_index(index)) return false;
    out = parameters_ != nullptr ? parameters_->numbered(index) : 0.0;
  }
  --depth_;
  return true;
}

bool LineReader::value(double& out) {
  skip_spaces();
  if (i_ >= n_) return fail(i_ > 0 ? i_ - 1 : 0, "expected a value (end of line)");
  const char c = line_[i_];
  if (c == '[') return bracket(out);
  if (c == '#') return parameter(out);
  if (c == '+' || c == '-') {
    std::size_t j = i_ + 1;
    while (j < n_ && is_space(line_[j])) ++j;
    if (j < n_ && (line_[j] == '[' || line_[j] == '#' || is_letter(line_[j]))) {
      i_ = j;
      if (++depth_ > kMaxDepth) return fail(j, "expression nested deeper than 64 levels");
      if (!value(out)) return false;
      --depth_;
      if (c == '-') out = -out;
      return true;
    }
    return number(out, nullptr);
  }
  if (is_letter(c)) return function(out);
  return number(out, nullptr);
}

bool LineReader::assignment(GcodeLine& out) {
  GcodeAssignment a;
  a.column = static_cast<int>(i_) + 1;
  const std::size_t hash = i_;
  ++i_;
  skip_spaces();
  if (peek() == '<') {
    if (!parameter_name(a.name)) return false;
  } else {
    if (!parameter_index(a.index)) return false;
  }
  skip_spaces();
  if (peek() != '=') {
    return fail(hash, "a parameter outside a value must be assigned: expected '=' after it");
  }
  ++i_;
  if (!value(a.value)) return false;
  out.assignments.push_back(std::move(a));
  return true;
}

// At 'O': label, keyword and values of an O-word line. `first`: nothing but an N word before it.
bool LineReader::oword(GcodeLine& out, bool first) {
  GcodeOword& o = out.oword;
  const std::size_t begin = i_;
  o.column = static_cast<int>(i_) + 1;
  if (!first) return fail(begin, "the O-word must be the first word of the line");
  ++i_;
  skip_spaces();
  o.label = "o";
  if (peek() == '<') {
    std::string name;
    if (!parameter_name(name)) return false;
    o.label += "<" + name + ">";
  } else {
    std::size_t j = i_;
    while (j < n_ && is_digit(line_[j])) ++j;
    if (j == i_) return fail(begin, "O-word without a number or <name>");
    std::size_t k = i_;
    while (k + 1 < j && line_[k] == '0') ++k;  // o0100 is o100
    if (j - k > 9) return fail(begin, "O-word number too long");
    o.label += std::string(line_.substr(k, j - k));
    i_ = j;
  }
  skip_spaces();
  std::size_t j = i_;
  while (j < n_ && is_letter(line_[j])) ++j;
  const std::string_view w = line_.substr(i_, j - i_);
  static constexpr std::pair<std::string_view, OwordKind> kKeywords[] = {
      {"sub", OwordKind::kSub},           {"endsub", OwordKind::kEndsub},
      {"call", OwordKind::kCall},         {"return", OwordKind::kReturn},
      {"if", OwordKind::kIf},             {"elseif", OwordKind::kElseif},
      {"else", OwordKind::kElse},         {"endif", OwordKind::kEndif},
      {"while", OwordKind::kWhile},       {"endwhile", OwordKind::kEndwhile},
      {"do", OwordKind::kDo},             {"repeat", OwordKind::kRepeat},
      {"endrepeat", OwordKind::kEndrepeat}, {"break", OwordKind::kBreak},
      {"continue", OwordKind::kContinue},
  };
  o.kind = OwordKind::kNone;
  for (const auto& [name, kind] : kKeywords) {
    if (equals_word(w, name)) o.kind = kind;
  }
  if (o.kind == OwordKind::kNone) {
    return fail(i_ < n_ ? i_ : begin,
                o.label + ": " + (w.empty() ? std::string("missing keyword")
                                           : "unknown keyword '" + std::string(w) + "'") +
                    " (sub endsub call return if elseif else endif while endwhile do repeat "
                    "endrepeat break continue)");
  }
  i_ = j;
  o.has_value = false;
  const std::string what = o.label + " " + to_string(o.kind);
  auto at_end = [&]() {
    skip_spaces();
    return i_ >= n_ || line_[i_] == '(' || line_[i_] == ';';
  };
  switch (o.kind) {
    case OwordKind::kIf: case OwordKind::kElseif: case OwordKind::kWhile: case OwordKind::kRepeat:
      if (at_end()) return fail(begin, what + ": missing its value [ ... ]");
      if (!value(o.value)) return false;
      o.has_value = true;
      break;
    case OwordKind::kReturn: case OwordKind::kEndsub:
      o.has_value = false;
      if (!at_end()) {
        if (!value(o.value)) return false;
        o.has_value = true;
      }
      break;
    case OwordKind::kCall:
      while (!at_end()) {
        double v = 0.0;
        if (!value(v)) return false;
        if (o.arguments.size() >= 30) return fail(i_ - 1, what + ": more than 30 arguments");
        o.arguments.push_back(v);
      }
      break;
    default: break;
  }
  // Only comments may follow.
  while (i_ < n_) {
    const char c = line_[i_];
    if (is_space(c)) {
      ++i_;
      continue;
    }
    if (c == ';') break;
    if (c == '(') {
      std::size_t k = i_ + 1;
      while (k < n_ && line_[k] != ')') ++k;
      if (k == n_) return fail(i_, "unclosed comment: '(' without ')'");
      i_ = k + 1;
      continue;
    }
    return fail(i_, what + ": unexpected '" + std::string(1, c) +
                        "' (an O-word line holds nothing else but comments)");
  }
  return true;
}

TokenizeStatus LineReader::read(std::vector<GcodeWord>& words, GcodeLine* out) {
  words.clear();
  // Binary data anywhere on the line (even in a comment) is rejected first.
  for (std::size_t k = 0; k < n_; ++k) {
    const auto c = static_cast<unsigned char>(line_[k]);
    if (is_binary(c)) {
      error_ = {static_cast<int>(k) + 1, "invalid byte " + hex_byte(c) + " (not a G-code text file?)"};
      return TokenizeStatus::kError;
    }
  }
  skip_spaces();
  if (i_ < n_ && line_[i_] == '%') {
    std::size_t j = i_ + 1;
    while (j < n_ && is_space(line_[j])) ++j;
    if (j == n_) return TokenizeStatus::kOk;  // program delimiter line
    error_ = {static_cast<int>(i_) + 1, "'%' must be alone on its line"};
    return TokenizeStatus::kError;
  }
  bool only_n = true;  // nothing but an N word so far
  while (i_ < n_) {
    const char c = line_[i_];
    const int column = static_cast<int>(i_) + 1;
    if (is_space(c)) {
      ++i_;
      continue;
    }
    if (c == ';') break;
    if (c == '(') {
      std::size_t j = i_ + 1;
      while (j < n_ && line_[j] != ')') {
        if (line_[j] == '(') {
          error_ = {static_cast<int>(j) + 1, "nested comment '(' inside a comment"};
          return TokenizeStatus::kError;
        }
        ++j;
      }
      if (j == n_) {
        error_ = {column, "unclosed comment: '(' without ')'"};
        return TokenizeStatus::kError;
      }
      i_ = j + 1;
      continue;
    }
    if (c == ')') {
      error_ = {column, "')' without '('"};
      return TokenizeStatus::kError;
    }
    if (c == '/') {
      error_ = {column, "block delete '/' is not supported"};
      return TokenizeStatus::kError;
    }
    if (expressions_ && c == '#') {
      if (!assignment(*out)) return TokenizeStatus::kError;
      only_n = false;
      continue;
    }
    if (!is_letter(c)) {
      error_ = {column, std::string("unexpected character '") + c + "'"};
      return TokenizeStatus::kError;
    }
    const char letter = upper(c);
    if (expressions_ && letter == 'O') {
      if (!oword(*out, only_n && out->assignments.empty())) return TokenizeStatus::kError;
      return TokenizeStatus::kOk;
    }
    std::size_t j = i_ + 1;
    while (j < n_ && is_space(line_[j])) ++j;
    // An expression value: '[', '#', a function, or a sign before one of them.
    bool expression_value = false;
    if (expressions_ && j < n_) {
      std::size_t k = j;
      if (line_[k] == '+' || line_[k] == '-') {
        ++k;
        while (k < n_ && is_space(line_[k])) ++k;
      }
      if (k < n_ && (line_[k] == '[' || line_[k] == '#')) expression_value = true;
      if (k < n_ && is_letter(line_[k])) {
        std::size_t e = k;
        while (e < n_ && is_letter(line_[e])) ++e;
        std::size_t b = e;
        while (b < n_ && is_space(line_[b])) ++b;
        expression_value = b < n_ && line_[b] == '[';
      }
    }
    double value = 0.0;
    if (expression_value) {
      i_ = j;
      if (!this->value(value)) return TokenizeStatus::kError;
    } else {
      const std::size_t number_begin = j;
      std::size_t k = j;
      if (k < n_ && (line_[k] == '+' || line_[k] == '-')) {
        ++k;
        while (k < n_ && is_space(line_[k])) ++k;
      }
      if (!(k < n_ && (is_digit(line_[k]) || (line_[k] == '.' && k + 1 < n_ && is_digit(line_[k + 1]))))) {
        error_ = {column, std::string("word '") + letter + "' has no number" +
                              (number_begin < n_ ? std::string(" (found '") + line_[number_begin] + "')"
                                                 : std::string())};
        return TokenizeStatus::kError;
      }
      i_ = j;
      if (!number(value, nullptr)) {
        error_ = {column, std::string("word '") + letter + "': number out of range"};
        return TokenizeStatus::kError;
      }
    }
    GcodeWord w;
    w.letter = letter;
    w.value = value;
    w.column = column;
    w.text = line_.substr(static_cast<std::size_t>(column - 1), i_ - static_cast<std::size_t>(column - 1));
    words.push_back(w);
    if (letter != 'N') only_n = false;
  }
  return TokenizeStatus::kOk;
}

}  // namespace

TokenizeStatus tokenize_gcode_line(std::string_view line, std::vector<GcodeWord>& words,
                                   TokenizeError& error) {
  LineReader reader(line, nullptr, false, error);
  return reader.read(words, nullptr);
}

TokenizeStatus read_gcode_line(std::string_view line, const GcodeParameterReader* parameters,
                               GcodeLine& out, TokenizeError& error) {
  out.clear();
  LineReader reader(line, parameters, true, error);
  return reader.read(out.words, &out);
}

bool starts_with_oword(std::string_view line) {
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n && is_space(line[i])) ++i;
  if (i < n && (line[i] == 'N' || line[i] == 'n')) {
    ++i;
    while (i < n && (is_space(line[i]) || is_digit(line[i]) || line[i] == '.')) ++i;
  }
  return i < n && (line[i] == 'O' || line[i] == 'o');
}

}  // namespace cdpr
