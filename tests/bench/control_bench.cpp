// ControlCycle per-cycle cost (median targets: PC3-SML with IGM II <= 5 us on ROMP; TC2-PD with
// SOTDA corners <= 25 us on ROWC).
// Run: control_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "cdpr/control/control_cycle.hpp"
#include "cdpr/test/test_cells.hpp"

namespace {
using namespace cdpr;

void cycle(benchmark::State& state, const char* name, Architecture a, ControllerKind c,
           KinematicModel model, std::optional<TdaSettings> tda = {}) {
  const CellModel& cell = test::cell(name);
  ControlCycleOptions options;
  options.architecture = a;
  options.controller = c;
  options.kinematic_model = model;
  options.tda = tda;
  ControlCycle control(cell, options);
  ControlInput in;
  in.setpoint_pose = cell.home;
  in.q = cell.home_motor_angles;
  in.measured_tensions = cell.calibration_tensions;
  in.payload = PayloadState{cell.platform.mass, Vec3::Zero(), true};
  control.reset(in);
  ControlOutput out;
  std::uint64_t k = 0;
  double failures = 0;
  for (auto _ : state) {
    // A slow vertical circle around home so the IGM and the TDA see a new pose every cycle.
    const double s = 2.0 * 3.141592653589793 * static_cast<double>(k++ % 5000) / 5000.0;  // 10 s period
    in.cycle = k;
    in.setpoint_pose.position = cell.home.position + 0.04 * Vec3(std::cos(s) - 1.0, 0.0, std::sin(s));
    const double v = 0.04 * 2.0 * 3.141592653589793 / 10.0;  // [m/s]
    in.setpoint_twist << -v * std::sin(s), 0, v * std::cos(s), 0, 0, 0;
    if (control.update(in, out) != ControlStatus::kOk) failures += 1;
    in.q = out.q_d;  // a plant that follows one cycle late
    in.qdot = out.qdot_d;
    benchmark::DoNotOptimize(out.tau);
  }
  state.counters["failures"] = failures;
}

TdaSettings sotda_corners(const CellModel& cell) {
  TdaSettings t = cell.control.tda;
  t.method = TdaMethod::kStiffnessOriented;
  t.selection = SotdaSelection::kCorners;
  return t;
}

void BM_Pc3SmlPulleysRomp(benchmark::State& s) {
  cycle(s, "romp", Architecture::kPC3, ControllerKind::kSML, KinematicModel::kPulleys);
}
void BM_Pc2PdPulleysRomp(benchmark::State& s) {
  cycle(s, "romp", Architecture::kPC2, ControllerKind::kPD, KinematicModel::kPulleys);
}
void BM_PcePdPulleysRomp(benchmark::State& s) {
  cycle(s, "romp", Architecture::kPCE, ControllerKind::kPD, KinematicModel::kPulleys);
}
void BM_Tc2PdSotdaCornersRowc(benchmark::State& s) {
  cycle(s, "rowc", Architecture::kTC2, ControllerKind::kPD, KinematicModel::kPoints,
        sotda_corners(test::cell("rowc")));
}
BENCHMARK(BM_Pc3SmlPulleysRomp);
BENCHMARK(BM_Pc2PdPulleysRomp);
BENCHMARK(BM_PcePdPulleysRomp);
BENCHMARK(BM_Tc2PdSotdaCornersRowc);

}  // namespace
