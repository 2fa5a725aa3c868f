// Self-calibration benchmarks: M2, 30 seed poses (+-10 deg orientations, identifiable), from the
// seed's initial guess. Analytic block Jacobian + Schur complement (the product's solver) against
// the same solver with a forward-difference Jacobian and with dense normal equations.
//   calibration_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <map>
#include <numbers>

#include "../unit/calibration/calibration_test_cell.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"
#include "cdpr/calibration/identifiability.hpp"
#include "cdpr/calibration/self_calibration.hpp"

namespace {

using namespace cdpr;
using namespace cdpr::calibration;

const SelfCalibrationData& seed_data(double orientation_deg) {
  static const CellModel cell = test::romp_cell();
  static std::map<double, SelfCalibrationData> cache;
  auto it = cache.find(orientation_deg);
  if (it == cache.end()) {
    CalibrationSimulationOptions so;
    so.model = CalibrationModel::kM2;
    so.orientation_amplitude = orientation_deg * std::numbers::pi / 180.0;
    so.encoder_noise = 1e-4;
    it = cache.emplace(orientation_deg, simulate_self_calibration(cell, so)).first;
  }
  return it->second;
}

void solve(benchmark::State& state, JacobianMethod jacobian, LinearSolver solver, double orientation) {
  static const CellModel cell = test::romp_cell();
  const SelfCalibrationData& data = seed_data(orientation);
  SelfCalibrationOptions options;
  options.model = CalibrationModel::kM2;
  options.jacobian = jacobian;
  options.linear_solver = solver;
  CalibrationProblem problem(cell, data, options.fixed, residual_options(cell, options));
  int iterations = 0;
  double residual = 0.0;
  for (auto _ : state) {
    const auto result = solve_self_calibration(problem, problem.initial_state(), options);
    iterations = result.iterations;
    residual = result.residual_norm;
    benchmark::DoNotOptimize(result.cost);
  }
  state.counters["iterations"] = iterations;
  state.counters["residual_mm"] = residual * 1e3;
}

void BM_M2Seed30_AnalyticSchur(benchmark::State& s) { solve(s, JacobianMethod::kAnalytic, LinearSolver::kSchurComplement, 10.0); }
void BM_M2Seed30_AnalyticDense(benchmark::State& s) { solve(s, JacobianMethod::kAnalytic, LinearSolver::kDense, 10.0); }
void BM_M2Seed30_FiniteDifferenceSchur(benchmark::State& s) { solve(s, JacobianMethod::kFiniteDifference, LinearSolver::kSchurComplement, 10.0); }
void BM_M2Seed30Level_AnalyticSchur(benchmark::State& s) { solve(s, JacobianMethod::kAnalytic, LinearSolver::kSchurComplement, 0.0); }

void BM_M2Seed30_IdentifiabilityAnalysis(benchmark::State& state) {
  static const CellModel cell = test::romp_cell();
  const SelfCalibrationData& data = seed_data(10.0);
  SelfCalibrationOptions options;
  CalibrationProblem problem(cell, data, options.fixed, residual_options(cell, options));
  const CalibrationState start = problem.initial_state();
  for (auto _ : state) {
    const auto report = analyse_identifiability(problem, start);
    benchmark::DoNotOptimize(report.rank);
  }
}

BENCHMARK(BM_M2Seed30_AnalyticSchur)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_M2Seed30_AnalyticDense)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_M2Seed30_FiniteDifferenceSchur)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_M2Seed30Level_AnalyticSchur)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_M2Seed30_IdentifiabilityAnalysis)->Unit(benchmark::kMillisecond);

}  // namespace
