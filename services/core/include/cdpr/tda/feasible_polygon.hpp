#pragma once
// Feasible polygon of a redundancy-2 tension distribution (docs/design/control.md "Tension distribution", Gouttefarde et al. 2015):
//   P = { lambda in R^2 : t_min <= t_p + N lambda <= t_max },
// with t_p the particular solution of W t = w and N an orthonormal 8 x 2 basis of null(W).
// P is the intersection of eight slabs (one per cable), hence a convex polygon with at most
// 16 edges. It is computed by clipping a box that provably contains P by the 16 half-planes
// (Sutherland-Hodgman on a convex polygon): no pairwise line intersection is ever solved, so
// parallel and near-parallel constraints, coincident lines and degenerate (segment, point)
// polygons are handled without special cases, in a bounded number of operations.
// Allocation-free: every buffer is a fixed-size array.

#include <array>
#include <cstdint>

#include "cdpr/model/types.hpp"

namespace cdpr {

// Index of a half-plane constraint: 2 (i-1) for "t_i >= t_min,i", 2 (i-1) + 1 for "t_i <= t_max,i".
// kBoxEdge marks an edge of the initial box (never part of a finished polygon).
inline constexpr int kBoxEdge = -1;
[[nodiscard]] constexpr int constraint_cable(int constraint) { return constraint / 2; }  // 0-based
[[nodiscard]] constexpr bool constraint_is_upper(int constraint) { return (constraint % 2) != 0; }

inline constexpr int kMaxPolygonVertices = 2 * kCableCount;  // 16

struct FeasiblePolygon {
  std::array<Vec2, kMaxPolygonVertices> vertices{};  // [N] lambda, counter-clockwise order
  // edge_constraint[k]: constraint index (see above) of the edge from vertex k to vertex k+1.
  std::array<int, kMaxPolygonVertices> edge_constraint{};
  int count = 0;                    // number of vertices; 0 = empty (infeasible)
  double area = 0.0;                // [N^2] area in lambda coordinates
  Vec2 centroid = Vec2::Zero();     // [N] area centroid (barycenter); vertex mean if area ~ 0
  // Bit i-1 set: cable i's tension is fixed by W (its row of N is ~0) and lies outside its bounds,
  // or it was left out of the clipping. Diagnostics only.
  std::uint32_t fixed_violations = 0;

  [[nodiscard]] bool empty() const { return count == 0; }
  // True when `lambda` lies inside or on the boundary, within `tolerance` [N] of every edge.
  [[nodiscard]] bool contains(const Vec2& lambda, double tolerance = 1e-9) const;
  // Constraints active at vertex k: the edges k-1 -> k and k -> k+1.
  [[nodiscard]] std::array<int, 2> vertex_constraints(int k) const;
};

// Computes P for the particular solution `t_p` [N], the orthonormal basis `N` and the bounds
// [N]. When `compute_centroid` is false, area and centroid are left at zero (feasibility only).
// Returns the polygon in `out`; out.count == 0 means no feasible distribution exists.
void compute_feasible_polygon(const CableVector& t_p, const NullSpaceBasis& N,
                              const CableVector& t_min, const CableVector& t_max,
                              FeasiblePolygon& out, bool compute_centroid = true);

// Area and area centroid (shoelace about the first vertex); for a degenerate polygon (area below
// 1e-14 of its squared size, i.e. a segment or a point) the centroid is the mean of the vertices.
void compute_area_centroid(FeasiblePolygon& polygon);

// The cables whose constraints make an empty polygon infeasible: the support of the Farkas
// certificate y >= 0, sum y_k g_k = 0, sum y_k h_k < 0 of the 16 normalised half-planes
// g_k^T lambda <= h_k, found by a small simplex (the dual of min_lambda max_k (g_k^T lambda - h_k)).
// Bit i-1 set = cable i is blocking. Also returns, in `max_violation` [N], the smallest achievable
// maximum violation of the bounds (> 0 when infeasible; how far from feasible the wrench is).
[[nodiscard]] std::uint32_t blocking_cables(const CableVector& t_p, const NullSpaceBasis& N,
                                            const CableVector& t_min, const CableVector& t_max,
                                            double* max_violation = nullptr);

}  // namespace cdpr
