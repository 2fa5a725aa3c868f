// Tests of tension_distributor.hpp: every method on both cells, the SOTDA effects of the seed
// (docs/design/reference-results.md "Stiffness-oriented distribution"), continuity along the ROWC test path, infeasibility reporting.

#include "cdpr/tda/tension_distributor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cdpr/tda/wrench_feasibility.hpp"
#include "tda_fixture.hpp"

namespace cdpr {
namespace {

using tda_test::expect_valid_distribution;
using tda_test::holding_wrench;
using tda_test::jet_reaction;
using tda_test::rowc_input;
using tda_test::rowc_path_pose;

constexpr TdaMethod kAllMethods[] = {TdaMethod::kPseudoInverse, TdaMethod::kClosedForm,
                                     TdaMethod::kClosedFormImproved, TdaMethod::kBarycenter,
                                     TdaMethod::kStiffnessOriented};

TEST(TensionDistributor, EveryReturnedDistributionBalancesTheWrenchWithinBounds) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  int solved[5] = {0, 0, 0, 0, 0};
  for (const char* name : {"rowc", "romp"}) {
    const CellModel& cell = test::cell(name);
    CableGeometry geometry;
    geometry.reset(cell);
    TensionDistributor tda;
    TdaResult out;
    const double force_scale = std::string(name) == "rowc" ? 20.0 : 300.0;  // [N]
    for (int k = 0; k < 60; ++k) {
      const Pose pose = test::random_pose(cell, rng, 0.1, 0.05);
      ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, geometry),
                GeometryStatus::kOk);
      Wrench w_e;
      for (int j = 0; j < 6; ++j) w_e(j) = noise(rng) * (j < 3 ? force_scale : 0.1 * force_scale);
      TdaInput in = make_tda_input(cell, geometry, holding_wrench(cell, pose, w_e));
      for (int m = 0; m < 5; ++m) {
        in.settings.method = kAllMethods[m];
        const TdaStatus s = tda.solve(in, out);
        if (s == TdaStatus::kOk) {
          expect_valid_distribution(in, out);
          ++solved[m];
        } else {
          EXPECT_FALSE(out.feasible);
          EXPECT_TRUE(out.tensions.array().isNaN().all()) << "a failure never returns tensions";
          FeasibilityResult fr;
          const FeasibilityStatus fs = check_wrench_feasibility(in.W, in.wrench, in.t_min, in.t_max, fr);
          if (s == TdaStatus::kInfeasible) {
            EXPECT_EQ(fs, FeasibilityStatus::kInfeasible);
            EXPECT_NE(out.blocking_cables, 0u);
          } else {
            EXPECT_EQ(s, TdaStatus::kOutOfBounds);
            EXPECT_EQ(fs, FeasibilityStatus::kFeasible);
          }
        }
      }
    }
  }
  // The polygon methods solve whenever anything does; the direct ones less often.
  EXPECT_GT(solved[3], 80);
  EXPECT_EQ(solved[3], solved[4]);
  EXPECT_GE(solved[2], solved[1]);
  EXPECT_GE(solved[3], solved[2]);
}

TEST(TensionDistributor, BarycenterIsInsideThePolygonAndIsItsAreaCentroid) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  for (double x = 0.8; x <= 2.2; x += 0.2) {
    TdaInput in = rowc_input(cell, rowc_path_pose(x), geometry, jet_reaction(), TdaMethod::kBarycenter);
    ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
    EXPECT_TRUE(out.polygon.contains(out.lambda, 1e-9));
    EXPECT_GE(out.polygon.count, 3);
    EXPECT_GT(out.polygon.area, 0.0);
    // Cross-check the centroid by Monte Carlo over the bounding box.
    Vec2 lo = out.polygon.vertices[0], hi = lo;
    for (int k = 0; k < out.polygon.count; ++k) {
      lo = lo.cwiseMin(out.polygon.vertices[static_cast<std::size_t>(k)]);
      hi = hi.cwiseMax(out.polygon.vertices[static_cast<std::size_t>(k)]);
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Vec2 sum = Vec2::Zero();
    int inside = 0;
    const int samples = 40000;
    for (int s = 0; s < samples; ++s) {
      const Vec2 l = lo + (hi - lo).cwiseProduct(Vec2(u(rng), u(rng)));
      const CableVector t = out.particular + out.null_space * l;
      if ((t.array() >= in.t_min.array()).all() && (t.array() <= in.t_max.array()).all()) {
        sum += l;
        ++inside;
      }
    }
    const double box_area = (hi - lo).prod();
    EXPECT_NEAR(out.polygon.area, box_area * inside / samples, 0.03 * box_area);
    EXPECT_LT((sum / inside - out.lambda).norm(), 0.02 * (hi - lo).norm());
  }
}

