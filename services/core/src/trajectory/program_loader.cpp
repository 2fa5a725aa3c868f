#include "cdpr/trajectory/program_loader.hpp"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3 (GCC bug 105329).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <cstdio>

namespace cdpr {
namespace {

std::string fmt(double value, const char* spec = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, spec, value);
  return buf;
}

std::string cable_list(std::uint32_t mask) {
  std::string s;
  for (int i = 0; i < kCableCount; ++i) {
    if (mask & (1u << i)) s += (s.empty() ? "" : " ") + std::to_string(i + 1);
  }
  return s;
}

}  // namespace

std::vector<GcodeError> check_planned_trajectory(const Trajectory& trajectory,
                                                 std::string_view name, const CellModel& cell,
                                                 const ProgramOptions& options,
                                                 const GcodeProgram* program) {
  std::vector<GcodeError> errors;
  if (trajectory.duration() > options.max_duration) {
    errors.push_back({std::string(name), trajectory.line_count, 1,
                      "planned duration " + fmt(trajectory.duration()) + " s exceeds " +
                          fmt(options.max_duration) + " s"});
    return errors;
  }
  TensionWorkspaceChecker::Options topt;
  topt.payload = options.payload;
  topt.dynamic = options.dynamic_check;
  const TensionWorkspaceChecker default_checker(cell, topt);
  const WorkspaceChecker& checker = options.checker ? *options.checker : default_checker;
  const double rate = options.rate > 0.0 ? options.rate : cell.control.rate;
  const auto failure = check_trajectory(trajectory, checker, rate > 0.0 ? rate : 500.0, &cell);
  if (!failure) return errors;
  const TrajectorySample& s = failure->sample;
  int line = s.line;
  int column = 1;
  std::string word = "motion";
  if (program != nullptr) {
    for (std::size_t i = 0; i < program->steps.size(); ++i) {
      if (program->steps[i].kind == StepKind::kMotion && program->steps[i].line == line) {
        column = program->sources[i].column;
        word = program->sources[i].word;
        break;
      }
    }
  }
  const Vec3& p = s.pose.position;
  std::string msg = word + ": pose (" + fmt(p.x(), "%.4f") + ", " + fmt(p.y(), "%.4f") + ", " +
                    fmt(p.z(), "%.4f") + ") m at t = " + fmt(failure->time, "%.3f") +
                    " s is outside the feasible workspace: " + to_string(failure->check.status);
  if (failure->check.status == PoseCheckStatus::kInfeasibleTension) {
    const double mass = (options.payload ? options.payload->mass : cell.platform.mass) + failure->carried_mass;
    msg += " in [" + fmt(cell.tension.distribution_min()) + ", " + fmt(cell.tension.distribution_max()) + "] N for " +
           fmt(mass) + " kg" + (s.io.jet ? " with the water jet on" : "");
    if (failure->check.blocking_cables) msg += " (cables " + cable_list(failure->check.blocking_cables) + ")";
  }
  errors.push_back({std::string(name), line, column, msg});
  return errors;
}

LoadedProgram load_gcode_program(std::string_view text, std::string_view name,
                                 const CellModel& cell, const ProgramOptions& options) {
  LoadedProgram result;
  GcodeProgram program;
  const Pose start = options.start.value_or(cell.home);
  result.errors = interpret_gcode(text, name, cell, start, options.start_tool, options.gcode, program);
  if (!result.errors.empty()) return result;
  auto trajectory = std::make_shared<Trajectory>();
  trajectory->name = std::string(name);
  trajectory->line_count = program.line_count;
  trajectory->work_frames = program.frames;
  const PlanReport report = plan_motion(program.steps, start, options.start_tool, IoState{}, *trajectory);
  if (report.status != PlanStatus::kOk) {
    const StepSource& src = program.sources[static_cast<std::size_t>(std::max(report.failing_step, 0))];
    result.errors.push_back({std::string(name), src.line, src.column,
                             src.word + ": " + to_string(report.status)});
    return result;
  }
  result.errors = check_planned_trajectory(*trajectory, name, cell, options, &program);
  if (result.errors.empty()) result.trajectory = std::move(trajectory);
  return result;
}

}  // namespace cdpr
