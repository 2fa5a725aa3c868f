#include "field_checker.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "cdpr/runtime/config/cell_file_error.hpp"

namespace cdpr::runtime::detail {

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof buffer, "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::string format_derived(double value) {
  if (!std::isfinite(value)) return format_number(value);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

namespace {

// "(a, b, c)". Built by appending: GCC 12 warns falsely (-Wrestrict) on "(" + std::string.
std::string parenthesised(const std::string& a, const std::string& b, const std::string& c) {
  std::string text;
  text.reserve(a.size() + b.size() + c.size() + 6);
  text.append("(").append(a).append(", ").append(b).append(", ").append(c).append(")");
  return text;
}

}  // namespace

std::string format_derived_vector(const Vec3& value) {
  return parenthesised(format_derived(value.x()), format_derived(value.y()),
                       format_derived(value.z()));
}

std::string format_vector(const Vec3& value) {
  return parenthesised(format_number(value.x()), format_number(value.y()),
                       format_number(value.z()));
}

bool Range::contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (low && (low_open ? !(value > *low) : !(value >= *low))) return false;
  if (high && (high_open ? !(value < *high) : !(value <= *high))) return false;
  return true;
}

std::string Range::describe() const {
  if (low && high) {
    return std::string("in ") + (low_open ? "(" : "[") + format_number(*low) + ", " +
           format_number(*high) + (high_open ? ")" : "]");
  }
  if (low) return (low_open ? "> " : ">= ") + format_number(*low);
  if (high) return (high_open ? "< " : "<= ") + format_number(*high);
  return "a finite number";
}

FieldChecker::Scope FieldChecker::enter(std::string_view field) {
  const std::size_t previous = path_.size();
  if (!path_.empty()) path_ += '.';
  path_ += field;
  return Scope(*this, previous);
}

FieldChecker::Scope FieldChecker::enter(std::string_view field, int index) {
  const std::size_t previous = path_.size();
  if (!path_.empty()) path_ += '.';
  path_ += field;
  path_ += '[' + std::to_string(index) + ']';
  return Scope(*this, previous);
}

std::string FieldChecker::path(std::string_view leaf) const {
  std::string result = path_;
  if (!leaf.empty()) {
    if (!result.empty()) result += '.';
    result += leaf;
  }
  return result;
}

void FieldChecker::fail(std::string_view leaf, std::string_view suffix) {
  problems_.push_back(origin_ + ": " + path(leaf) + std::string(suffix));
}

void FieldChecker::expected(std::string_view leaf, std::string_view value,
                            std::string_view expectation) {
  fail(leaf, " = " + std::string(value) + ", expected " + std::string(expectation));
}

void FieldChecker::missing(std::string_view leaf, std::string_view detail) {
  std::string suffix = ": missing (required)";
  if (!detail.empty()) suffix += ", " + std::string(detail);
  fail(leaf, suffix);
}

void FieldChecker::fail_file(std::string_view text) {
  problems_.push_back(origin_ + ": " + std::string(text));
}

bool FieldChecker::require(std::string_view leaf, bool present) {
  if (!present) missing(leaf);
  return present;
}

double FieldChecker::number(std::string_view leaf, bool present, double value, const Range& range) {
  if (!present) {
    missing(leaf);
    return 0.0;
  }
  if (!range.contains(value)) {
    expected(leaf, format_number(value), range.describe());
    return 0.0;
  }
  return value;
}

std::optional<double> FieldChecker::optional_number(std::string_view leaf, bool present,
                                                    double value, const Range& range) {
  if (!present) return std::nullopt;
  if (!range.contains(value)) {
    expected(leaf, format_number(value), range.describe());
    return 0.0;
  }
  return value;
}

std::int64_t FieldChecker::integer(std::string_view leaf, bool present, std::int64_t value,
                                   std::int64_t low, std::int64_t high) {
  if (!present) {
    missing(leaf);
    return low;
  }
  if (value < low || value > high) {
    expected(leaf, std::to_string(value),
             "in [" + std::to_string(low) + ", " + std::to_string(high) + "]");
    return low;
  }
  return value;
}

bool FieldChecker::flag(std::string_view leaf, bool present, bool value) {
  if (!present) {
    missing(leaf, "expected true or false");
    return false;
  }
  return value;
}

std::string FieldChecker::text(std::string_view leaf, bool present, const std::string& value,
                               bool allow_empty) {
  if (!present) {
    missing(leaf);
    return {};
  }
  if (!allow_empty && value.empty()) {
    expected(leaf, "\"\"", "a non-empty string");
  }
  return value;
}

