// Benchmarks of the tda area on ROWC along the test path (docs/design/cells.md "Test trajectories"), the real-time cases of TC2.
// Run: tda_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/tda/tension_distributor.hpp"
#include "cdpr/tda/wrench_feasibility.hpp"
#include "cdpr/tda/wrench_feasible_workspace.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

struct Fixture {
  CableGeometry geometry;
  TdaInput input;
  Fixture(TdaMethod method, SotdaSelection selection = SotdaSelection::kCorners) {
    const CellModel& cell = test::cell("rowc");
    geometry.reset(cell);
    Pose pose;
    pose.position = Vec3(1.3, 0.35, 0.59);
    (void)compute_cable_geometry(cell, cell.kinematic_model, pose, geometry);
    Wrench jet = Wrench::Zero();
    jet(1) = 30.0;
    input = make_tda_input(cell, geometry, static_cable_wrench(cell.platform, pose, jet));
    input.settings.method = method;
    input.settings.selection = selection;
    input.settings.grid_resolution = 100;
    input.settings.nu = 0.9;
    input.settings.probe_wrench = jet;
    if (method != TdaMethod::kStiffnessOriented) {
      input.cell = nullptr;  // tensions only, no displacement screw
      input.geometry = nullptr;
    }
  }
};

void run_solver(benchmark::State& state, TdaMethod method,
                SotdaSelection selection = SotdaSelection::kCorners) {
  Fixture f(method, selection);
  TensionDistributor tda;
  TdaResult out;
  for (auto _ : state) {
    const TdaStatus s = tda.solve(f.input, out);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.tensions.data());
  }
  state.SetLabel(to_string(out.status));
}

void BM_PseudoInverse(benchmark::State& s) { run_solver(s, TdaMethod::kPseudoInverse); }
void BM_ClosedForm(benchmark::State& s) { run_solver(s, TdaMethod::kClosedForm); }
void BM_ClosedFormImproved(benchmark::State& s) { run_solver(s, TdaMethod::kClosedFormImproved); }
void BM_PolygonBarycenter(benchmark::State& s) { run_solver(s, TdaMethod::kBarycenter); }
void BM_SotdaCorners(benchmark::State& s) { run_solver(s, TdaMethod::kStiffnessOriented); }
void BM_SotdaGrid100(benchmark::State& s) {
  run_solver(s, TdaMethod::kStiffnessOriented, SotdaSelection::kGrid);
}

// The closed form alone (no null-space decomposition), as a controller without polygon would use.
void BM_ClosedFormFunction(benchmark::State& state) {
  Fixture f(TdaMethod::kClosedForm);
  CableVector t;
  std::uint32_t saturated = 0;
  for (auto _ : state) {
    const bool ok = closed_form_distribution(f.input.W, f.input.wrench, f.input.t_min,
                                             f.input.t_max, false, t, saturated);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(t.data());
  }
}

void BM_Feasibility(benchmark::State& state) {
  Fixture f(TdaMethod::kBarycenter);
  FeasibilityResult r;
  const std::uint32_t mask = state.range(0) == 0 ? kAllCables : without_cable(1);
  for (auto _ : state) {
    const FeasibilityStatus s =
        check_wrench_feasibility(f.input.W, f.input.wrench, f.input.t_min, f.input.t_max, r, mask);
    benchmark::DoNotOptimize(s);
  }
}

BENCHMARK(BM_PseudoInverse);
BENCHMARK(BM_ClosedForm);
BENCHMARK(BM_ClosedFormImproved);
BENCHMARK(BM_ClosedFormFunction);
BENCHMARK(BM_PolygonBarycenter);
BENCHMARK(BM_SotdaCorners);
BENCHMARK(BM_SotdaGrid100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Feasibility)->Arg(0)->Arg(1);

}  // namespace
}  // namespace cdpr
