#include "cdpr/model/cartesian_stiffness.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "cdpr/model/cable_elasticity.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

// The wrench the platform receives from elastic cables of fixed unstrained lengths at `pose`.
Wrench cable_wrench(const CellModel& cell, KinematicModel model, const Pose& pose,
                    const CableVector& unstrained) {
  CableGeometry g;
  g.reset(cell);
  EXPECT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
  return g.W * elastic_tensions(cell, g.length, unstrained);
}

class StiffnessOnCell : public ::testing::TestWithParam<std::tuple<const char*, KinematicModel>> {};

TEST_P(StiffnessOnCell, EqualsTheFiniteDifferenceDerivativeOfTheElasticWrench) {
  const CellModel& cell = test::cell(std::get<0>(GetParam()));
  const KinematicModel model = std::get<1>(GetParam());
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> tension(cell.tension.min, cell.tension.max);
  for (int sample = 0; sample < 20; ++sample) {
    const Pose pose = test::random_pose(cell, rng);
    CableGeometry g;
    g.reset(cell);
    ASSERT_EQ(compute_cable_geometry(cell, model, pose, g), GeometryStatus::kOk);
    CableVector t;
    for (int i = 0; i < kCableCount; ++i) t(i) = tension(rng);
    // Cables stretched to the tensions t at this pose, winches locked.
    const CableVector s = unstrained_lengths(cell, g.length, t);
    CartesianStiffness k;
    compute_cartesian_stiffness(cell, g, t, k);
    // K = dw_e/dX with w_e = -W t, the external wrench that balances the cables.
    Mat6 fd;
    const double h = 1e-7;
    for (int c = 0; c < kDof; ++c) {
      const Vec6 d = Vec6::Unit(c) * h;
      fd.col(c) = -(cable_wrench(cell, model, apply_increment(pose, d), s) -
                    cable_wrench(cell, model, apply_increment(pose, -d), s)) / (2.0 * h);
    }
    const double scale = k.K.cwiseAbs().maxCoeff();
    EXPECT_LT((fd - k.K).cwiseAbs().maxCoeff(), 1e-6 * scale) << "sample " << sample << "\nK\n"
                                                             << k.K << "\nFD\n" << fd;
  }
}

TEST_P(StiffnessOnCell, PassivePartIsSymmetricPositiveSemiDefinite) {
  const CellModel& cell = test::cell(std::get<0>(GetParam()));
  std::mt19937 rng(22);
  for (int sample = 0; sample < 20; ++sample) {
    CableGeometry g;
    g.reset(cell);
    ASSERT_EQ(compute_cable_geometry(cell, std::get<1>(GetParam()), test::random_pose(cell, rng), g),
              GeometryStatus::kOk);
    CartesianStiffness k;
    compute_cartesian_stiffness(cell, g, CableVector::Constant(cell.tension.max), k);
    EXPECT_LT((k.K_p - k.K_p.transpose()).cwiseAbs().maxCoeff(), 1e-9 * k.K_p.norm());
    const Eigen::SelfAdjointEigenSolver<Mat6> eig(k.K_p);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * eig.eigenvalues().maxCoeff());
  }
}

INSTANTIATE_TEST_SUITE_P(BothCells, StiffnessOnCell,
                         ::testing::Values(std::make_tuple("romp", KinematicModel::kPulleys),
                                           std::make_tuple("romp", KinematicModel::kPoints),
                                           std::make_tuple("rowc", KinematicModel::kPoints)));

TEST(CableElasticity, StiffnessIncludesTheDeadLength) {
  const CellModel& cell = test::cell("romp");
  const CableVector l = CableVector::Constant(3.0);
  const CableVector k = cable_stiffnesses(cell, l, CableVector::Zero());
  const double es = cell.cables[0].axial_stiffness();
  EXPECT_NEAR(k(0), es / (3.0 + cell.cables[0].dead_length), 1e-9 * k(0));
  // dt/dl of the elastic law at fixed unstrained length equals k at that tension.
  const CableVector t = CableVector::Constant(1000.0);
  const CableVector s = unstrained_lengths(cell, l, t);
  const double h = 1e-7;
  const double dtdl = (elastic_tensions(cell, l.array() + h, s)(0) - elastic_tensions(cell, l.array() - h, s)(0)) / (2 * h);
  EXPECT_NEAR(dtdl, cable_stiffnesses(cell, l, t)(0), 1e-6 * dtdl);
  EXPECT_NEAR(elastic_tensions(cell, l, s)(0), 1000.0, 1e-6);
}

TEST(CableElasticity, SlackCablesCarryNoTension) {
  const CellModel& cell = test::cell("romp");
  const CableVector l = CableVector::Constant(3.0);
  const CableVector s = CableVector::Constant(3.0 + cell.cables[0].dead_length + 0.01);
  EXPECT_EQ(elastic_tensions(cell, l, s).maxCoeff(), 0.0);
}

TEST(CableElasticity, ElongationFromTheCalibrationTensions) {
  const CellModel& cell = test::cell("romp");
  const CableVector l = CableVector::Constant(3.0);
  const CableVector t_cal = CableVector::Constant(500.0);
  const CableVector t = CableVector::Constant(1500.0);
  const double expected = (3.0 + cell.cables[0].dead_length) * 1000.0 / cell.cables[0].axial_stiffness();
  EXPECT_NEAR(elastic_elongations(cell, l, t, t_cal)(0), expected, 1e-12);
}

}  // namespace
}  // namespace cdpr
