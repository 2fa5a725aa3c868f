#include "cdpr/model/cable_geometry.hpp"

#include <gtest/gtest.h>

#include <random>

#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

constexpr double kStep = 1e-7;  // [m] or [rad] finite-difference step

CableGeometry geometry_at(const CellModel& cell, KinematicModel model, const Pose& pose) {
  CableGeometry g;
  g.reset(cell);
  const GeometryStatus status = compute_cable_geometry(cell, model, pose, g);
  EXPECT_TRUE(status == GeometryStatus::kOk) << to_string(status);
  return g;
}

class CableGeometryOnCell : public ::testing::TestWithParam<std::tuple<const char*, KinematicModel>> {
 protected:
  const CellModel& cell() const { return test::cell(std::get<0>(GetParam())); }
  KinematicModel model() const { return std::get<1>(GetParam()); }
};

TEST_P(CableGeometryOnCell, LengthGradientIsMinusTransposedWrenchMatrix) {
  std::mt19937 rng(42);
  for (int sample = 0; sample < 50; ++sample) {
    const Pose pose = test::random_pose(cell(), rng);
    const CableGeometry g = geometry_at(cell(), model(), pose);
    Eigen::Matrix<double, kCableCount, kDof> fd;
    for (int k = 0; k < kDof; ++k) {
      const Vec6 d = Vec6::Unit(k) * kStep;
      const CableGeometry plus = geometry_at(cell(), model(), apply_increment(pose, d));
      const CableGeometry minus = geometry_at(cell(), model(), apply_increment(pose, -d));
      fd.col(k) = (plus.length - minus.length) / (2.0 * kStep);
    }
    EXPECT_LT((fd + g.W.transpose()).cwiseAbs().maxCoeff(), 1e-6) << "sample " << sample;
  }
}

TEST_P(CableGeometryOnCell, LengthGradientWithRespectToTheAnchorIsMinusDirection) {
  std::mt19937 rng(3);
  for (int sample = 0; sample < 20; ++sample) {
    const Pose pose = test::random_pose(cell(), rng);
    const CableGeometry g = geometry_at(cell(), model(), pose);
    for (int i = 0; i < kCableCount; ++i) {
      for (int k = 0; k < 3; ++k) {
        CellModel moved = cell();
        // Move B_i by kStep along base axis k: pB_i changes by R^T e_k kStep.
        moved.anchors_platform.col(i) += pose.rotation.transpose() * Vec3::Unit(k) * kStep;
        const double plus = geometry_at(moved, model(), pose).length(i);
        moved.anchors_platform.col(i) -= 2.0 * pose.rotation.transpose() * Vec3::Unit(k) * kStep;
        const double minus = geometry_at(moved, model(), pose).length(i);
        EXPECT_NEAR((plus - minus) / (2.0 * kStep), -g.direction(k, i), 1e-6);
      }
    }
  }
}

TEST_P(CableGeometryOnCell, DirectionsAreUnitAndWrenchColumnsUseLeverArms) {
  std::mt19937 rng(5);
  const Pose pose = test::random_pose(cell(), rng);
  const CableGeometry g = geometry_at(cell(), model(), pose);
  for (int i = 0; i < kCableCount; ++i) {
    EXPECT_NEAR(g.direction.col(i).norm(), 1.0, 1e-12);
    const Vec3 b = pose.rotation * cell().anchors_platform.col(i);
    EXPECT_TRUE(g.W.col(i).tail<3>().isApprox(b.cross(Vec3(g.direction.col(i))), 1e-12));
  }
}

TEST_P(CableGeometryOnCell, LengthsAreContinuousAlongAPath) {
  // A straight path through the workspace sampled every 0.2 mm: no jump above the path step.
  const Vec3 from = cell().workspace.min + 0.25 * (cell().workspace.max - cell().workspace.min);
  const Vec3 to = cell().workspace.max - 0.25 * (cell().workspace.max - cell().workspace.min);
  const int steps = 10000;
  const double ds = (to - from).norm() / steps;
  CableGeometry g;
  g.reset(cell());
  Pose pose = cell().home;
  CableVector previous;
  for (int s = 0; s <= steps; ++s) {
    pose.position = from + (to - from) * (static_cast<double>(s) / steps);
    ASSERT_EQ(compute_cable_geometry(cell(), model(), pose, g), GeometryStatus::kOk);
    if (s > 0) {
      EXPECT_LE((g.length - previous).cwiseAbs().maxCoeff(), ds * (1.0 + 1e-6));
    }
    previous = g.length;
  }
}