struct PathStats {
  double bm = 0.0;       // [m] mean |d^T dp| with BM
  double so = 0.0;       // [m] mean with SO (nu = 1)
};

PathStats sotda_along_path(double t_max, double nu, SotdaSelection selection, bool check_each) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult bm, so;
  PathStats stats;
  int n = 0;
  for (double x = 0.8; x <= 2.2 + 1e-9; x += 0.1) {
    TdaInput in = rowc_input(cell, rowc_path_pose(x), geometry, jet_reaction(),
                             TdaMethod::kBarycenter, t_max);
    EXPECT_EQ(tda.solve(in, bm), TdaStatus::kOk);
    in.settings.method = TdaMethod::kStiffnessOriented;
    in.settings.nu = nu;
    in.settings.selection = selection;
    EXPECT_EQ(tda.solve(in, so), TdaStatus::kOk);
    expect_valid_distribution(in, so);
    EXPECT_TRUE(bm.has_displacement && so.has_displacement);
    if (check_each) {
      EXPECT_LE(so.criterion, bm.criterion * (1.0 + 1e-12)) << "x = " << x;
    }
    EXPECT_NEAR(so.criterion_barycenter, bm.criterion, 1e-12);
    stats.bm += bm.criterion;
    stats.so += so.criterion;
    ++n;
  }
  stats.bm /= n;
  stats.so /= n;
  return stats;
}

TEST(Sotda, DisplacementIsAtMostTheBarycenterOneAtEveryPose) {
  for (double nu : {1.0, 0.9, 0.5}) {
    const PathStats s = sotda_along_path(150.0, nu, SotdaSelection::kCorners, true);
    EXPECT_LT(s.so, s.bm) << "nu = " << nu;
  }
}

TEST(Sotda, ReductionGrowsWithTheMaximumTension) {
  const PathStats low = sotda_along_path(150.0, 1.0, SotdaSelection::kCorners, true);
  const PathStats high = sotda_along_path(400.0, 1.0, SotdaSelection::kCorners, true);
  const double r_low = (low.bm - low.so) / low.bm;
  const double r_high = (high.bm - high.so) / high.bm;
  RecordProperty("reduction_150N", std::to_string(r_low));
  RecordProperty("reduction_400N", std::to_string(r_high));
  std::printf("mean |dy| under 30 N: t_max 150 N: BM %.3f mm, SO %.3f mm (%.1f%%); "
              "t_max 400 N: BM %.3f mm, SO %.3f mm (%.1f%%)\n",
              low.bm * 1e3, low.so * 1e3, -100 * r_low, high.bm * 1e3, high.so * 1e3,
              -100 * r_high);
  EXPECT_GT(r_low, 0.0);
  EXPECT_GT(r_high, r_low);
  // The seed's displacements are of the order of 10 mm under 30 N (14.4 / 11.9 mm for BM).
  EXPECT_GT(low.bm, 2e-3);
  EXPECT_LT(low.bm, 50e-3);
}

TEST(Sotda, CornersAndTheGridAgreeAlongTheTestPath) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult corners, grid;
  double worst = 0.0;
  for (double x = 0.8; x <= 2.2 + 1e-9; x += 0.2) {
    TdaInput in = rowc_input(cell, rowc_path_pose(x), geometry, jet_reaction(),
                             TdaMethod::kStiffnessOriented);
    in.settings.nu = 1.0;
    in.settings.selection = SotdaSelection::kCorners;
    ASSERT_EQ(tda.solve(in, corners), TdaStatus::kOk);
    in.settings.selection = SotdaSelection::kGrid;
    in.settings.grid_resolution = 100;
    ASSERT_EQ(tda.solve(in, grid), TdaStatus::kOk);
    EXPECT_GT(grid.candidates, 1000);
    expect_valid_distribution(in, grid);
    worst = std::max(worst, std::abs(grid.criterion - corners.criterion) / corners.criterion);
    // The grid can only find a lower value than the corners inside the polygon.
    EXPECT_GE(corners.criterion - grid.criterion, -1e-3 * corners.criterion) << "x = " << x;
  }
  std::printf("corners vs 100 x 100 grid: worst relative difference %.3g\n", worst);
  // The seed: < 3e-4 mm on ~14 mm (2e-5). Here the grid's nearest point to the optimal corner is
  // up to a cell away, which on this model's polygons costs up to ~3e-4 of the displacement.
  EXPECT_LT(worst, 5e-4);
}

