#pragma once
// The one exception of the configuration layer: a cell or calibration file that cannot be used.

#include <stdexcept>
#include <string>
#include <vector>

namespace cdpr::runtime {

// Thrown by the cell and calibration loaders. Every problem is one self-contained line naming the
// file, the field path (entries of repeated fields are 0-based: cables[0] is the first entry), the
// value and what was expected, e.g.
//   romp.textproto: cable_type.young_modulus_pa = -1e+09, expected > 0
//   romp.textproto:12:7: Expected "{", found "x".
// what() holds every problem, one per line, in file order.
class CellFileError : public std::runtime_error {
 public:
  explicit CellFileError(std::vector<std::string> problems);
  explicit CellFileError(const std::string& problem);

  // The individual problems (at least one).
  [[nodiscard]] const std::vector<std::string>& problems() const noexcept { return problems_; }

 private:
  std::vector<std::string> problems_;
};

}  // namespace cdpr::runtime
