#include "cdpr/trajectory/path_segment.hpp"

#include <algorithm>
#include <cmath>

namespace cdpr {

AngularScale AngularScale::from_limits(const MotionLimits& limits, double tool_speed_limit) {
  AngularScale scale;
  double k = 0.0;
  if (limits.angular_speed > 0.0) k = std::max(k, limits.linear_speed / limits.angular_speed);
  if (limits.angular_acceleration > 0.0) {
    k = std::max(k, limits.linear_acceleration / limits.angular_acceleration);
  }
  if (limits.angular_jerk > 0.0) k = std::max(k, limits.linear_jerk / limits.angular_jerk);
  scale.rotation = k > 0.0 ? k : 1.0;
  scale.tool_axis = tool_speed_limit > 0.0 ? std::max(1.0, limits.linear_speed / tool_speed_limit)
                                           : 1.0;
  return scale;
}

namespace {

void finish_segment(PathSegment& seg, const Mat3& R0, const Mat3& R1, double w0, double w1,
                    const AngularScale& scale) {
  seg.rotation_start = R0;
  seg.rotation_vector = rotation_log(R1 * R0.transpose());
  seg.tool_start = w0;
  seg.tool_end = w1;
  seg.length = std::max({seg.position_length, scale.rotation * seg.rotation_vector.norm(),
                         scale.tool_axis * std::abs(w1 - w0)});
}

}  // namespace

PathSegment make_line(const Vec3& p0, const Vec3& p1, const Mat3& R0, const Mat3& R1, double w0,
                      double w1, const AngularScale& scale, int line) {
  PathSegment seg;
  seg.kind = SegmentKind::kLine;
  seg.start = p0;
  seg.end = p1;
  seg.position_length = (p1 - p0).norm();
  seg.line = line;
  finish_segment(seg, R0, R1, w0, w1, scale);
  return seg;
}

PathSegment make_arc(const Vec3& p0, const Vec3& p1, const Vec3& center, const Vec3& normal,
                     double sweep, const Mat3& R0, const Mat3& R1, double w0, double w1,
                     const AngularScale& scale, int line) {
  PathSegment seg;
  seg.kind = SegmentKind::kArc;
  seg.start = p0;
  seg.end = p1;
  seg.center = center;
  seg.normal = normal.normalized();
  const Vec3 d0 = p0 - center;
  const Vec3 d1 = p1 - center;
  const Vec3 r0 = d0 - seg.normal * seg.normal.dot(d0);
  const Vec3 r1 = d1 - seg.normal * seg.normal.dot(d1);
  seg.radius_start = r0.norm();
  seg.radius_end = r1.norm();
  seg.e1 = r0 / seg.radius_start;
  seg.e2 = seg.normal.cross(seg.e1);
  seg.center = center + seg.normal * seg.normal.dot(d0);  // centre in the start's plane
  seg.axial = seg.normal.dot(d1) - seg.normal.dot(d0);
  seg.sweep = sweep;
  const double r_mean = 0.5 * (seg.radius_start + seg.radius_end);
  seg.position_length = std::hypot(r_mean * sweep, seg.axial);
  seg.line = line;
  finish_segment(seg, R0, R1, w0, w1, scale);
  return seg;
}

bool circle_through(const Vec3& a, const Vec3& b, const Vec3& c, Vec3& center, Vec3& normal) {
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 n = ab.cross(ac);
  const double n2 = n.squaredNorm();
  if (n2 <= 1e-18 * ab.squaredNorm() * ac.squaredNorm() || n2 == 0.0) {
    return false;
  }
  // Circumcentre: a + (|ac|^2 (n x ab) ... ) standard formula.
  center = a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2.0 * n2);
  normal = n / std::sqrt(n2);
  return true;
}

void PathSegment::evaluate(double s, PathPoint& out) const {
  const double L = length > 0.0 ? length : 1.0;
  const double f = std::clamp(s / L, 0.0, 1.0);
  if (kind == SegmentKind::kLine) {
    out.dp = (end - start) / L;
    out.p = start + (end - start) * f;
    out.ddp.setZero();
    out.dddp.setZero();
  } else {
    const double th = sweep * f;
    const double dth = sweep / L;
    const double r = radius_start + (radius_end - radius_start) * f;
    const double dr = (radius_end - radius_start) / L;
    const double c = std::cos(th);
    const double sn = std::sin(th);
    const Vec3 u = c * e1 + sn * e2;
    const Vec3 v = -sn * e1 + c * e2;
    out.p = center + r * u + normal * (axial * f);
    out.dp = dr * u + r * dth * v + normal * (axial / L);
    out.ddp = 2.0 * dr * dth * v - r * dth * dth * u;
    out.dddp = -3.0 * dr * dth * dth * u - r * dth * dth * dth * v;
  }
  out.omega = rotation_vector / L;
  out.domega.setZero();
  out.R = rotation_exp(rotation_vector * f) * rotation_start;
  out.w = tool_start + (tool_end - tool_start) * f;
  out.dw = (tool_end - tool_start) / L;
}

double PathSegment::max_curvature() const {
  if (kind == SegmentKind::kLine || length <= 0.0) return 0.0;
  const double dth = sweep / length;
  const double dr = (radius_end - radius_start) / length;
  const double r = std::max(radius_start, radius_end);
  return std::hypot(2.0 * dr * dth, r * dth * dth);
}

double PathSegment::max_curvature_rate() const {
  if (kind == SegmentKind::kLine || length <= 0.0) return 0.0;
  const double dth = sweep / length;
  const double dr = (radius_end - radius_start) / length;
  const double r = std::max(radius_start, radius_end);
  return std::hypot(3.0 * dr * dth * dth, r * dth * dth * dth);
}

}  // namespace cdpr
