// cdpr calibrate: self-calibration (self, simulate), friction identification (friction) and the
// guided manual home-pose calibration (manual: against the running cell over DDS,
// manual_calibration_live.hpp; --simulate runs the procedure against a simulated cell at home).
// File formats: calibration_json.hpp.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <random>

#include "calibration_json.hpp"
#include "cdpr/calibration/calibration_simulation.hpp"
#include "cdpr/calibration/identifiability.hpp"
#include "cdpr/calibration/manual_calibration.hpp"
#include "cdpr/calibration/self_calibration.hpp"
#include "cdpr/runtime/config/calibration_file.hpp"
#include "cli_support.hpp"
#include "live_cell.hpp"
#include "command_registry.hpp"
#include "manual_calibration_live.hpp"

namespace cdpr::tools {
namespace {

using calibration_json::cat;
using calibration_json::json;
namespace cal = cdpr::calibration;
constexpr double kDeg = std::numbers::pi / 180.0;

cal::CalibrationModel model_option(const std::string& text) {
  try {
    return cal::parse_calibration_model(text, "--model");
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(e.what(), 2);
  }
}

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json report_json(const cal::IdentifiabilityReport& r) {
  json directions = json::array();
  for (const auto& d : r.directions) {
    json components = json::object();
    for (const auto& [name, value] : d.components) components[name] = value;
    directions.push_back({{"singular_value", d.singular_value},
                          {"relative", d.relative},
                          {"null_space", d.null_space},
                          {"combination", d.text},
                          {"components", components}});
  }
  return {{"rank", r.rank},
          {"parameter_count", r.parameter_count},
          {"residual_count", r.residual_count},
          {"condition_number", finite_or_null(r.condition_number)},
          {"rigid_body_freedoms_removed", r.rigid_body_freedoms_removed},
          {"identifiable", r.identifiable},
          {"max_predicted_exit_point_std", finite_or_null(r.max_predicted_exit_std)},
          {"max_predicted_initial_length_std", finite_or_null(r.max_predicted_length_std)},
          {"unused_parameters", r.unused_parameters},
          {"non_identifiable_directions", directions},
          {"warnings", r.warnings},
          {"recommendations", r.recommendations}};
}

void print_report(const char* title, const cal::IdentifiabilityReport& r) {
  std::printf("%s: rank %d of %d parameters, condition number %.3g, %s\n", title, r.rank,
              r.parameter_count, r.condition_number, r.identifiable ? "identifiable" : "NOT IDENTIFIABLE");
  for (const auto& d : r.directions) {
    std::printf("  %s direction (sigma/sigma_1 = %.2e): %s\n", d.null_space ? "null" : "weak",
                d.relative, d.text.c_str());
  }
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  for (const auto& w : r.recommendations) std::printf("  recommendation: %s\n", w.c_str());
}

// ---------------------------------------------------------------------------------------------
// calibrate self
struct SelfArgs {
  std::string cell, data, model = "m2", fixed;
  bool use_tensions = false, estimate_mass = false, json_output = false;
  double encoder_sigma = 1e-4;
};

void run_self(const SelfArgs& args) {
  const CellModel cell = load_cell_argument(args.cell);
  cal::SelfCalibrationData data = calibration_json::read_data(calibration_json::read_json_file(args.data));
  cal::SelfCalibrationOptions options;
  options.model = model_option(args.model);
  if (!args.fixed.empty()) {
    try {
      data.fixed = cal::parse_exit_coordinates(args.fixed, "--fixed");
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(e.what(), 2);
    }
  }
  options.fixed = data.fixed;
  options.use_tensions = args.use_tensions;
  options.estimate_mass = args.estimate_mass;
  options.length_sigma = args.encoder_sigma;
  try {
    cal::validate(data, options.model, options.use_tensions, options.estimate_mass);
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(cat(args.data, ": ", e.what()), 1);
  }
  cal::CalibrationProblem problem(cell, data, options.fixed, cal::residual_options(cell, options));
  const cal::CalibrationState start = problem.initial_state();
  const cal::IdentifiabilityReport before = cal::analyse_identifiability(problem, start);
  const auto t0 = std::chrono::steady_clock::now();
  const cal::SelfCalibrationResult result = cal::solve_self_calibration(problem, start, options);
  const double solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const cal::IdentifiabilityReport after = cal::analyse_identifiability(problem, result.estimate);
  const auto& g = result.estimate.geometry;
  const auto& u = after.uncertainty;

  json out = report_json(after);
  out["model"] = cal::to_string(options.model);
  out["exit_points"] = calibration_json::points_json(g.exit_points);
  out["initial_lengths"] = vector_json(g.initial_lengths);
  json poses = json::array();
  for (const auto& p : g.poses) poses.push_back(pose_json(p));
  out["poses"] = poses;
  out["residual_norm"] = result.residual_norm;
  out["rms_residual"] = result.rms_length_residual;
  out["iterations"] = result.iterations;
  out["termination"] = cal::to_string(result.termination);
  out["solve_time_ms"] = solve_ms;
  out["singular_values"] = vector_json(after.singular_values);
  out["variance_factor"] = finite_or_null(u.variance_factor);
  out["degrees_of_freedom"] = u.degrees_of_freedom;
  json exit_std = json::array();
  for (int i = 0; i < kCableCount; ++i) {
    exit_std.push_back({finite_or_null(u.exit_point_std(0, i)), finite_or_null(u.exit_point_std(1, i)),
                        finite_or_null(u.exit_point_std(2, i))});
  }
  json length_std = json::array();
  for (int i = 0; i < kCableCount; ++i) length_std.push_back(finite_or_null(u.initial_length_std(i)));
  json pose_std = json::array();
  for (const auto& s : u.pose_std) {
    json row = json::array();
    for (int k = 0; k < 6; ++k) row.push_back(finite_or_null(k < 3 ? s(k) : s(k) / kDeg));
    pose_std.push_back(row);
  }
  out["standard_deviations"] = {{"exit_points", exit_std}, {"initial_lengths", length_std}, {"poses", pose_std}};
  if (options.estimate_mass) {
    out["platform_mass"] = result.estimate.mass;
    out["platform_first_moment"] = vector_json(result.estimate.first_moment_platform);
  }
  out["before"] = report_json(before);
  bool level_guess = true;
  for (const auto& p : start.geometry.poses) {
    level_guess = level_guess && p.rotation.isApprox(start.geometry.poses.front().rotation, 1e-12);
  }
  const char* level_note =
      "every guessed pose has the same orientation: rotating all poses and moving the exit points by "
      "(Q - I) b_i is then an exact symmetry of the Jacobian at the guess whatever the data; the "
      "verdict at the solution is the one that counts";
  if (level_guess) out["before"]["note"] = level_note;
  if (data.truth) {
    const auto e = cal::geometry_errors(g, *data.truth);
    out["errors"] = {{"exit_points", vector_json(e.exit_point_error)},
                     {"max_exit_point", e.max_exit_point_error},
                     {"initial_lengths", vector_json(e.initial_length_error)},
                     {"max_initial_length", e.max_initial_length_error},
                     {"max_pose_position", e.max_pose_position_error},
                     {"max_pose_orientation_deg", e.max_pose_orientation_error / kDeg}};
  }
  if (args.json_output) {
    print_json(out);
    return;
  }
  std::printf("self-calibration, model %s, %zu poses, %d parameters, fixed %s\n", cal::to_string(options.model),
              data.poses.size(), after.parameter_count, args.fixed.empty() ? "(from the data file)" : args.fixed.c_str());
  print_report("before (initial guess)", before);
  if (level_guess) std::printf("  note: %s\n", level_note);
  std::printf("solved: %d iterations (%s), %.1f ms, residual norm %.3g m (rms %.3g m)\n", result.iterations,
              cal::to_string(result.termination), solve_ms, result.residual_norm, result.rms_length_residual);
  print_report("at the solution", after);
  for (int i = 0; i < kCableCount; ++i) {
    std::printf("  A%d = (%8.4f, %8.4f, %8.4f) m  +- (%.2g, %.2g, %.2g) mm   L%d = %.4f m +- %.2g mm\n", i + 1,
                g.exit_points(0, i), g.exit_points(1, i), g.exit_points(2, i), u.exit_point_std(0, i) * 1e3,
                u.exit_point_std(1, i) * 1e3, u.exit_point_std(2, i) * 1e3, i + 1, g.initial_lengths(i),
                u.initial_length_std(i) * 1e3);
  }
  if (data.truth) {
    const auto e = cal::geometry_errors(g, *data.truth);
    std::printf("errors against the truth: exit points max %.3g mm, initial lengths max %.3g mm, poses max %.3g mm\n",
                e.max_exit_point_error * 1e3, e.max_initial_length_error * 1e3, e.max_pose_position_error * 1e3);
  }
  if (!after.identifiable) {
    std::printf("WARNING: the data cannot determine the geometry; this result must not be used.\n");
  }
}

// ---------------------------------------------------------------------------------------------
// calibrate simulate
struct SimulateArgs {
  std::string cell, model = "m2", poses = "seed", out, fixed;
  double orientation_deg = 0.0, noise_encoder = 0.0, noise_tension = 0.0;
  unsigned seed = 1;
  bool json_output = false;
};

void run_simulate(const SimulateArgs& args) {
  const CellModel cell = load_cell_argument(args.cell);
  cal::CalibrationSimulationOptions options;
  options.model = model_option(args.model);
  if (args.poses == "seed") {
    options.pose_set = cal::PoseSet::kSeed;
  } else if (args.poses.rfind("random:", 0) == 0) {
    options.pose_set = cal::PoseSet::kRandom;
    try {
      std::size_t used = 0;
      options.random_pose_count = std::stoi(args.poses.substr(7), &used);
      if (used != args.poses.size() - 7 || options.random_pose_count < 1) throw std::invalid_argument("");
    } catch (const std::logic_error&) {
      throw CommandFailure(cat("--poses: '", args.poses, "', expected seed or random:N with N >= 1"), 2);
    }
  } else {
    throw CommandFailure(cat("--poses: '", args.poses, "', expected seed or random:N"), 2);
  }
  if (args.orientation_deg < 0 || args.noise_encoder < 0 || args.noise_tension < 0) {
    throw CommandFailure("--orientation-deg, --noise-encoder and --noise-tension must be >= 0", 2);
  }
  options.orientation_amplitude = args.orientation_deg * kDeg;
  options.encoder_noise = args.noise_encoder;
  options.tension_noise = args.noise_tension;
  options.seed = args.seed;
  if (!args.fixed.empty()) {
    try {
      options.fixed = cal::parse_exit_coordinates(args.fixed, "--fixed");
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(e.what(), 2);
    }
  }
  if (cell.name != "romp") {
    // The seed's A_0 is ROMP's: elsewhere start 0.1 m off the truth on every free coordinate.
    CablePoints guess = cell.exit_points;
    guess.array() += 0.1;
    options.initial_exit_points = guess;
  }
  cal::SelfCalibrationData data;
  try {
    data = cal::simulate_self_calibration(cell, options);
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(e.what(), 1);
  }
  std::ofstream file(args.out);
  if (!file) throw CommandFailure(cat("--out: cannot write '", args.out, "'"), 1);
  file << calibration_json::data_json(data).dump(1) << "\n";
  if (!file) throw CommandFailure(cat("--out: cannot write '", args.out, "'"), 1);
  if (args.json_output) {
    print_json({{"out", args.out}, {"model", cal::to_string(options.model)}, {"pose_count", data.poses.size()},
                {"orientation_deg", args.orientation_deg}, {"noise_encoder", args.noise_encoder},
                {"noise_tension", args.noise_tension}, {"seed", args.seed}});
  } else {
    std::printf("wrote %s: model %s, %zu poses, orientations +-%.1f deg, encoder noise %.3g m, tension noise %.3g N\n",
                args.out.c_str(), cal::to_string(options.model), data.poses.size(), args.orientation_deg,
                args.noise_encoder, args.noise_tension);
  }
}

// ---------------------------------------------------------------------------------------------
// calibrate friction
struct FrictionArgs {
  std::string cell, data, out;
  bool fit_offset = false, json_output = false;
};

std::string now_iso8601() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

runtime::CellCalibration existing_or_new(const std::string& path, const CellModel& cell) {
  if (std::filesystem::exists(path)) return runtime::read_calibration(path);
  runtime::CellCalibration c;
  c.cell = cell.name;
  return c;
}

void run_friction(const FrictionArgs& args) {
  const CellModel cell = load_cell_argument(args.cell);
  const auto sweeps = calibration_json::read_friction(args.data);
  cal::FrictionFitOptions fo;
  fo.fit_offset = args.fit_offset;
  json motors = json::array();
  CableVector fc = CableVector::Zero(), fv = CableVector::Zero();
  bool all = true;
  std::vector<std::pair<int, cal::FrictionFit>> fits;
  for (int i = 0; i < kCableCount; ++i) {
    const auto it = sweeps.find(i);
    if (it == sweeps.end()) {
      all = false;
      continue;
    }
    cal::FrictionFit fit;
    try {
      fit = cal::fit_friction(it->second, fo, cat(args.data, ": motor ", std::to_string(i + 1)));
    } catch (const std::invalid_argument& e) {
      throw CommandFailure(e.what(), 1);
    }
    fc(i) = fit.coulomb;
    fv(i) = fit.viscous;
    fits.emplace_back(i, fit);
    motors.push_back({{"motor", i + 1}, {"coulomb_nm", fit.coulomb}, {"viscous_nm_s_per_rad", fit.viscous},
                      {"offset_nm", fit.offset}, {"r_squared", fit.r_squared},
                      {"residual_rms_nm", fit.residual_rms}, {"samples", fit.sample_count},
                      {"cell_coulomb_nm", cell.drives[static_cast<std::size_t>(i)].coulomb_friction},
                      {"cell_viscous_nm_s_per_rad", cell.drives[static_cast<std::size_t>(i)].viscous_friction}});
  }
  if (fits.empty()) throw CommandFailure(cat(args.data, ": no motor samples"), 1);
  if (!args.out.empty()) {
    if (!all) throw CommandFailure(cat(args.data, ": --out needs the sweeps of all 8 motors"), 1);
    runtime::CellCalibration c = existing_or_new(args.out, cell);
    c.coulomb_friction = fc.cwiseMax(0.0);
    c.viscous_friction = fv.cwiseMax(0.0);
    c.created = now_iso8601();
    c.method = "constant-velocity friction sweep, Coulomb + viscous least squares (cdpr calibrate friction)";
    runtime::save_calibration(args.out, c);
  }
  if (args.json_output) {
    json out = {{"motors", motors}};
    if (!args.out.empty()) out["out"] = args.out;
    print_json(out);
    return;
  }
  std::printf("motor   F_c [N·m]   F_v [N·m·s/rad]   R^2      rms [N·m]   (cell F_c, F_v)\n");
  for (const auto& [i, f] : fits) {
    std::printf("%5d   %9.4f   %14.6f   %7.4f   %9.4g   (%.4f, %.6f)\n", i + 1, f.coulomb, f.viscous,
                f.r_squared, f.residual_rms, cell.drives[static_cast<std::size_t>(i)].coulomb_friction,
                cell.drives[static_cast<std::size_t>(i)].viscous_friction);
  }
  if (!args.out.empty()) std::printf("wrote %s\n", args.out.c_str());
}

// ---------------------------------------------------------------------------------------------
// calibrate manual
struct ManualArgs {
  std::string cell, out, partition;
  std::optional<std::uint32_t> domain;
  double torque = 1.0;
  double timeout = 60.0;
  bool simulate = false, json_output = false, confirm_home = false;
};

// The operator's confirmation that the platform rests on the home stops: --confirm-home, or a
// question on an interactive terminal.
void confirm_home(const ManualArgs& args, const CellModel& cell) {
  if (args.confirm_home) return;
  if (::isatty(STDIN_FILENO) == 0) {
    throw CommandFailure("calibrate manual: confirm with --confirm-home that the platform rests on the home stops", 2);
  }
  const Vec3 p = cell.home.position;
  std::printf("Does the platform rest on the home stops at (%.4f, %.4f, %.4f) m, cell clear? [y/N] ", p.x(), p.y(),
              p.z());
  std::fflush(stdout);
  char answer[16] = {};
  if (std::fgets(answer, sizeof answer, stdin) == nullptr || (answer[0] != 'y' && answer[0] != 'Y')) {
    throw CommandFailure("calibrate manual: not confirmed", 1);
  }
}

void write_manual_record(const ManualArgs& args, const CellModel& cell, const cal::CalibrationRecord& record,
                         const char* method_suffix) {
  if (!args.out.empty()) {
    runtime::CellCalibration c = existing_or_new(args.out, cell);
    c.calibration_tensions = record.calibration_tensions;
    c.home_motor_angles = record.home_motor_angles;
    c.created = now_iso8601();
    c.method = cat(record.method, method_suffix);
    runtime::save_calibration(args.out, c);
  }
  if (args.json_output) {
    json o = {{"calibration_tensions", vector_json(*record.calibration_tensions)},
              {"home_motor_angles", vector_json(*record.home_motor_angles)}};
    if (!args.out.empty()) o["out"] = args.out;
    print_json(o);
  } else {
    std::printf("pre-tensions [N]:");
    for (int i = 0; i < kCableCount; ++i) std::printf(" %.1f", (*record.calibration_tensions)(i));
    std::printf("\nhome motor angles [rad]:");
    for (int i = 0; i < kCableCount; ++i) std::printf(" %.4f", (*record.home_motor_angles)(i));
    std::printf("\n");
    if (!args.out.empty()) std::printf("wrote %s\n", args.out.c_str());
  }
}

void run_manual(const ManualArgs& args) {
  const CellModel cell = load_cell_argument(args.simulate ? (args.cell.empty() ? std::string("romp") : args.cell)
                                                          : resolve_live_cell(args.cell, args.partition, args.domain).cell);
  if (!args.simulate) {
    confirm_home(args, cell);
    LiveCalibrationOptions live;
    live.domain = args.domain;
    live.partition = args.partition;
    live.torque = args.torque;
    live.timeout = args.timeout;
    live.print_steps = !args.json_output;
    write_manual_record(args, cell, run_manual_calibration_live(cell, live), "");
    return;
  }
  cal::ManualCalibrationOptions options;
  options.pretension_torque = args.torque;
  cal::ManualCalibrationProcedure procedure(cell.name, options);
  // Simulated cell at home: the tensions reach the cell's t_cal scaled by the torque (friction
  // losses included), with the force sensors' noise; the motors turn while taking up the slack.
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, cell.force_sensors.noise_sigma);
  cal::ManualCalibrationOutput out;
  cal::ManualCalibrationInput in;
  const char* last_instruction = "";
  for (double t = 0.0; t < 60.0; t += 0.02) {
    in.time = t;
    in.home_confirmed = true;
    const double level = out.torque_command.maxCoeff() / std::max(args.torque, 1e-9);
    for (int i = 0; i < kCableCount; ++i) {
      in.tensions(i) = level * cell.calibration_tensions(i) + noise(rng);
      in.motor_angles(i) = cell.home_motor_angles(i);
      in.motor_speeds(i) = out.step == cal::ManualCalibrationStep::kRamp ? 0.1 : 0.0;
    }
    const auto step = procedure.update(in, out);
    if (!args.json_output && out.instruction != last_instruction) {
      std::printf("[%5.2f s] %-7s %s\n", t, cal::to_string(step), out.instruction);
      last_instruction = out.instruction;
    }
    if (step == cal::ManualCalibrationStep::kDone || step == cal::ManualCalibrationStep::kAborted) break;
  }
  const auto record = procedure.record();
  if (!record) throw CommandFailure(cat("calibrate manual: aborted: ", cal::to_string(procedure.fault())), 1);
  write_manual_record(args, cell, *record, " (simulated)");
}

void setup(CLI::App& cmd) {
  cmd.require_subcommand(1);

  auto self_args = std::make_shared<SelfArgs>();
  CLI::App* self = cmd.add_subcommand("self", "Self-calibration of exit points, initial lengths and poses");
  self->add_option("--cell", self_args->cell, "cell file or reference cell name")->required();
  self->add_option("--data", self_args->data, "data file (JSON, see calibration_json.hpp)")->required();
  self->add_option("--model", self_args->model, "m1 (points), m2 (pulleys), m3 (pulleys + elasticity)");
  self->add_option("--fixed", self_args->fixed, "fixed exit coordinates, e.g. A2x,A2y,A2z,A3y,A3z,A7z");
  self->add_flag("--use-tensions", self_args->use_tensions, "add the static-equilibrium residuals");
  self->add_flag("--estimate-mass", self_args->estimate_mass, "estimate the platform mass and centre of mass");
  self->add_option("--encoder-sigma", self_args->encoder_sigma, "encoder noise [m] (weights, predicted std)");
  self->add_flag("--json", self_args->json_output, "one JSON object");
  self->callback([self_args] { run_self(*self_args); });

  auto sim_args = std::make_shared<SimulateArgs>();
  CLI::App* sim = cmd.add_subcommand("simulate", "Simulated self-calibration data");
  sim->add_option("--cell", sim_args->cell, "cell file or reference cell name")->required();
  sim->add_option("--model", sim_args->model, "m1, m2 or m3");
  sim->add_option("--poses", sim_args->poses, "seed (the seed's 30 poses, docs/design/calibration.md) or random:N");
  sim->add_option("--orientation-deg", sim_args->orientation_deg, "random roll, pitch, yaw within +-D [deg]");
  sim->add_option("--noise-encoder", sim_args->noise_encoder, "sigma of the length changes [m]");
  sim->add_option("--noise-tension", sim_args->noise_tension, "sigma of the tensions [N]");
  sim->add_option("--seed", sim_args->seed, "random seed");
  sim->add_option("--fixed", sim_args->fixed, "fixed exit coordinates written into the file");
  sim->add_option("--out", sim_args->out, "data file to write (JSON)")->required();
  sim->add_flag("--json", sim_args->json_output, "one JSON object");
  sim->callback([sim_args] { run_simulate(*sim_args); });

  auto fr_args = std::make_shared<FrictionArgs>();
  CLI::App* fr = cmd.add_subcommand("friction", "Coulomb + viscous friction per motor from a sweep");
  fr->add_option("--cell", fr_args->cell, "cell file or reference cell name")->required();
  fr->add_option("--data", fr_args->data, "sweep (JSON or CSV motor,speed,torque)")->required();
  fr->add_option("--out", fr_args->out, "calibration file to write or update (text format)");
  fr->add_flag("--fit-offset", fr_args->fit_offset, "also fit a constant load torque");
  fr->add_flag("--json", fr_args->json_output, "one JSON object");
  fr->callback([fr_args] { run_friction(*fr_args); });

  auto man_args = std::make_shared<ManualArgs>();
  CLI::App* man = cmd.add_subcommand("manual", "Guided manual calibration at the home pose");
  man->add_option("--cell", man_args->cell, kLiveCellHelp);
  man->add_option("--out", man_args->out, "calibration file to write or update (text format)");
  man->add_option("--torque", man_args->torque, "pre-tension torque per motor [N·m]");
  man->add_flag("--simulate", man_args->simulate, "run against a simulated cell at home (no DDS)");
  man->add_flag("--confirm-home", man_args->confirm_home,
                "the platform rests on the home stops and the cell is clear (else asked on a terminal)");
  man->add_option("--domain", man_args->domain, "DDS domain (default: $CDPR_DOMAIN or 0)");
  man->add_option("--partition", man_args->partition, "DDS partition (default: the cell name)");
  man->add_option("--timeout", man_args->timeout, "[s] longest run of the procedure")->check(CLI::Range(1.0, 600.0));
  man->add_flag("--json", man_args->json_output, "one JSON object");
  man->callback([man_args] { run_manual(*man_args); });
}

const CommandRegistration registration{"calibrate", "Calibration: self, simulate, friction, manual", &setup};

}  // namespace
}  // namespace cdpr::tools
