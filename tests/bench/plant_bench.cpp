// Benchmark of the plant simulator: one control period (all substeps) of Plant::step().
// The plant runs in a closed loop with a joint PD (cell gains) tracking a slow sinusoidal motion
// around an equilibrium, so that motors slide, the platform moves and every term is exercised.
#include <benchmark/benchmark.h>

#include <cmath>

#include "cdpr/plant/plant.hpp"
#include "cdpr/test/test_cells.hpp"

namespace cdpr {
namespace {

void run_plant_period(benchmark::State& state, const char* name, bool sensors_and_faults) {
  const CellModel& cell = test::cell(name);
  Plant plant(cell);
  const Pose pose = cell.home;
  CableGeometry g;
  g.reset(cell);
  if (compute_cable_geometry(cell, plant.physics_model(), pose, g) != GeometryStatus::kOk) {
    state.SkipWithError("IGM failed at home");
    return;
  }
  CableVector t;
  EquilibriumState eq;
  if (minimum_norm_tensions(g, pose, cell.platform, cell.calibration_tensions, t) !=
          EquilibriumStatus::kOk ||
      plant.equilibrium(pose, {}, t, eq) != EquilibriumStatus::kOk) {
    state.SkipWithError("no equilibrium at home");
    return;
  }
  plant.reset(initial_state(eq, {}, false));
  PlantInput in;
  in.enable = true;
  if (sensors_and_faults) {
    in.faults.sensor_noise_sigma(1) = 20.0;
    in.faults.push.active = true;
    in.faults.push.ramp_rate = 1.0;
    in.faults.push.max_force = 5.0;
  }
  PlantOutput out;
  out.q = eq.motor_angles;
  const double kp = cell.control.pd.kp > 0.0 ? cell.control.pd.kp : 10.0;
  const double kd = cell.control.pd.kd > 0.0 ? cell.control.pd.kd : 1.0;
  std::uint64_t k = 0;
  for (auto _ : state) {
    const double phase = 2.0 * 3.14159265358979 * 0.5 * plant.time();
    for (int i = 0; i < kCableCount; ++i) {
      const double q_ref = eq.motor_angles(i) + 5.0 * std::sin(phase + i);
      in.torque(i) = eq.holding_torque(i) - kp * (out.q(i) - q_ref) - kd * out.qdot(i);
    }
    benchmark::DoNotOptimize(plant.step(in, out));
    benchmark::DoNotOptimize(out.truth.pose.position.data());
    if (++k % 50000 == 0) {  // keep the run bounded: restart from the equilibrium
      plant.reset(initial_state(eq, {}, false));
    }
  }
  state.counters["substeps"] = cell.simulation.substeps;
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * plant.period(), benchmark::Counter::kIsRate);
}

void BM_PlantStepRomp(benchmark::State& state) { run_plant_period(state, "romp", false); }
void BM_PlantStepRompSensorFaults(benchmark::State& state) { run_plant_period(state, "romp", true); }
void BM_PlantStepRowc(benchmark::State& state) { run_plant_period(state, "rowc", false); }
BENCHMARK(BM_PlantStepRomp)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStepRompSensorFaults)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStepRowc)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cdpr
