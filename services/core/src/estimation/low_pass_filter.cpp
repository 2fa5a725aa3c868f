#include "cdpr/estimation/low_pass_filter.hpp"

#include <cmath>
#include <numbers>

namespace cdpr {

CableLowPassFilter::CableLowPassFilter(double cutoff, double period) {
  gain_ = (cutoff > 0.0 && period > 0.0)
              ? 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff * period)
              : 1.0;
}

void CableLowPassFilter::reset(const CableVector& value) {
  state_ = value;
  initialized_ = true;
}

const CableVector& CableLowPassFilter::update(const CableVector& sample) {
  if (!initialized_) {
    reset(sample);  // the first sample initialises the state: no start-up transient from zero
  } else {
    state_ += gain_ * (sample - state_);
  }
  return state_;
}

}  // namespace cdpr
