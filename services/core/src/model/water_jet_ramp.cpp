#include "cdpr/model/water_jet_ramp.hpp"

#include <algorithm>

namespace cdpr {

const Wrench& WaterJetRamp::update(bool on, double dt) {
  if (!jet_.present) {
    fraction_ = 0.0;
    reaction_.setZero();
    return reaction_;
  }
  const double target = on ? 1.0 : 0.0;
  if (!(jet_.ramp > 0.0)) {
    fraction_ = target;
  } else {
    const double step = std::max(dt, 0.0) / jet_.ramp;
    fraction_ = on ? std::min(target, fraction_ + step) : std::max(target, fraction_ - step);
  }
  reaction_ = fraction_ * jet_.reaction;
  return reaction_;
}

void WaterJetRamp::reset() {
  fraction_ = 0.0;
  reaction_.setZero();
}

}  // namespace cdpr
