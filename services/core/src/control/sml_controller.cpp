#include "cdpr/control/sml_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace cdpr {

namespace {
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

void require(bool ok, const char* name, double value, const char* range) {
  if (!ok) {
    throw std::invalid_argument(std::string("sml controller: ") + name + " = " +
                                std::to_string(value) + ", expected " + range);
  }
}
}  // namespace

SmlController::SmlController(const SmlGains& g, double period, const CableVector& torque_limit)
    : gains_(g), period_(period), limit_(torque_limit) {
  require(std::isfinite(g.lambda) && g.lambda >= 0.0, "lambda", g.lambda, ">= 0 [1/s]");
  require(std::isfinite(g.beta) && g.beta >= 0.0, "beta", g.beta, ">= 0");
  require(std::isfinite(g.eps_sigma) && g.eps_sigma >= 0.0, "eps_sigma", g.eps_sigma, ">= 0 [deg/s]");
  require(std::isfinite(g.eps_sigma_dot) && g.eps_sigma_dot >= 0.0, "eps_sigma_dot",
          g.eps_sigma_dot, ">= 0 [deg/s^2]");
  require(std::isfinite(g.k1) && g.k1 >= 0.0, "k1", g.k1, ">= 0");
  require(std::isfinite(g.k2) && g.k2 >= 0.0, "k2", g.k2, ">= 0");
  require(std::isfinite(g.sigma_dot_filter_hz) && g.sigma_dot_filter_hz >= 0.0,
          "sigma_dot_filter_hz", g.sigma_dot_filter_hz, ">= 0 [Hz]");
  require(std::isfinite(period) && period > 0.0, "period", period, "> 0 [s]");
  for (int i = 0; i < kCableCount; ++i) {
    require(torque_limit(i) > 0.0, "torque_limit", torque_limit(i), "> 0 [N·m]");
  }
  filter_gain_ = g.sigma_dot_filter_hz > 0.0
                     ? 1.0 - std::exp(-2.0 * std::numbers::pi * g.sigma_dot_filter_hz * period)
                     : 1.0;
}

double SmlController::signed_power(double x, double a) {
  if (x == 0.0) return 0.0;
  const double m = std::pow(std::abs(x), a);
  return x > 0.0 ? m : -m;
}

double SmlController::adaptation(const SmlGains& g, double sigma, double sigma_dot) {
  auto ratio = [](double x, double eps) {
    const double den = std::abs(x) + eps;
    return den > 0.0 ? std::abs(x) / den : 0.0;
  };
  const double a = 1.0 - g.beta * (ratio(sigma, g.eps_sigma) + ratio(sigma_dot, g.eps_sigma_dot));
  return std::clamp(a, 0.0, 1.0);
}

void SmlController::reset(const CableVector& e_q, const CableVector& e_qdot,
                          const CableVector& tau_c0) {
  sigma_previous_ = kDegPerRad * (e_qdot + gains_.lambda * e_q);
  sigma_dot_.setZero();
  tau_ = tau_c0.cwiseMax(-limit_).cwiseMin(limit_);
  started_ = true;
}

SmlStatus SmlController::update(const CableVector& e_q, const CableVector& e_qdot, SmlOutput& out) {
  out.sigma = kDegPerRad * (e_qdot + gains_.lambda * e_q);
  if (!started_) {
    sigma_previous_ = out.sigma;
    started_ = true;
  }
  const CableVector raw = (out.sigma - sigma_previous_) / period_;
  sigma_dot_ += filter_gain_ * (raw - sigma_dot_);
  sigma_previous_ = out.sigma;
  out.sigma_dot = sigma_dot_;
  out.saturated = 0;
  for (int i = 0; i < kCableCount; ++i) {
    const double s = out.sigma(i);
    const double sd = sigma_dot_(i);
    const double a = adaptation(gains_, s, sd);
    out.alpha(i) = a;
    out.tau_c_dot(i) = gains_.k1 * signed_power(s, a / (2.0 - a)) + gains_.k2 * signed_power(sd, a);
    double tau = tau_(i) + period_ * out.tau_c_dot(i);
    if (tau > limit_(i)) {
      tau = limit_(i);
      out.saturated |= (1u << i);
    } else if (tau < -limit_(i)) {
      tau = -limit_(i);
      out.saturated |= (1u << i);
    }
    tau_(i) = tau;
  }
  out.tau_c = tau_;
  return out.saturated != 0 ? SmlStatus::kSaturated : SmlStatus::kOk;
}

}  // namespace cdpr