INSTANTIATE_TEST_SUITE_P(BothCellsBothModels, CableGeometryOnCell,
                         ::testing::Values(std::make_tuple("romp", KinematicModel::kPulleys),
                                           std::make_tuple("romp", KinematicModel::kPoints),
                                           std::make_tuple("rowc", KinematicModel::kPoints)));

TEST(PulleyGeometry, TangentPointIsTangent) {
  const CellModel& cell = test::cell("romp");
  std::mt19937 rng(11);
  for (int sample = 0; sample < 50; ++sample) {
    const CableGeometry g = geometry_at(cell, KinematicModel::kPulleys, test::random_pose(cell, rng));
    for (int i = 0; i < kCableCount; ++i) {
      const Vec3 radius = g.exit.col(i) - g.sheave_center.col(i);
      EXPECT_NEAR(radius.norm(), cell.pulleys[static_cast<std::size_t>(i)].radius, 1e-12);
      EXPECT_NEAR(radius.dot(Vec3(g.direction.col(i))), 0.0, 1e-12);
      // The sheave plane contains the swivel axis and the anchor.
      const Vec3 n = cell.pulleys[static_cast<std::size_t>(i)].swivel_axis.cross(Vec3(g.sheave_axis.col(i)));
      EXPECT_NEAR(n.dot(Vec3(g.anchor.col(i) - cell.exit_points.col(i))), 0.0, 1e-12);
    }
  }
}

TEST(PulleyGeometry, TendsToThePointModelAsTheRadiusVanishes) {
  CellModel cell = test::cell("romp");
  std::mt19937 rng(13);
  const Pose pose = test::random_pose(cell, rng);
  const CableGeometry points = geometry_at(cell, KinematicModel::kPoints, pose);
  double previous_error = 1e9;
  for (double radius : {0.075, 0.01, 1e-3, 1e-4, 1e-6}) {
    for (auto& pulley : cell.pulleys) pulley.radius = radius;
    const CableGeometry pulleys = geometry_at(cell, KinematicModel::kPulleys, pose);
    const double error = (pulleys.length - points.length).cwiseAbs().maxCoeff();
    EXPECT_LT(error, previous_error);
    EXPECT_LT(error, 4.0 * radius);  // at most the wrapped arc plus the offset
    EXPECT_LT((pulleys.W - points.W).cwiseAbs().maxCoeff(), 10.0 * radius);
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-5);
}

TEST(PulleyGeometry, RompPulleysAddSeveralCentimetresAtTheWorkspaceCentre) {
  const CellModel& cell = test::cell("romp");
  Pose centre;
  centre.position = Vec3(0.0, 0.0, 1.5);
  const CableGeometry points = geometry_at(cell, KinematicModel::kPoints, centre);
  const CableGeometry pulleys = geometry_at(cell, KinematicModel::kPulleys, centre);
  for (int i = 0; i < kCableCount; ++i) {
    const double extra = pulleys.length(i) - points.length(i);
    EXPECT_GT(extra, 0.06) << "cable " << i + 1;  // docs/design/reference-results.md "Payload estimation": seed 8-12 cm
    EXPECT_LT(extra, 0.14) << "cable " << i + 1;
  }
}

TEST(PulleyGeometry, KeepsThePreviousSheavePlaneOnTheSwivelAxis) {
  CellModel cell = test::cell("romp");
  Pose pose = cell.home;
  CableGeometry g;
  g.reset(cell);
  ASSERT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, pose, g), GeometryStatus::kOk);
  const Vec3 plane = g.sheave_axis.col(0);
  // Put anchor 1 exactly below A_1 on the swivel axis.
  const Vec3 below = cell.exit_points.col(0) - Vec3(0.0, 0.0, 1.0);
  cell.anchors_platform.col(0) = pose.rotation.transpose() * (below - pose.position);
  EXPECT_EQ(compute_cable_geometry(cell, KinematicModel::kPulleys, pose, g),
            GeometryStatus::kSwivelSingular);
  EXPECT_EQ(g.singular_cables, 1u);
  EXPECT_TRUE(Vec3(g.sheave_axis.col(0)).isApprox(plane, 1e-15));
  EXPECT_TRUE(g.length.allFinite());
}

TEST(CableSpeeds, AreMinusTransposedWrenchMatrixTimesTwist) {
  const CellModel& cell = test::cell("romp");
  const Pose pose = cell.home;
  const CableGeometry g = geometry_at(cell, KinematicModel::kPulleys, pose);
  const Twist v = (Twist() << 0.1, -0.2, 0.05, 0.01, 0.02, -0.03).finished();
  const double dt = 1e-7;
  const CableGeometry next = geometry_at(cell, KinematicModel::kPulleys, apply_increment(pose, v * dt));
  EXPECT_LT(((next.length - g.length) / dt - cable_speeds(g, v)).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace cdpr
