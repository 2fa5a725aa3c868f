#pragma once
// Internal to the cell loader: reads fields of a parsed configuration message, checks them and
// collects every problem with its field path, so that one run reports all mistakes of a file.

#include <google/protobuf/descriptor.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cdpr/model/types.hpp"
#include "cdpr/proto/cell.pb.h"

namespace cdpr::runtime::detail {

// Shortest text that reads back as the same double ("-1e+09", "0.075", "17.188733853924695").
[[nodiscard]] std::string format_number(double value);
// A computed quantity, 6 significant digits ("4.0005", "3.7832").
[[nodiscard]] std::string format_derived(double value);
// "(x, y, z)".
[[nodiscard]] std::string format_vector(const Vec3& value);
[[nodiscard]] std::string format_derived_vector(const Vec3& value);

// An interval of allowed numbers; open or closed at each end, unbounded when absent.
struct Range {
  std::optional<double> low;
  std::optional<double> high;
  bool low_open = false;
  bool high_open = false;

  [[nodiscard]] static Range any() { return {}; }
  [[nodiscard]] static Range positive() { return {0.0, std::nullopt, true, false}; }
  [[nodiscard]] static Range non_negative() { return {0.0, std::nullopt, false, false}; }
  [[nodiscard]] static Range open_closed(double low, double high) {
    return {low, high, true, false};
  }
  [[nodiscard]] static Range closed_open(double low, double high) {
    return {low, high, false, true};
  }
  [[nodiscard]] static Range open_open(double low, double high) { return {low, high, true, true}; }
  [[nodiscard]] static Range closed(double low, double high) { return {low, high, false, false}; }

  [[nodiscard]] bool contains(double value) const;
  // "> 0", ">= 0", "in (0, 2000]".
  [[nodiscard]] std::string describe() const;
};

class FieldChecker {
 public:
  explicit FieldChecker(std::string origin) : origin_(std::move(origin)) {}

  // Field path scope: while alive, paths are prefixed with the entered message field.
  class Scope {
   public:
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;
    ~Scope() { checker_.path_.resize(previous_size_); }

   private:
    friend class FieldChecker;
    Scope(FieldChecker& checker, std::size_t previous_size)
        : checker_(checker), previous_size_(previous_size) {}
    FieldChecker& checker_;
    std::size_t previous_size_;
  };

  [[nodiscard]] Scope enter(std::string_view field);
  [[nodiscard]] Scope enter(std::string_view field, int index);

  // Full path of a field of the current scope ("control.pd.kp_nm_per_deg").
  [[nodiscard]] std::string path(std::string_view leaf = {}) const;

  // Records "origin: path<suffix>"; suffix starts with ": " or " = ".
  void fail(std::string_view leaf, std::string_view suffix);
  // Records "origin: path = value, expected ...".
  void expected(std::string_view leaf, std::string_view value, std::string_view expectation);
  // Records "origin: path: missing (required)" [+ detail].
  void missing(std::string_view leaf, std::string_view detail = {});
  // Records a problem that names no field: "origin: text".
  void fail_file(std::string_view text);

  // A sub-message: true when present, else reports it missing.
  bool require(std::string_view leaf, bool present);

  // A required number in `range` (finite). Returns 0 when missing or invalid.
  double number(std::string_view leaf, bool present, double value, const Range& range);
  // An optional number: nullopt when absent; reported when present and invalid.
  std::optional<double> optional_number(std::string_view leaf, bool present, double value,
                                        const Range& range);
  // A required integer in [low, high].
  std::int64_t integer(std::string_view leaf, bool present, std::int64_t value, std::int64_t low,
                       std::int64_t high);
  bool flag(std::string_view leaf, bool present, bool value);
  // A required string (empty rejected unless allow_empty).
  std::string text(std::string_view leaf, bool present, const std::string& value,
                   bool allow_empty = false);
  // A required identifier: non-empty, only [a-z0-9] and the characters of `extra`.
  std::string identifier(std::string_view leaf, bool present, const std::string& value,
                         std::string_view extra);

  // A required vector (every component required, finite and in `component_range`).
  Vec3 vector(std::string_view leaf, bool present, const config::Vector3& value,
              const Range& component_range = Range::any());
  // A required direction: a vector, not zero, returned normalised.
  Vec3 direction(std::string_view leaf, bool present, const config::Vector3& value);
  // An optional direction: nullopt when absent.
  std::optional<Vec3> optional_direction(std::string_view leaf, bool present,
                                         const config::Vector3& value);
  // A required wrench [fx fy fz mx my mz].
  Vec6 wrench(std::string_view leaf, bool present, const config::Wrench& value);
  // A repeated number field that must hold exactly kCableCount entries in `range`.
  CableVector cable_vector(std::string_view leaf,
                           const google::protobuf::RepeatedField<double>& values,
                           const Range& range, bool allow_empty = false);

  // A required enumeration: raw 0 (unset) is missing, unknown numbers are rejected. `mapping`
  // pairs the accepted proto values with the model's values.
  template <typename Model>
  Model enumeration(std::string_view leaf, int raw, const google::protobuf::EnumDescriptor* type,
                    std::initializer_list<std::pair<int, Model>> mapping, Model fallback) {
    std::vector<int> accepted;
    for (const auto& [proto_value, model_value] : mapping) {
      if (raw == proto_value) return model_value;
      accepted.push_back(proto_value);
    }
    report_enumeration(leaf, raw, type, accepted);
    return fallback;
  }

  [[nodiscard]] bool ok() const { return problems_.empty(); }
  [[nodiscard]] const std::vector<std::string>& problems() const { return problems_; }
  [[nodiscard]] const std::string& origin() const { return origin_; }
  // Throws CellFileError with every problem so far, if any.
  void throw_if_failed() const;

 private:
  void report_enumeration(std::string_view leaf, int raw,
                          const google::protobuf::EnumDescriptor* type,
                          const std::vector<int>& accepted);

  std::string origin_;
  std::string path_;
  std::vector<std::string> problems_;
};

}  // namespace cdpr::runtime::detail