TEST(Sotda, NuZeroGivesTheBarycenter) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult bm, so;
  TdaInput in = rowc_input(cell, rowc_path_pose(1.2), geometry, jet_reaction(), TdaMethod::kBarycenter);
  ASSERT_EQ(tda.solve(in, bm), TdaStatus::kOk);
  in.settings.method = TdaMethod::kStiffnessOriented;
  in.settings.nu = 0.0;
  ASSERT_EQ(tda.solve(in, so), TdaStatus::kOk);
  EXPECT_LT((so.tensions - bm.tensions).norm(), 1e-9);
  EXPECT_NEAR(so.criterion, bm.criterion, 1e-12);
  // nu = 1 puts two cables at their bounds (a corner of the polygon), as the seed observed.
  in.settings.nu = 1.0;
  ASSERT_EQ(tda.solve(in, so), TdaStatus::kOk);
  EXPECT_GE(std::popcount(so.saturated_cables), 2);
  EXPECT_GE(so.chosen_vertex, 0);
}

TEST(Sotda, DisplacementMatchesTheElasticModelUnderTheProbe) {
  // K dX = dw: the reported screw solves the stiffness equation at the chosen tensions.
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  TdaInput in = rowc_input(cell, rowc_path_pose(1.5), geometry, jet_reaction(),
                           TdaMethod::kStiffnessOriented);
  in.settings.nu = 0.9;
  ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
  CartesianStiffness K;
  compute_cartesian_stiffness(cell, geometry, out.tensions, K);
  EXPECT_LT((K.K * out.displacement - out.probe).norm(), 1e-9 * out.probe.norm());
  EXPECT_NEAR(out.criterion, std::abs(out.displacement(1)), 1e-15);
}

TEST(TensionDistributor, BarycenterTensionsChangeContinuouslyAlongTheTestPathAt500Hz) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  geometry.reset(cell);
  TensionDistributor tda;
  TdaResult out;
  const double dt = 1.0 / 500.0, v = 0.1;  // [s], [m/s]
  CableVector previous_t = CableVector::Zero();
  NullSpaceBasis previous_N = NullSpaceBasis::Zero();
  Vec2 previous_lambda = Vec2::Zero();
  double max_dt = 0.0, max_dN = 0.0, max_dlambda = 0.0;
  int samples = 0;
  for (double x = 0.8; x <= 2.2 + 1e-12; x += v * dt) {
    const Pose pose = rowc_path_pose(x);
    ASSERT_EQ(compute_cable_geometry(cell, cell.kinematic_model, pose, geometry), GeometryStatus::kOk);
    TdaInput in = make_tda_input(cell, geometry, holding_wrench(cell, pose, jet_reaction()));
    in.settings.method = TdaMethod::kBarycenter;
    in.cell = nullptr;  // tensions only
    ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
    if (samples > 0) {
      max_dt = std::max(max_dt, (out.tensions - previous_t).cwiseAbs().maxCoeff());
      max_dN = std::max(max_dN, (out.null_space - previous_N).cwiseAbs().maxCoeff());
      max_dlambda = std::max(max_dlambda, (out.lambda - previous_lambda).norm());
    }
    previous_t = out.tensions;
    previous_N = out.null_space;
    previous_lambda = out.lambda;
    ++samples;
  }
  std::printf("%d samples: max |dt| %.3g N, max |dN| %.3g, max |dlambda| %.3g N per 2 ms\n",
              samples, max_dt, max_dN, max_dlambda);
  EXPECT_GT(samples, 6900);
  // 0.2 mm per sample: the tensions (tens of N over the 1.4 m path) move by far less than 0.05 N.
  EXPECT_LT(max_dt, 0.05);
  EXPECT_LT(max_dN, 1e-3);       // no sign flip or rotation of the basis
  EXPECT_LT(max_dlambda, 0.05);  // [N]
}