std::string FieldChecker::identifier(std::string_view leaf, bool present, const std::string& value,
                                     std::string_view extra) {
  if (!present) {
    missing(leaf);
    return {};
  }
  bool valid = !value.empty();
  for (const char c : value) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!plain && extra.find(c) == std::string_view::npos) valid = false;
  }
  if (!valid) {
    expected(leaf, "\"" + value + "\"",
             "a non-empty name of lower-case letters, digits and \"" + std::string(extra) + "\"");
  }
  return value;
}

Vec3 FieldChecker::vector(std::string_view leaf, bool present, const config::Vector3& value,
                          const Range& component_range) {
  if (!present) {
    missing(leaf, "expected { x: .. y: .. z: .. }");
    return Vec3::Zero();
  }
  const auto scope = enter(leaf);
  return {number("x", value.has_x(), value.x(), component_range),
          number("y", value.has_y(), value.y(), component_range),
          number("z", value.has_z(), value.z(), component_range)};
}

Vec3 FieldChecker::direction(std::string_view leaf, bool present, const config::Vector3& value) {
  const std::size_t before = problems_.size();
  const Vec3 v = vector(leaf, present, value);
  if (problems_.size() != before) return Vec3::UnitZ();
  if (v.norm() < 1e-9) {
    fail(leaf, " = " + format_vector(v) + " is a zero vector, expected a direction");
    return Vec3::UnitZ();
  }
  return v.normalized();
}

std::optional<Vec3> FieldChecker::optional_direction(std::string_view leaf, bool present,
                                                     const config::Vector3& value) {
  if (!present) return std::nullopt;
  return direction(leaf, present, value);
}

Vec6 FieldChecker::wrench(std::string_view leaf, bool present, const config::Wrench& value) {
  Vec6 w = Vec6::Zero();
  if (!present) {
    missing(leaf, "expected { fx_n: .. fy_n: .. fz_n: .. mx_nm: .. my_nm: .. mz_nm: .. }");
    return w;
  }
  const auto scope = enter(leaf);
  w << number("fx_n", value.has_fx_n(), value.fx_n(), Range::any()),
      number("fy_n", value.has_fy_n(), value.fy_n(), Range::any()),
      number("fz_n", value.has_fz_n(), value.fz_n(), Range::any()),
      number("mx_nm", value.has_mx_nm(), value.mx_nm(), Range::any()),
      number("my_nm", value.has_my_nm(), value.my_nm(), Range::any()),
      number("mz_nm", value.has_mz_nm(), value.mz_nm(), Range::any());
  return w;
}

CableVector FieldChecker::cable_vector(std::string_view leaf,
                                       const google::protobuf::RepeatedField<double>& values,
                                       const Range& range, bool allow_empty) {
  CableVector result = CableVector::Zero();
  if (values.empty()) {
    if (!allow_empty) missing(leaf, "expected " + std::to_string(kCableCount) + " values");
    return result;
  }
  if (values.size() != kCableCount) {
    fail(leaf, ": " + std::to_string(values.size()) + " values given, " +
                   std::to_string(kCableCount) + " required (one per cable)");
    return result;
  }
  for (int i = 0; i < kCableCount; ++i) {
    const double v = values.Get(i);
    if (!range.contains(v)) {
      fail(std::string(leaf) + "[" + std::to_string(i) + "]",
           " = " + format_number(v) + ", expected " + range.describe());
    } else {
      result(i) = v;
    }
  }
  return result;
}

void FieldChecker::report_enumeration(std::string_view leaf, int raw,
                                      const google::protobuf::EnumDescriptor* type,
                                      const std::vector<int>& accepted) {
  std::string names;
  for (const int value : accepted) {
    const auto* descriptor = type->FindValueByNumber(value);
    if (!names.empty()) names += ", ";
    names += descriptor != nullptr ? descriptor->name() : std::to_string(value);
  }
  if (raw == 0) {
    missing(leaf, "expected one of " + names);
    return;
  }
  const auto* descriptor = type->FindValueByNumber(raw);
  const std::string value = descriptor != nullptr ? descriptor->name() : std::to_string(raw);
  expected(leaf, value, "one of " + names);
}

void FieldChecker::throw_if_failed() const {
  if (!problems_.empty()) throw CellFileError(problems_);
}

}  // namespace cdpr::runtime::detail
