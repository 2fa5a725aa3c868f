#include "cdpr/control/pd_controller.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdpr {

PdControllerGains PdControllerGains::uniform(const PdGains& g) {
  if (!(g.kp >= 0.0) || !(g.kd >= 0.0) || !std::isfinite(g.kp) || !std::isfinite(g.kd)) {
    throw std::invalid_argument("pd controller: kp = " + std::to_string(g.kp) +
                                " N·m/rad, kd = " + std::to_string(g.kd) +
                                " N·m·s/rad, expected finite and >= 0");
  }
  PdControllerGains out;
  out.kp.setConstant(g.kp);
  out.kd.setConstant(g.kd);
  return out;
}

PdController::PdController(const PdControllerGains& gains) : gains_(gains) {}

}  // namespace cdpr