TEST(TensionDistributor, OverwhelmingLateralForceIsReportedAndThePolygonShrinks) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  Pose pose;
  pose.position = Vec3(1.5, 0.35, 1.2);
  double previous_area = std::numeric_limits<double>::infinity();
  double first_infeasible = -1.0;
  for (double f = 0.0; f <= 400.0; f += 2.0) {
    Wrench w_e = Wrench::Zero();
    w_e(1) = -f;  // [N] along -y
    TdaInput in = rowc_input(cell, pose, geometry, w_e, TdaMethod::kBarycenter);
    const TdaStatus s = tda.solve(in, out);
    if (s == TdaStatus::kOk) {
      ASSERT_LT(first_infeasible, 0.0) << "feasible again at " << f << " N";
      expect_valid_distribution(in, out);
      EXPECT_LE(out.polygon.area, previous_area * (1.0 + 1e-12)) << "f = " << f;
      previous_area = out.polygon.area;
      // SO and the intermediate solution stay inside the bounds as well.
      in.settings.method = TdaMethod::kStiffnessOriented;
      in.settings.nu = 0.9;
      ASSERT_EQ(tda.solve(in, out), TdaStatus::kOk);
      expect_valid_distribution(in, out);
    } else {
      ASSERT_EQ(s, TdaStatus::kInfeasible);
      EXPECT_FALSE(out.feasible);
      EXPECT_TRUE(out.tensions.array().isNaN().all());
      EXPECT_TRUE(out.polygon.empty());
      EXPECT_NE(out.blocking_cables, 0u);
      if (first_infeasible < 0.0) first_infeasible = f;
      for (TdaMethod m : kAllMethods) {
        in.settings.method = m;
        EXPECT_EQ(tda.solve(in, out), TdaStatus::kInfeasible);
      }
    }
  }
  std::printf("infeasible from %.0f N along -y\n", first_infeasible);
  EXPECT_GT(first_infeasible, 30.0);
}

TEST(ClosedForm, IsTheMedianSolutionAndTheImprovedVariantSolvesMore) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  int plain = 0, improved = 0;
  for (double x = 0.7; x <= 2.3; x += 0.05) {
    for (double z : {0.6, 1.0, 1.5}) {
      Pose pose;
      pose.position = Vec3(x, 0.35, z);
      TdaInput in = rowc_input(cell, pose, geometry, jet_reaction(), TdaMethod::kClosedForm);
      if (tda.solve(in, out) == TdaStatus::kOk) {
        ++plain;
        // t - t_m is the minimum-norm correction: orthogonal to null(W).
        const CableVector t_m = 0.5 * (in.t_min + in.t_max);
        NullSpaceTracker tracker;
        WrenchDecomposition d;
        ASSERT_EQ(tracker.decompose(in.W, in.wrench, d), DecompositionStatus::kOk);
        EXPECT_LT((d.N.transpose() * (out.tensions - t_m)).norm(), 1e-9);
        expect_valid_distribution(in, out);
      }
      in.settings.method = TdaMethod::kClosedFormImproved;
      if (tda.solve(in, out) == TdaStatus::kOk) {
        ++improved;
        expect_valid_distribution(in, out);
      }
    }
  }
  EXPECT_GE(improved, plain);
  EXPECT_GT(plain, 0);
}

TEST(TensionDistributor, RejectsInvalidInput) {
  const CellModel& cell = test::cell("rowc");
  CableGeometry geometry;
  TensionDistributor tda;
  TdaResult out;
  TdaInput in = rowc_input(cell, rowc_path_pose(1.5), geometry, jet_reaction(), TdaMethod::kBarycenter);
  TdaInput bad = in;
  bad.t_min(3) = 200.0;
  EXPECT_EQ(tda.solve(bad, out), TdaStatus::kInvalidInput);
  bad = in;
  bad.settings.method = TdaMethod::kStiffnessOriented;
  bad.settings.nu = 1.5;
  EXPECT_EQ(tda.solve(bad, out), TdaStatus::kInvalidInput);
  bad.settings.nu = 0.5;
  bad.geometry = nullptr;
  EXPECT_EQ(tda.solve(bad, out), TdaStatus::kInvalidInput);
  bad = in;
  bad.wrench(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(tda.solve(bad, out), TdaStatus::kInvalidInput);
  bad = in;
  bad.W.col(3) = bad.W.col(2);
  bad.W.col(5) = bad.W.col(2);
  bad.W.col(7) = bad.W.col(2);
  EXPECT_EQ(tda.solve(bad, out), TdaStatus::kSingularPose);
  EXPECT_FALSE(out.feasible);
}

}  // namespace
}  // namespace cdpr
