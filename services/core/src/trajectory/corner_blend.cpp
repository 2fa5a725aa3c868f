#include "cdpr/trajectory/corner_blend.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

BlendRamp blend_ramp(double sigma, double d) {
  BlendRamp r;
  if (sigma <= -d) {
    return r;
  }
  if (sigma >= d) {
    r.rho = sigma;
    r.drho = 1.0;
    return r;
  }
  const double x = sigma / d;
  const double x2 = x * x;
  const double k = 15.0 / 16.0;
  r.rho = d * k * (x2 / 2.0 - x2 * x2 / 6.0 + x2 * x2 * x2 / 30.0 + 8.0 * x / 15.0 + 1.0 / 6.0);
  r.drho = k * (x - 2.0 * x2 * x / 3.0 + x2 * x2 * x / 5.0 + 8.0 / 15.0);
  r.ddrho = k * (1.0 - x2) * (1.0 - x2) / d;
  r.dddrho = -3.75 * x * (1.0 - x2) / (d * d);
  return r;
}

void evaluate_blend(const PathSegment& first, const PathSegment& second, double d, double sigma,
                    PathPoint& out) {
  const BlendRamp r = blend_ramp(sigma, d);
  PathPoint a;
  PathPoint b;
  first.evaluate(first.length + sigma - r.rho, a);
  second.evaluate(r.rho, b);
  const double u = 1.0 - r.drho;  // d(sigma - rho)/dsigma
  out.p = a.p + b.p - second.start;
  out.dp = a.dp * u + b.dp * r.drho;
  out.ddp = a.ddp * (u * u) - a.dp * r.ddrho + b.ddp * (r.drho * r.drho) + b.dp * r.ddrho;
  out.dddp = a.dddp * (u * u * u) - 3.0 * a.ddp * (u * r.ddrho) - a.dp * r.dddrho +
             b.dddp * (r.drho * r.drho * r.drho) + 3.0 * b.ddp * (r.drho * r.ddrho) +
             b.dp * r.dddrho;
  // Orientation R = A R1 with A = exp([omega2 rho]x).
  const Vec3 omega1 = a.omega;
  const Vec3 omega2 = b.omega;
  const Mat3 A = rotation_exp(omega2 * r.rho);
  const Vec3 a_omega1 = A * omega1;
  out.R = A * a.R;
  out.omega = omega2 * r.drho + a_omega1 * u;
  out.domega = omega2 * r.ddrho + omega2.cross(a_omega1) * (r.drho * u) - a_omega1 * r.ddrho;
  out.w = a.w + b.w - second.tool_start;
  out.dw = a.dw * u + b.dw * r.drho;
}

namespace {

// Largest distance between the blended and the unblended path over the blend.
double blend_deviation(const PathSegment& first, const PathSegment& second, double d) {
  double worst = 0.0;
  PathPoint blended;
  PathPoint plain;
  constexpr int kSamples = 16;
  for (int k = 0; k <= kSamples; ++k) {
    const double sigma = -d + 2.0 * d * k / kSamples;
    evaluate_blend(first, second, d, sigma, blended);
    if (sigma < 0.0) {
      first.evaluate(first.length + sigma, plain);
    } else {
      second.evaluate(sigma, plain);
    }
    worst = std::max(worst, (blended.p - plain.p).norm());
  }
  return worst;
}

}  // namespace

double blend_half_length(const PathSegment& first, const PathSegment& second, double tolerance) {
  if (!(tolerance > 0.0) || first.length <= 0.0 || second.length <= 0.0) {
    return 0.0;
  }
  PathPoint end1;
  PathPoint start2;
  first.evaluate(first.length, end1);
  second.evaluate(0.0, start2);
  double d = 0.5 * std::min(first.length, second.length);
  const double jump = (start2.dp - end1.dp).norm();
  if (jump > 0.0) {
    d = std::min(d, 32.0 * tolerance / (5.0 * jump));
  }
  for (int it = 0; it < 40 && d > 1e-9; ++it) {
    if (blend_deviation(first, second, d) <= tolerance * (1.0 + 1e-9)) {
      return d;
    }
    d *= 0.5;
  }
  return 0.0;
}

}  // namespace cdpr
