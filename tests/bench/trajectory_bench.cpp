// Benchmarks of the trajectory area:
//  - parse + plan + workspace check (tension feasibility at 500 Hz) of a 10 000-line program of
//    short segments on ROMP (target <= 1 s);
//  - interpretation alone of 100 000 lines, literal and as a loop with parameters;
//  - s-curve sampling (target <= 50 ns per sample);
//  - sampling a planned trajectory with the cursor (the service's per-cycle call).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/gcode_interpreter.hpp"
#include "cdpr/trajectory/program_loader.hpp"
#include "cdpr/trajectory/s_curve.hpp"

namespace {

// 10 000 lines of 1 mm segments (CAM-like output): runs of 500 collinear 1 mm segments along x,
// joined by 20 mm steps along y (90 deg corners blended within 0.5 mm), at 0.1 m/s: about 10 m
// and 120 s of motion, i.e. ~60 000 tension-feasibility checks at 500 Hz.
std::string ten_thousand_lines() {
  std::string text = "G21 G90 G64 P0.5 F6000\nG1 X-250 Y-1000 Z1500\n";
  double x = -250.0;
  double y = -1000.0;
  double dx = 1.0;
  int run = 0;
  for (int i = 2; i < 10000; ++i) {
    if (run == 500) {
      y += 20.0;
      dx = -dx;
      run = 0;
    } else {
      x += dx;
      ++run;
    }
    text += "G1 X" + std::to_string(x) + " Y" + std::to_string(y) + "\n";
  }
  return text;
}

// Parse + plan + workspace check of `text` on ROMP per iteration; the program's duration [s].
void parse_plan_check(benchmark::State& state, const std::string& text) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  double duration = 0.0;
  for (auto _ : state) {
    const cdpr::LoadedProgram p = cdpr::load_gcode_program(text, "bench.ngc", cell);
    if (!p.ok()) {
      state.SkipWithError(p.errors.front().to_string().c_str());
      return;
    }
    duration = p.trajectory->duration();
    benchmark::DoNotOptimize(duration);
  }
  state.counters["program_s"] = duration;
}

void BM_ParsePlanCheck10kLines(benchmark::State& state) { parse_plan_check(state, ten_thousand_lines()); }
BENCHMARK(BM_ParsePlanCheck10kLines)->Unit(benchmark::kMillisecond);

// 10 000 lines of 1 mm chords of curves (CAM output of a contour): circles of 200 mm radius in the
// x-y plane, 1257 chords each, one after another along x; in G64 P0.1 each circle is run as arcs.
std::string ten_thousand_chords() {
  std::string text = "G21 G90 G64 P0.1 F6000\nG1 X-400 Y-300 Z1500\n";
  const int per_circle = 1257;
  char line[64];
  for (int i = 2; i < 10000; ++i) {
    const int k = (i - 2) % per_circle + 1;
    const int circle = (i - 2) / per_circle;
    const double th = 2.0 * 3.141592653589793 * k / per_circle;
    const double cx = -400.0 + 100.0 * circle;
    std::snprintf(line, sizeof line, "G1 X%.4f Y%.4f\n", cx + 200.0 * std::sin(th), -100.0 - 200.0 * std::cos(th));
    text += line;
  }
  return text;
}

void BM_ParsePlanCheck10kChords(benchmark::State& state) { parse_plan_check(state, ten_thousand_chords()); }
BENCHMARK(BM_ParsePlanCheck10kChords)->Unit(benchmark::kMillisecond);

// Interpretation alone (no plan, no check): 100 000 literal lines, and the same moves as a loop of
// parameters and expressions (o-word while, 100 000 passes of five lines each).
void interpret(benchmark::State& state, const std::string& text) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  std::size_t steps = 0;
  for (auto _ : state) {
    cdpr::GcodeProgram program;
    const auto errors = cdpr::interpret_gcode(text, "bench.ngc", cell, cell.home, 0.0, cdpr::GcodeOptions{}, program);
    if (!errors.empty()) {
      state.SkipWithError(errors.front().to_string().c_str());
      return;
    }
    steps = program.steps.size();
    benchmark::DoNotOptimize(steps);
  }
  state.counters["steps"] = static_cast<double>(steps);
}

void BM_Interpret100kLines(benchmark::State& state) {
  std::string text = "G21 G90 G64 P0.5 F6000\n";
  for (int i = 0; i < 100000; ++i) text += (i % 2 == 0) ? "G1 X1 Y-120\n" : "G1 X0 Y-120\n";
  interpret(state, text);
}
BENCHMARK(BM_Interpret100kLines)->Unit(benchmark::kMillisecond);

void BM_Interpret100kLoopPasses(benchmark::State& state) {
  interpret(state,
            "G21 G90 G64 P0.5 F6000\n#<i> = 0\no1 while [#<i> LT 100000]\n"
            "G1 X[#<i> MOD 2] Y-120\n#<i> = [#<i> + 1]\no1 endwhile\n");
}
BENCHMARK(BM_Interpret100kLoopPasses)->Unit(benchmark::kMillisecond);

void BM_SCurveSample(benchmark::State& state) {
  cdpr::SCurveInput in;
  in.p1 = 2.0;
  in.v_max = 1.0;
  in.a_max = 0.5;
  in.j_max = 1.0;
  cdpr::SCurveProfile profile;
  (void)cdpr::plan_s_curve(in, profile);
  double t = 0.0;
  const double dt = profile.duration / 997.0;
  for (auto _ : state) {
    const cdpr::SCurveState s = profile.sample(t);
    benchmark::DoNotOptimize(s);
    t += dt;
    if (t > profile.duration) t = 0.0;
  }
}
BENCHMARK(BM_SCurveSample);

void BM_SCurvePlan(benchmark::State& state) {
  cdpr::SCurveInput in;
  in.p1 = 1.3;
  in.v0 = 0.2;
  in.v1 = 0.1;
  in.v_max = 1.0;
  in.a_max = 0.5;
  in.j_max = 1.0;
  cdpr::SCurveProfile profile;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cdpr::plan_s_curve(in, profile));
  }
}
BENCHMARK(BM_SCurvePlan);

void BM_TrajectoryCursorCycle(benchmark::State& state) {
  const cdpr::CellModel& cell = cdpr::test::cell("romp");
  const cdpr::LoadedProgram p = cdpr::load_gcode_program(ten_thousand_lines(), "bench.ngc", cell);
  cdpr::TrajectoryCursor cursor(*p.trajectory);
  cdpr::TrajectorySample s;
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cursor.advance(t, s));
    t += 0.002;
    if (t > p.trajectory->duration()) {
      t = 0.0;
      cursor.reset();
    }
  }
}
BENCHMARK(BM_TrajectoryCursorCycle);

}  // namespace
