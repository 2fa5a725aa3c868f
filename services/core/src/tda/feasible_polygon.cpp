#include "cdpr/tda/feasible_polygon.hpp"

#include <algorithm>
#include <cmath>

#include "cdpr/tda/simplex_lp.hpp"

namespace cdpr {

namespace {

constexpr int kWorkCapacity = kMaxPolygonVertices + 8;  // box (4) + one vertex per clip, margin

struct WorkPolygon {
  std::array<Vec2, kWorkCapacity> v;
  std::array<int, kWorkCapacity> edge;
  int count = 0;
};

std::size_t u(int i) { return static_cast<std::size_t>(i); }

// Clips `in` by g^T lambda <= h into `out`; the new edge gets the label `constraint`.
void clip(const WorkPolygon& in, const Vec2& g, double h, int constraint, WorkPolygon& out) {
  out.count = 0;
  const int n = in.count;
  if (n == 0) return;
  for (int k = 0; k < n; ++k) {
    const Vec2& p = in.v[u(k)];
    const Vec2& q = in.v[u((k + 1) % n)];
    const double dp = g.dot(p) - h;
    const double dq = g.dot(q) - h;
    const bool p_in = dp <= 0.0;
    const bool q_in = dq <= 0.0;
    if (p_in) {
      if (out.count < kWorkCapacity) {
        out.v[u(out.count)] = p;
        out.edge[u(out.count)] = in.edge[u(k)];
        ++out.count;
      }
      if (!q_in && out.count < kWorkCapacity) {
        const double s = dp / (dp - dq);  // in [0, 1)
        out.v[u(out.count)] = p + s * (q - p);
        out.edge[u(out.count)] = constraint;
        ++out.count;
      }
    } else if (q_in && out.count < kWorkCapacity) {
      const double s = dp / (dp - dq);  // in (0, 1]
      out.v[u(out.count)] = p + s * (q - p);
      out.edge[u(out.count)] = in.edge[u(k)];
      ++out.count;
    }
  }
  // An exit vertex placed on the clip line followed by nothing means the polygon touched the line
  // in a single point; that is still a (degenerate) feasible set.
}

// Removes consecutive vertices closer than `eps` (keeps the label of the later edge).
void remove_duplicates(WorkPolygon& p, double eps) {
  if (p.count <= 1) return;
  int w = 0;
  for (int k = 0; k < p.count; ++k) {
    if (w > 0 && (p.v[u(k)] - p.v[u(w - 1)]).lpNorm<Eigen::Infinity>() <= eps) {
      p.edge[u(w - 1)] = p.edge[u(k)];
      continue;
    }
    p.v[u(w)] = p.v[u(k)];
    p.edge[u(w)] = p.edge[u(k)];
    ++w;
  }
  while (w > 1 && (p.v[u(w - 1)] - p.v[0]).lpNorm<Eigen::Infinity>() <= eps) {
    --w;  // the last vertex coincides with the first: keep the first
  }
  p.count = w;
}

}  // namespace

bool FeasiblePolygon::contains(const Vec2& lambda, double tolerance) const {
  if (count == 0) return false;
  if (count == 1) return (lambda - vertices[0]).norm() <= tolerance;
  if (count == 2) {
    const Vec2 a = vertices[0];
    const Vec2 d = vertices[1] - a;
    const double s = std::clamp((lambda - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (a + s * d - lambda).norm() <= tolerance;
  }
  for (int k = 0; k < count; ++k) {
    const Vec2 a = vertices[u(k)];
    const Vec2 b = vertices[u((k + 1) % count)];
    const Vec2 e = b - a;
    const double len = e.norm();
    if (len == 0.0) continue;
    const double cross = (e.x() * (lambda.y() - a.y()) - e.y() * (lambda.x() - a.x())) / len;
    if (cross < -tolerance) return false;  // right of a counter-clockwise edge
  }
  return true;
}

std::array<int, 2> FeasiblePolygon::vertex_constraints(int k) const {
  if (count == 0) return {kBoxEdge, kBoxEdge};
  const int prev = (k + count - 1) % count;
  return {edge_constraint[u(prev)], edge_constraint[u(k)]};
}

void compute_area_centroid(FeasiblePolygon& p) {
  p.area = 0.0;
  p.centroid.setZero();
  if (p.count == 0) return;
  Vec2 mean = Vec2::Zero();
  Vec2 lo = p.vertices[0];
  Vec2 hi = p.vertices[0];
  for (int k = 0; k < p.count; ++k) {
    mean += p.vertices[u(k)];
    lo = lo.cwiseMin(p.vertices[u(k)]);
    hi = hi.cwiseMax(p.vertices[u(k)]);
  }
  mean /= static_cast<double>(p.count);
  const double size2 = (hi - lo).squaredNorm();
  double a2 = 0.0;  // twice the area
  Vec2 c = Vec2::Zero();
  const Vec2 o = p.vertices[0];
  for (int k = 1; k + 1 < p.count; ++k) {
    const Vec2 a = p.vertices[u(k)] - o;
    const Vec2 b = p.vertices[u(k + 1)] - o;
    const double cross = a.x() * b.y() - a.y() * b.x();
    a2 += cross;
    c += cross * (a + b);
  }
  if (p.count >= 3 && a2 > 1e-14 * size2 && a2 > 0.0) {
    p.area = 0.5 * a2;
    p.centroid = o + c / (3.0 * a2);
  } else {
    p.area = std::max(0.0, 0.5 * a2);
    p.centroid = mean;
  }
}

void compute_feasible_polygon(const CableVector& t_p, const NullSpaceBasis& N,
                              const CableVector& t_min, const CableVector& t_max,
                              FeasiblePolygon& out, bool compute_centroid) {
  out.count = 0;
  out.area = 0.0;
  out.centroid.setZero();
  out.fixed_violations = 0;
  // A box that contains P: for lambda in P, |lambda| = |N^T (t - t_p)| <= |t - t_p| <= |dev|.
  double radius2 = 0.0;
  double scale = 0.0;
  for (int i = 0; i < kCableCount; ++i) {
    const double dev = std::max(std::abs(t_min(i) - t_p(i)), std::abs(t_max(i) - t_p(i)));
    radius2 += dev * dev;
    scale = std::max({scale, std::abs(t_min(i)), std::abs(t_max(i)), std::abs(t_p(i))});
  }
  const double radius = 1.01 * std::sqrt(radius2) + 1.0;
  WorkPolygon a;
  WorkPolygon b;
  a.count = 4;
  a.v[0] = Vec2(-radius, -radius);
  a.v[1] = Vec2(radius, -radius);
  a.v[2] = Vec2(radius, radius);
  a.v[3] = Vec2(-radius, radius);
  a.edge.fill(kBoxEdge);
  const double row_eps = 1e-12;
  WorkPolygon* cur = &a;
  WorkPolygon* next = &b;
  for (int i = 0; i < kCableCount; ++i) {
    const Vec2 g = N.row(i).transpose();
    const double gn = g.norm();
    if (gn < row_eps) {
      // The tension of cable i does not depend on lambda: t_i = t_p,i.
      const double tol = 1e-12 * (1.0 + scale);
      if (t_p(i) < t_min(i) - tol || t_p(i) > t_max(i) + tol) {
        out.fixed_violations |= (1u << i);
        cur->count = 0;
      }
      continue;
    }
    // Upper: g^T lambda <= t_max - t_p; lower: -g^T lambda <= t_p - t_min.
    clip(*cur, g, t_max(i) - t_p(i), 2 * i + 1, *next);
    std::swap(cur, next);
    clip(*cur, -g, t_p(i) - t_min(i), 2 * i, *next);
    std::swap(cur, next);
    if (cur->count == 0) break;
  }
  remove_duplicates(*cur, 1e-13 * (1.0 + scale));
  const int n = std::min(cur->count, kMaxPolygonVertices);
  for (int k = 0; k < n; ++k) {
    out.vertices[u(k)] = cur->v[u(k)];
    out.edge_constraint[u(k)] = cur->edge[u(k)];
  }
  out.count = n;
  if (compute_centroid) compute_area_centroid(out);
}

std::uint32_t blocking_cables(const CableVector& t_p, const NullSpaceBasis& N,
                              const CableVector& t_min, const CableVector& t_max,
                              double* max_violation) {
  // Half-planes g_k^T lambda <= h_k with |g_k| = 1; cables with N_i ~ 0 handled directly.
  std::uint32_t fixed = 0;
  double fixed_violation = 0.0;
  StandardFormLp lp;
  std::array<int, 2 * kCableCount> cable_of{};
  double scale = 1.0;
  for (int i = 0; i < kCableCount; ++i) scale = std::max({scale, std::abs(t_max(i)), std::abs(t_min(i))});
  int k = 0;
  for (int i = 0; i < kCableCount; ++i) {
    const Vec2 g = N.row(i).transpose();
    const double gn = g.norm();
    if (gn < 1e-12) {
      const double v = std::max(t_min(i) - t_p(i), t_p(i) - t_max(i));
      if (v > 1e-12 * scale) {
        fixed |= (1u << i);
        fixed_violation = std::max(fixed_violation, v);
      }
      continue;
    }
    const Vec2 gu = g / gn;
    // upper
    lp.A[0][u(k)] = gu.x();
    lp.A[1][u(k)] = gu.y();
    lp.A[2][u(k)] = 1.0;
    lp.c[u(k)] = (t_max(i) - t_p(i)) / gn / scale;
    cable_of[u(k)] = i;
    ++k;
    // lower
    lp.A[0][u(k)] = -gu.x();
    lp.A[1][u(k)] = -gu.y();
    lp.A[2][u(k)] = 1.0;
    lp.c[u(k)] = (t_p(i) - t_min(i)) / gn / scale;
    cable_of[u(k)] = i;
    ++k;
  }
  lp.rows = 3;
  lp.columns = k;
  lp.b = {};
  lp.b[2] = 1.0;
  std::uint32_t mask = fixed;
  double violation = fixed_violation;
  LpSolution sol;
  if (k > 0 && solve_standard_lp(lp, sol, 1e-11) == LpStatus::kOptimal && sol.objective < -1e-12) {
    violation = std::max(violation, -sol.objective * scale);
    for (int j = 0; j < k; ++j) {
      if (sol.x[u(j)] > 1e-9) mask |= (1u << cable_of[u(j)]);
    }
  }
  if (max_violation != nullptr) *max_violation = violation;
  return mask;
}

}  // namespace cdpr
