// cdpr gcode: check or plan a motion program offline (docs/design/control.md "Trajectories").
//   cdpr gcode check FILE --cell CELL [--mass kg] [--start ...] [--json]
//   cdpr gcode plan FILE --cell CELL [--start x,y,z,roll,pitch,yaw] [--rate Hz] [--mass kg]
//                        [--json] [--samples PATH.csv]
// FILE is a G-code file, or the name of a built-in program (romp-test-trajectory, rowc-test-line,
// rowc-cleaning, romp-pick-place) when no such file exists. The start defaults to the cell's home
// pose; the workspace check uses the platform mass unless --mass gives the total mass on the
// cables, and the jet's reaction wrench while the jet is on.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>

#include "cdpr/trajectory/builtin_programs.hpp"
#include "cdpr/trajectory/program_loader.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct GcodeCliOptions {
  std::string file;
  std::string cell;
  std::string start;
  std::optional<double> rate;
  std::optional<double> mass;
  std::string samples;
  bool json = false;
};

LoadedProgram load_program(const GcodeCliOptions& o, const CellModel& cell) {
  ProgramOptions options;
  if (!o.start.empty()) options.start = parse_pose(o.start, "--start");
  if (o.rate) {
    if (!(*o.rate > 0.0) || *o.rate > 100000.0) {
      throw CommandFailure("--rate: " + std::to_string(*o.rate) + " Hz, expected in (0, 100000]", 2);
    }
    options.rate = *o.rate;
  }
  if (o.mass) {
    if (!(*o.mass > 0.0)) throw CommandFailure("--mass: expected > 0 kg", 2);
    options.payload = payload_with_mass(cell, *o.mass);
  }
  namespace fs = std::filesystem;
  if (!fs::exists(o.file) && builtin_program_text(o.file)) {
    return load_builtin_program(o.file, cell, options);
  }
  std::ifstream in(o.file, std::ios::binary);
  if (!in) {
    throw CommandFailure("cannot read program '" + o.file +
                             "' (not a file, nor a built-in program: romp-test-trajectory, "
                             "rowc-test-line, rowc-cleaning, romp-pick-place)",
                         2);
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return load_gcode_program(ss.str(), o.file, cell, options);
}

nlohmann::json errors_json(const LoadedProgram& p) {
  nlohmann::json list = nlohmann::json::array();
  for (const GcodeError& e : p.errors) {
    list.push_back({{"file", e.file}, {"line", e.line}, {"column", e.column},
                    {"message", e.message}, {"text", e.to_string()}});
  }
  return list;
}

void report_rejection(const LoadedProgram& p, bool json) {
  if (json) {
    print_json({{"ok", false}, {"errors", errors_json(p)}});
  }
  for (const GcodeError& e : p.errors) std::fprintf(stderr, "%s\n", e.to_string().c_str());
  throw CommandFailure("program rejected: " + std::to_string(p.errors.size()) + " error(s)", 1);
}

void write_samples(const Trajectory& tr, double rate, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw CommandFailure("--samples: cannot write '" + path + "'", 2);
  out << "t,x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,tool_axis,line,jet,magnets\n";
  TrajectoryCursor cursor(tr);
  TrajectorySample s;
  const auto n = static_cast<long>(std::ceil(tr.duration() * rate - 1e-9));
  char buf[512];
  for (long k = 0; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) / rate, tr.duration());
    (void)cursor.advance(t, s);
    const Vec3 rpy = rpy_from_rotation(s.pose.rotation) * (180.0 / std::numbers::pi);
    std::snprintf(buf, sizeof buf,
                  "%.4f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f,"
                  "%.6f,%d,%d,%u\n",
                  t, s.pose.position.x(), s.pose.position.y(), s.pose.position.z(), rpy.x(),
                  rpy.y(), rpy.z(), s.twist(0), s.twist(1), s.twist(2), s.twist(3), s.twist(4),
                  s.twist(5), s.acceleration(0), s.acceleration(1), s.acceleration(2), s.tool_axis,
                  s.line, s.io.jet ? 1 : 0, s.io.magnets);
    out << buf;
  }
}

