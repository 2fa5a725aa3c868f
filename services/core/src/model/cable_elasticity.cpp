#include "cdpr/model/cable_elasticity.hpp"

#include <algorithm>

namespace cdpr {

namespace {
const CableParameters& cable(const CellModel& cell, int i) {
  return cell.cables[static_cast<std::size_t>(i)];
}
}  // namespace

CableVector elastic_tensions(const CellModel& cell, const CableVector& lengths,
                             const CableVector& unstrained) {
  CableVector t;
  for (int i = 0; i < kCableCount; ++i) {
    const double g = cable(cell, i).dead_length + lengths(i);
    t(i) = std::max(0.0, cable(cell, i).axial_stiffness() * (g - unstrained(i)) / unstrained(i));
  }
  return t;
}

CableVector unstrained_lengths(const CellModel& cell, const CableVector& lengths,
                               const CableVector& tensions) {
  CableVector s;
  for (int i = 0; i < kCableCount; ++i) {
    const double es = cable(cell, i).axial_stiffness();
    s(i) = es * (cable(cell, i).dead_length + lengths(i)) / (es + tensions(i));
  }
  return s;
}

CableVector cable_stiffnesses(const CellModel& cell, const CableVector& lengths,
                              const CableVector& tensions) {
  CableVector k;
  for (int i = 0; i < kCableCount; ++i) {
    const double es = cable(cell, i).axial_stiffness();
    k(i) = (es + std::max(0.0, tensions(i))) / (cable(cell, i).dead_length + lengths(i));
  }
  return k;
}

CableVector elastic_elongations(const CellModel& cell, const CableVector& lengths,
                                const CableVector& tensions, const CableVector& reference) {
  CableVector dl;
  for (int i = 0; i < kCableCount; ++i) {
    dl(i) = (lengths(i) + cable(cell, i).dead_length) * (tensions(i) - reference(i)) /
            cable(cell, i).axial_stiffness();
  }
  return dl;
}

}  // namespace cdpr
