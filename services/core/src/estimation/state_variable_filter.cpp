#include "cdpr/estimation/state_variable_filter.hpp"

#include <numbers>
#include <stdexcept>
#include <string>

namespace cdpr {

StateVariableFilter::StateVariableFilter(const StateVariableFilterOptions& options) : options_(options) {
  if (!(options.cutoff > 0.0)) {
    throw std::invalid_argument("state variable filter: cutoff = " + std::to_string(options.cutoff) +
                                " Hz, expected > 0");
  }
  if (!(options.damping > 0.0)) {
    throw std::invalid_argument("state variable filter: damping = " + std::to_string(options.damping) +
                                ", expected > 0");
  }
  if (!(options.period > 0.0)) {
    throw std::invalid_argument("state variable filter: period = " + std::to_string(options.period) +
                                " s, expected > 0");
  }
  omega_ = 2.0 * std::numbers::pi * options.cutoff;
  if (omega_ * options.period > 1.0) {
    throw std::invalid_argument("state variable filter: cutoff = " + std::to_string(options.cutoff) +
                                " Hz at period " + std::to_string(options.period) +
                                " s, expected 2 pi cutoff period <= 1");
  }
}

void StateVariableFilter::update(const Vec3& sample, StateVariableFilterOutput& output) {
  if (!initialized_) {
    position_ = sample;
    velocity_.setZero();
    initialized_ = true;
    output.position = position_;
    output.velocity.setZero();
    output.acceleration.setZero();
    return;
  }
  const double T = options_.period;
  const Vec3 acceleration = omega_ * omega_ * (sample - position_) - 2.0 * options_.damping * omega_ * velocity_;
  velocity_ += T * acceleration;  // semi-implicit Euler: the new velocity moves the position
  position_ += T * velocity_;
  output.position = position_;
  output.velocity = velocity_;
  output.acceleration = acceleration;
}

}  // namespace cdpr