void run_check(const GcodeCliOptions& o) {
  const CellModel cell = load_cell_argument(o.cell);
  const LoadedProgram p = load_program(o, cell);
  if (!p.ok()) report_rejection(p, o.json);
  if (o.json) {
    print_json({{"ok", true}, {"errors", nlohmann::json::array()},
                {"duration", p.trajectory->duration()}, {"line_count", p.trajectory->line_count}});
  } else {
    std::printf("%s: ok (%d lines, %.3f s)\n", o.file.c_str(), p.trajectory->line_count,
                p.trajectory->duration());
  }
}

void run_plan(const GcodeCliOptions& o) {
  const CellModel cell = load_cell_argument(o.cell);
  const LoadedProgram p = load_program(o, cell);
  if (!p.ok()) report_rejection(p, o.json);
  const Trajectory& tr = *p.trajectory;
  const double rate = o.rate.value_or(cell.control.rate > 0.0 ? cell.control.rate : 500.0);
  const TrajectoryStatistics st = trajectory_statistics(tr, rate);
  if (!o.samples.empty()) write_samples(tr, rate, o.samples);
  nlohmann::json events = nlohmann::json::array();
  for (const TrajectoryEvent& e : tr.events) {
    events.push_back({{"time", e.time}, {"line", e.line}, {"kind", to_string(e.kind)},
                      {"index", e.index}, {"output", e.output}});
  }
  if (o.json) {
    print_json({{"name", tr.name},
                {"duration", st.duration},
                {"max_speed", st.max_speed},
                {"max_acceleration", st.max_acceleration},
                {"max_jerk", st.max_jerk},
                {"max_angular_speed", st.max_angular_speed},
                {"max_tool_axis_speed", st.max_tool_speed},
                {"path_length", st.path_length},
                {"line_count", tr.line_count},
                {"rate", rate},
                {"start", pose_json(tr.start_pose)},
                {"events", events}});
    return;
  }
  std::printf("program       %s (%d lines)\n", tr.name.c_str(), tr.line_count);
  std::printf("duration      %.3f s\n", st.duration);
  std::printf("path length   %.4f m\n", st.path_length);
  std::printf("max speed     %.4f m/s\n", st.max_speed);
  std::printf("max accel.    %.4f m/s^2\n", st.max_acceleration);
  std::printf("max jerk      %.4f m/s^3\n", st.max_jerk);
  std::printf("max angular   %.4f deg/s\n", st.max_angular_speed * 180.0 / std::numbers::pi);
  std::printf("events        %zu\n", tr.events.size());
  for (const TrajectoryEvent& e : tr.events) {
    std::printf("  t = %9.3f s  line %5d  %s", e.time, e.line, to_string(e.kind));
    if (e.index >= 0) std::printf(" %d", e.index + 1);
    std::printf("\n");
  }
}

void add_common(CLI::App* sub, GcodeCliOptions& o) {
  sub->add_option("file", o.file, "G-code file or built-in program name")->required();
  sub->add_option("--cell", o.cell, "cell file or reference cell name (romp, rowc)")->required();
  sub->add_option("--start", o.start, "start pose x,y,z,roll,pitch,yaw [m, deg] (default: home)");
  sub->add_option("--mass", o.mass, "total mass on the cables for the workspace check [kg]");
  sub->add_option("--rate", o.rate, "sampling rate of the check and the statistics [Hz]");
  sub->add_flag("--json", o.json, "one JSON object on standard output");
}

void setup(CLI::App& cmd) {
  auto options = std::make_shared<GcodeCliOptions>();
  cmd.require_subcommand(1);
  CLI::App* check = cmd.add_subcommand("check", "Check a program completely (no motion)");
  add_common(check, *options);
  check->callback([options] { run_check(*options); });
  CLI::App* plan = cmd.add_subcommand("plan", "Plan a program: duration, extremes, events");
  add_common(plan, *options);
  plan->add_option("--samples", options->samples, "write the samples at --rate to this CSV file");
  plan->callback([options] { run_plan(*options); });
}

const CommandRegistration registration{"gcode", "Check or plan a G-code motion program", &setup};

}  // namespace
}  // namespace cdpr::tools
