// Tests of wrench_decomposition.hpp: t_p is the minimum-norm solution, N an orthonormal basis of
// null(W), and the tracked basis is continuous and independent of rotation jumps of the raw QR.

#include "cdpr/tda/wrench_decomposition.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "tda_fixture.hpp"

namespace cdpr {
namespace {

TEST(WrenchDecomposition, ParticularIsMinimumNormAndBasisSpansTheNullSpace) {
  std::mt19937 rng(1);
  for (const char* name : {"rowc", "romp"}) {
    const CellModel& cell = test::cell(name);
    CableGeometry g;
    g.reset(cell);
    NullSpaceTracker tracker;
    WrenchDecomposition d;
    for (int k = 0; k < 50; ++k) {
      const Pose pose = test::random_pose(cell, rng, 0.1, 0.1);
      ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, g), GeometryStatus::kOk);
      const Wrench w = tda_test::holding_wrench(cell, pose, Wrench::Zero());
      ASSERT_EQ(tracker.decompose(g.W, w, d), DecompositionStatus::kOk);
      EXPECT_LT((g.W * d.particular - w).norm(), 1e-12 * w.norm());
      EXPECT_LT((g.W * d.N).norm(), 1e-12);
      EXPECT_LT((d.N.transpose() * d.N - Mat2::Identity()).norm(), 1e-12);
      // Minimum norm <=> orthogonal to the null space; equals the SVD pseudo-inverse.
      EXPECT_LT((d.N.transpose() * d.particular).norm(), 1e-9);
      const Eigen::JacobiSVD<WrenchMatrix> svd(g.W, Eigen::ComputeFullU | Eigen::ComputeFullV);
      EXPECT_LT((svd.solve(w) - d.particular).norm(), 1e-9);
      EXPECT_LT((tracker.particular(w) - d.particular).norm(), 1e-12);
    }
  }
}

TEST(WrenchDecomposition, TrackedBasisIsTheClosestToThePreviousOne) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 100; ++k) {
    Mat2 M;
    M << n(rng), n(rng), n(rng), n(rng);
    const Mat2 O = nearest_orthogonal(M);
    EXPECT_LT((O.transpose() * O - Mat2::Identity()).norm(), 1e-12);
    // No other orthogonal matrix has a larger trace(O^T M).
    for (int j = 0; j < 72; ++j) {
      const double th = j * M_PI / 36;
      Mat2 R, F;
      R << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
      F << std::cos(th), std::sin(th), std::sin(th), -std::cos(th);
      EXPECT_GE((O.transpose() * M).trace(), (R.transpose() * M).trace() - 1e-12);
      EXPECT_GE((O.transpose() * M).trace(), (F.transpose() * M).trace() - 1e-12);
    }
  }
}

TEST(WrenchDecomposition, BasisIsContinuousAlongAPathAndResetRestartsIt) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  NullSpaceTracker tracker;
  WrenchDecomposition d;
  NullSpaceBasis previous = NullSpaceBasis::Zero();
  double worst = 0.0;
  for (int k = 0; k <= 2000; ++k) {
    // A circle of radius 1 m with a varying orientation.
    const double s = 2.0 * M_PI * k / 2000.0;
    Pose pose;
    pose.position = Vec3(std::cos(s), std::sin(s) - 0.12, 1.5);
    pose.rotation = rotation_from_rpy(0.1 * std::sin(s), 0.1 * std::cos(s), 0.2 * std::sin(2 * s));
    ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, g), GeometryStatus::kOk);
    ASSERT_EQ(tracker.decompose(g.W, Wrench::UnitZ() * 3000.0, d), DecompositionStatus::kOk);
    if (k > 0) worst = std::max(worst, (d.N - previous).cwiseAbs().maxCoeff());
    previous = d.N;
  }
  EXPECT_LT(worst, 0.02);  // 3 mm and < 1 mrad per step: no jumps
  tracker.reset();
  EXPECT_FALSE(tracker.has_previous());
}

}  // namespace
}  // namespace cdpr
