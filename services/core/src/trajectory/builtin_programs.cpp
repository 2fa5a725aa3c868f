#include "cdpr/trajectory/builtin_programs.hpp"

#include <array>
#include <cmath>

#include "builtin_program_texts.hpp"

namespace cdpr {
namespace {

constexpr std::array<std::string_view, 4> kNames = {"romp-test-trajectory", "rowc-test-line",
                                                    "rowc-cleaning", "romp-pick-place"};

}  // namespace

std::span<const std::string_view> builtin_program_names() { return kNames; }

std::optional<std::string_view> builtin_program_text(std::string_view name) {
  if (name == kNames[0]) return detail::kRompTestTrajectory;
  if (name == kNames[1]) return detail::kRowcTestLine;
  if (name == kNames[2]) return detail::kRowcCleaning;
  if (name == kNames[3]) return detail::kRompPickPlace;
  return std::nullopt;
}

std::vector<PlanStep> romp_test_trajectory_steps(const CellModel& cell, const Pose& start) {
  const Vec3 A(-0.3, -1.4, 1.0);
  const Vec3 B = A + Vec3(0.0, 0.0, 0.2);
  const Vec3 C = B + Vec3(0.3, 1.4, 0.3);
  const Vec3 D = C + Vec3(0.3, 1.4, -0.3);
  const Vec3 E = D - Vec3(0.0, 0.0, 0.2);
  const Mat3 R = Mat3::Identity();
  const AngularScale scale = AngularScale::from_limits(cell.motion, cell.tool_axis.speed_limit);
  const PathLimits limits{cell.motion.linear_speed, cell.motion.linear_acceleration,
                          cell.motion.linear_jerk};
  Vec3 center;
  Vec3 normal;
  if (!circle_through(B, C, D, center, normal)) return {};
  auto sweep = [&](const Vec3& p, const Vec3& q, const Vec3& n) {
    const Vec3 u = p - center;
    const Vec3 v = q - center;
    return std::atan2(n.dot(u.cross(v)), u.dot(v));
  };
  std::vector<PlanStep> steps;
  int line = 0;
  auto motion = [&](const PathSegment& seg, std::optional<double> duration, PathLimits lim) {
    PlanStep st;
    st.kind = StepKind::kMotion;
    st.line = ++line;
    st.segment = seg;
    st.limits = lim;
    st.blend_tolerance = 0.0;
    st.duration = duration;
    steps.push_back(st);
  };
  if ((start.position - A).norm() > 1e-3 || rotation_log(start.rotation).norm() > 1e-6) {
    PathLimits approach = limits;
    approach.speed = std::min(0.25, limits.speed);
    motion(make_line(start.position, A, start.rotation, R, 0.0, 0.0, scale), std::nullopt, approach);
    PlanStep dwell;
    dwell.kind = StepKind::kDwell;
    dwell.line = line;
    dwell.dwell = 1.0;
    steps.push_back(dwell);
  }
  const double s_bc = sweep(B, C, normal);
  const double s_cd = sweep(C, D, normal);
  motion(make_line(A, B, R, R, 0.0, 0.0, scale), 4.0, limits);
  motion(make_arc(B, C, center, normal, s_bc, R, R, 0.0, 0.0, scale), 11.0, limits);
  motion(make_arc(C, D, center, normal, s_cd, R, R, 0.0, 0.0, scale), 11.0, limits);
  motion(make_line(D, E, R, R, 0.0, 0.0, scale), 4.0, limits);
  motion(make_line(E, D, R, R, 0.0, 0.0, scale), 4.0, limits);
  motion(make_arc(D, C, center, -normal, s_cd, R, R, 0.0, 0.0, scale), 11.0, limits);
  motion(make_arc(C, B, center, -normal, s_bc, R, R, 0.0, 0.0, scale), 11.0, limits);
  motion(make_line(B, A, R, R, 0.0, 0.0, scale), 4.0, limits);
  PlanStep end;
  end.kind = StepKind::kEvent;
  end.line = line;
  end.event = EventKind::kProgramEnd;
  steps.push_back(end);
  return steps;
}

LoadedProgram load_builtin_program(std::string_view name, const CellModel& cell,
                                   const ProgramOptions& options) {
  LoadedProgram result;
  const auto text = builtin_program_text(name);
  if (!text) {
    result.errors.push_back({std::string(name), 1, 1, "unknown built-in program"});
    return result;
  }
  if (name != kNames[0]) return load_gcode_program(*text, name, cell, options);
  const Pose start = options.start.value_or(cell.home);
  const std::vector<PlanStep> steps = romp_test_trajectory_steps(cell, start);
  auto trajectory = std::make_shared<Trajectory>();
  trajectory->name = std::string(name);
  trajectory->line_count = steps.empty() ? 0 : steps.back().line;
  const PlanReport report = plan_motion(steps, start, options.start_tool, IoState{}, *trajectory);
  if (steps.empty() || report.status != PlanStatus::kOk) {
    const int line = report.failing_step >= 0 ? steps[static_cast<std::size_t>(report.failing_step)].line : 1;
    result.errors.push_back({std::string(name), line, 1, to_string(report.status)});
    return result;
  }
  result.errors = check_planned_trajectory(*trajectory, name, cell, options, nullptr);
  if (result.errors.empty()) result.trajectory = std::move(trajectory);
  return result;
}

}  // namespace cdpr
