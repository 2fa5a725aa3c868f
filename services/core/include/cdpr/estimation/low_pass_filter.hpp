#pragma once
// First-order low-pass filter on one value per cable, discretised exactly for a constant input over
// the sample period (exponential smoothing):
//   y_k = y_{k-1} + a (x_k - y_{k-1}),   a = 1 - exp(-2 pi f_c T),
// with cut-off f_c [Hz] and period T [s]. The -3 dB frequency of the filter is f_c, its time
// constant 1 / (2 pi f_c) and its group delay at low frequency about the same. f_c <= 0 disables
// filtering (y = x). Allocation-free; used by the tension and payload estimators and by the
// elongation compensation of the control cycle.

#include "cdpr/model/types.hpp"

namespace cdpr {

class CableLowPassFilter {
 public:
  CableLowPassFilter() = default;
  // cutoff [Hz] (<= 0: pass-through), period [s] > 0.
  CableLowPassFilter(double cutoff, double period);

  // Sets the state to `value` (bumpless start).
  void reset(const CableVector& value);
  // Filters one sample and returns the new output.
  const CableVector& update(const CableVector& sample);

  [[nodiscard]] const CableVector& value() const { return state_; }
  [[nodiscard]] bool initialized() const { return initialized_; }
  [[nodiscard]] double gain() const { return gain_; }  // a, in (0, 1]

 private:
  double gain_ = 1.0;
  CableVector state_ = CableVector::Zero();
  bool initialized_ = false;
};

}  // namespace cdpr
