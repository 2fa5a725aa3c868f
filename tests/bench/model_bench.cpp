// Benchmarks of the model library: IGM II + W, stiffness, inverse dynamics (ROMP cell).
#include <benchmark/benchmark.h>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cartesian_stiffness.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

Pose bench_pose() {
  return pose_from_xyz_rpy((Vec6() << 0.1, -0.4, 1.3, 0.05, -0.03, 0.08).finished());
}

void BM_IgmPulleysWithWrenchMatrix(benchmark::State& state) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  Pose pose = bench_pose();
  for (auto _ : state) {
    pose.position.x() += 1e-9;  // defeat caching across iterations
    benchmark::DoNotOptimize(compute_cable_geometry(cell, KinematicModel::kPulleys, pose, g));
    benchmark::DoNotOptimize(g.W.data());
  }
}
BENCHMARK(BM_IgmPulleysWithWrenchMatrix);

void BM_IgmPointsWithWrenchMatrix(benchmark::State& state) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  Pose pose = bench_pose();
  for (auto _ : state) {
    pose.position.x() += 1e-9;
    benchmark::DoNotOptimize(compute_cable_geometry(cell, KinematicModel::kPoints, pose, g));
    benchmark::DoNotOptimize(g.W.data());
  }
}
BENCHMARK(BM_IgmPointsWithWrenchMatrix);

void BM_CartesianStiffnessPulleys(benchmark::State& state) {
  const CellModel& cell = test::cell("romp");
  CableGeometry g;
  g.reset(cell);
  (void)compute_cable_geometry(cell, KinematicModel::kPulleys, bench_pose(), g);
  CartesianStiffness k;
  CableVector t = cell.calibration_tensions;
  for (auto _ : state) {
    t(0) += 1e-9;
    compute_cartesian_stiffness(cell, g, t, k);
    benchmark::DoNotOptimize(k.K.data());
  }
}
BENCHMARK(BM_CartesianStiffnessPulleys);

void BM_InverseDynamics(benchmark::State& state) {
  const CellModel& cell = test::cell("romp");
  PlatformDynamics d;
  const Pose pose = bench_pose();
  Twist v = Twist::Constant(0.1);
  const Twist a = Twist::Constant(0.2);
  for (auto _ : state) {
    v(0) += 1e-9;
    compute_platform_dynamics(cell.platform, pose, v, d);
    Wrench w = required_cable_wrench(d, a);
    benchmark::DoNotOptimize(w.data());
  }
}
BENCHMARK(BM_InverseDynamics);

}  // namespace
}  // namespace cdpr
