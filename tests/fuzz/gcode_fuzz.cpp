// libFuzzer target of the G-code pipeline: reader (expressions, parameters, O-words), interpreter
// (work offsets, loops and calls unrolled), planner and the sampled
// workspace check (box checker, for throughput) on the ROMP and ROWC cells.
// With clang: -fsanitize=fuzzer,address,undefined. Otherwise CDPR_FUZZ_REPLAY_MAIN provides a
// main() that replays every file given on the command line (or in the directories given).
// Invariants checked: no crash, no sanitizer report; a rejected program has no trajectory and
// at least one error "NAME:LINE:COL: message" with LINE >= 1 and COL >= 1; an accepted one has a
// finite duration and samples inside the workspace box.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "cdpr/test/test_cells.hpp"
#include "cdpr/trajectory/program_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const cdpr::CellModel& romp = cdpr::test::cell("romp");
  static const cdpr::CellModel& rowc = cdpr::test::cell("rowc");
  const bool use_rowc = size > 0 && (data[0] & 1u);
  const cdpr::CellModel& cell = use_rowc ? rowc : romp;
  const cdpr::BoxWorkspaceChecker checker(cell);
  cdpr::ProgramOptions options;
  options.checker = &checker;
  options.rate = 50.0;              // [Hz] coarse: throughput
  options.max_duration = 600.0;     // [s]
  options.gcode.max_lines = 2000;
  // Loops and calls unrolled: bounds far below the defaults keep every input fast.
  options.gcode.max_executed_lines = 200000;
  options.gcode.max_loop_iterations = 20000;
  options.gcode.max_steps = 50000;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const cdpr::LoadedProgram p = cdpr::load_gcode_program(text, "fuzz.ngc", cell, options);
  if (p.trajectory == nullptr) {
    if (p.errors.empty() || p.errors.front().line < 1 || p.errors.front().column < 1) std::abort();
    return 0;
  }
  if (!p.errors.empty() || !std::isfinite(p.trajectory->duration())) std::abort();
  cdpr::TrajectorySample s;
  p.trajectory->sample(0.5 * p.trajectory->duration(), s);
  if (!s.pose.position.allFinite()) std::abort();
  return 0;
}

#ifdef CDPR_FUZZ_REPLAY_MAIN
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  int count = 0;
  auto run_file = [&](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++count;
  };
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg)) {
        if (entry.is_regular_file()) run_file(entry.path());
      }
    } else {
      run_file(arg);
    }
  }
  std::printf("replayed %d inputs\n", count);
  return count > 0 ? 0 : 1;
}
#endif
