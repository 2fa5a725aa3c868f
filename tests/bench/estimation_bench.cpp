// Forward kinematics (median targets: warm start <= 5 us, cold start <= 100 us) and the payload
// estimator cycle.
// Run: estimation_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "cdpr/estimation/forward_kinematics.hpp"
#include "cdpr/estimation/payload_estimator.hpp"
#include "cdpr/test/test_cells.hpp"

namespace {
using namespace cdpr;

struct Sample {
  Pose truth;
  Pose previous;  // the previous cycle's solution: 2 mm and 1 mrad away (1 m/s, 30 deg/s at 500 Hz)
  CableVector lengths;
};

std::vector<Sample> make_samples(const CellModel& cell, KinematicModel model) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Sample> out;
  CableGeometry g;
  g.reset(cell);
  for (int k = 0; k < 256; ++k) {
    Sample s;
    s.truth = test::random_pose(cell, rng, 0.2, 0.1);
    Vec6 d;
    d << Vec3(n(rng), n(rng), n(rng)).normalized() * 0.002,
        Vec3(n(rng), n(rng), n(rng)).normalized() * 0.001;
    s.previous = apply_increment(s.truth, d);
    (void)compute_cable_geometry(cell, model, s.truth, g);
    s.lengths = g.length;
    out.push_back(s);
  }
  return out;
}

void fk(benchmark::State& state, const char* name, bool warm) {
  const CellModel& cell = test::cell(name);
  ForwardKinematics solver(cell);
  const auto data = make_samples(cell, solver.options().model);
  ForwardKinematicsInput in;
  ForwardKinematicsOutput out;
  std::size_t k = 0;
  double failures = 0, iterations = 0;
  for (auto _ : state) {
    const Sample& s = data[k++ % data.size()];
    in.lengths = s.lengths;
    in.guess = warm ? s.previous : cell.home;
    if (solver.solve(in, out) != ForwardKinematicsStatus::kConverged) failures += 1;
    iterations += out.iterations;
    benchmark::DoNotOptimize(out.pose);
  }
  state.counters["failures"] = failures;
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_FkWarmStartRompPulleys(benchmark::State& s) { fk(s, "romp", true); }
void BM_FkColdStartRompPulleys(benchmark::State& s) { fk(s, "romp", false); }
void BM_FkWarmStartRowcPoints(benchmark::State& s) { fk(s, "rowc", true); }
void BM_FkColdStartRowcPoints(benchmark::State& s) { fk(s, "rowc", false); }
BENCHMARK(BM_FkWarmStartRompPulleys);
BENCHMARK(BM_FkColdStartRompPulleys);
BENCHMARK(BM_FkWarmStartRowcPoints);
BENCHMARK(BM_FkColdStartRowcPoints);

void BM_PayloadEstimatorRomp(benchmark::State& state) {
  const CellModel& cell = test::cell("romp");
  PayloadEstimator estimator(cell);
  PayloadInput in;
  in.pose = cell.home;
  in.measured_tensions = cell.calibration_tensions;
  PayloadOutput out;
  for (auto _ : state) {
    benchmark::DoNotOptimize(estimator.update(in, out));
  }
}
BENCHMARK(BM_PayloadEstimatorRomp);

}  // namespace
