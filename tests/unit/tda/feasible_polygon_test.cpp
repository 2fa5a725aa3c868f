// Tests of feasible_polygon.hpp against brute force, on degenerate and near-parallel constraints.

#include "cdpr/tda/feasible_polygon.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "cdpr/tda/simplex_lp.hpp"

namespace cdpr {
namespace {

NullSpaceBasis random_basis(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, 8, 2> A;
  for (int i = 0; i < 8; ++i) A.row(i) << n(rng), n(rng);
  const Eigen::HouseholderQR<Eigen::Matrix<double, 8, 2>> qr(A);
  return qr.householderQ() * Eigen::Matrix<double, 8, 2>::Identity();
}

bool feasible_point(const CableVector& t_p, const NullSpaceBasis& N, const CableVector& lo,
                    const CableVector& hi, const Vec2& l, double tol) {
  const CableVector t = t_p + N * l;
  return (t.array() >= lo.array() - tol).all() && (t.array() <= hi.array() + tol).all();
}

TEST(FeasiblePolygon, VerticesAreFeasibleOrderedAndOnTwoConstraints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int nonempty = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const NullSpaceBasis N = random_basis(rng);
    CableVector t_p;
    for (int i = 0; i < 8; ++i) t_p(i) = 40.0 + 120.0 * u(rng);
    const CableVector lo = CableVector::Constant(10.0), hi = CableVector::Constant(150.0);
    FeasiblePolygon p;
    compute_feasible_polygon(t_p, N, lo, hi, p);
    const Vec2 zero = Vec2::Zero();
    if (feasible_point(t_p, N, lo, hi, zero, 0.0)) {
      ASSERT_FALSE(p.empty());
    }
    if (p.empty()) continue;
    ++nonempty;
    EXPECT_LE(p.count, kMaxPolygonVertices);
    for (int k = 0; k < p.count; ++k) {
      const Vec2& v = p.vertices[static_cast<std::size_t>(k)];
      EXPECT_TRUE(feasible_point(t_p, N, lo, hi, v, 1e-9));
      // Both constraints of the vertex are active there.
      for (int c : p.vertex_constraints(k)) {
        ASSERT_NE(c, kBoxEdge);
        const int i = constraint_cable(c);
        const double t = t_p(i) + N.row(i).dot(v);
        EXPECT_NEAR(t, constraint_is_upper(c) ? hi(i) : lo(i), 1e-9);
      }
      // Counter-clockwise and convex: every turn is to the left.
      const Vec2 a = p.vertices[static_cast<std::size_t>((k + p.count - 1) % p.count)];
      const Vec2 b = p.vertices[static_cast<std::size_t>((k + 1) % p.count)];
      const Vec2 e1 = v - a, e2 = b - v;
      EXPECT_GE(e1.x() * e2.y() - e1.y() * e2.x(), -1e-9);
    }
    EXPECT_TRUE(p.contains(p.centroid));
    // Random points: inside the polygon <=> feasible.
    for (int s = 0; s < 50; ++s) {
      const Vec2 l = p.centroid + 80.0 * Vec2(u(rng) - 0.5, u(rng) - 0.5);
      const bool feasible = feasible_point(t_p, N, lo, hi, l, 0.0);
      if (feasible) {
        EXPECT_TRUE(p.contains(l, 1e-9));
      }
      if (!feasible_point(t_p, N, lo, hi, l, 1e-6)) {
        EXPECT_FALSE(p.contains(l, 0.0));
      }
    }
  }
  EXPECT_GT(nonempty, 100);
}

TEST(FeasiblePolygon, HandlesParallelCoincidentAndFixedConstraints) {
  // Cables 1..4 depend on lambda_1 only (parallel constraints, two of them coincident), cables
  // 5..7 on lambda_2, cable 8 not at all (fixed tension).
  NullSpaceBasis N = NullSpaceBasis::Zero();
  N(0, 0) = 0.5; N(1, 0) = 0.5; N(2, 0) = -0.5; N(3, 0) = 0.5 + 1e-15;
  N(4, 1) = 0.6; N(5, 1) = -0.6; N(6, 1) = 0.52915;
  CableVector t_p = CableVector::Constant(80.0);
  const CableVector lo = CableVector::Constant(10.0), hi = CableVector::Constant(150.0);
  FeasiblePolygon p;
  compute_feasible_polygon(t_p, N, lo, hi, p);
  ASSERT_EQ(p.count, 4);  // a rectangle: |lambda_1| <= 140, |lambda_2| <= 70 / 0.6
  EXPECT_NEAR(p.area, (2 * 70 / 0.5) * (2 * 70 / 0.6), 1e-6);
  EXPECT_NEAR(p.centroid.norm(), 0.0, 1e-9);
  // The fixed cable outside its bounds empties the polygon.
  t_p(7) = 151.0;
  compute_feasible_polygon(t_p, N, lo, hi, p);
  EXPECT_TRUE(p.empty());
  EXPECT_EQ(p.fixed_violations, 1u << 7);
  EXPECT_EQ(blocking_cables(t_p, N, lo, hi), 1u << 7);
}

TEST(FeasiblePolygon, DegeneratesToASegmentWhenACableHasEqualBounds) {
  std::mt19937 rng(11);
  const NullSpaceBasis N = random_basis(rng);
  const CableVector t_p = CableVector::Constant(80.0);
  CableVector lo = CableVector::Constant(10.0), hi = CableVector::Constant(150.0);
  lo(2) = hi(2) = 80.0;  // cable 3 fixed at 80 N: the feasible set is a segment through 0
  FeasiblePolygon p;
  compute_feasible_polygon(t_p, N, lo, hi, p);
  ASSERT_FALSE(p.empty());
  EXPECT_NEAR(p.area, 0.0, 1e-6);
  EXPECT_TRUE(feasible_point(t_p, N, lo, hi, p.centroid, 1e-9));
}

TEST(FeasiblePolygon, BlockingCablesCertifyTheInfeasibility) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int empty = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const NullSpaceBasis N = random_basis(rng);
    CableVector t_p;
    for (int i = 0; i < 8; ++i) t_p(i) = -100.0 + 300.0 * u(rng);
    const CableVector lo = CableVector::Constant(10.0), hi = CableVector::Constant(150.0);
    FeasiblePolygon p;
    compute_feasible_polygon(t_p, N, lo, hi, p);
    if (!p.empty()) continue;
    ++empty;
    double violation = 0.0;
    const std::uint32_t mask = blocking_cables(t_p, N, lo, hi, &violation);
    ASSERT_NE(mask, 0u);
    EXPECT_GT(violation, 0.0);
    // The blocking cables alone are already infeasible: relax every other cable.
    CableVector lo2 = CableVector::Constant(-1e6), hi2 = CableVector::Constant(1e6);
    for (int i = 0; i < 8; ++i) {
      if (mask & (1u << i)) { lo2(i) = lo(i); hi2(i) = hi(i); }
    }
    compute_feasible_polygon(t_p, N, lo2, hi2, p);
    EXPECT_TRUE(p.empty()) << "mask " << mask;
  }
  EXPECT_GT(empty, 50);
}

}  // namespace
}  // namespace cdpr
