// cdpr tda: tension distribution at one pose (docs/design/control.md "Tension distribution").
//
// Wrench convention: the cables apply w = W t at P (F_b). To hold the platform against gravity
// (its mass, --mass) and the external wrench --wrench w_e, the tool distributes
//   W t = -(w_g + w_e).
// The displacement screw is K(t)^-1 dw at the chosen tensions for the probe wrench dw
// (--probe, default: --wrench; if both are zero, 1 N along --direction).

#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/tda/tension_distributor.hpp"
#include "cdpr/tda/wrench_feasible_workspace.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

struct TdaOptions {
  std::string cell;
  std::string pose;
  std::string wrench = "0,0,0,0,0,0";
  std::string method;
  std::string selection;
  std::optional<int> grid;
  std::optional<double> nu;
  std::string direction;
  std::string probe;
  std::optional<double> t_min;
  std::optional<double> t_max;
  std::optional<double> mass;
  std::string model;
  bool json = false;
};

TdaMethod parse_method(const std::string& text) {
  if (text == "pinv" || text == "pseudo-inverse") return TdaMethod::kPseudoInverse;
  if (text == "closed-form") return TdaMethod::kClosedForm;
  if (text == "closed-form-improved") return TdaMethod::kClosedFormImproved;
  if (text == "barycenter") return TdaMethod::kBarycenter;
  if (text == "sotda") return TdaMethod::kStiffnessOriented;
  throw CommandFailure("--method: '" + text +
                           "', expected pinv, closed-form, closed-form-improved, barycenter or sotda",
                       2);
}

nlohmann::json cable_list(std::uint32_t mask) {
  nlohmann::json list = nlohmann::json::array();
  for (int i = 0; i < kCableCount; ++i) {
    if (mask & (1u << i)) list.push_back(i + 1);
  }
  return list;
}

std::string cable_text(std::uint32_t mask) {
  std::string s;
  for (int i = 0; i < kCableCount; ++i) {
    if (mask & (1u << i)) s += (s.empty() ? "" : ", ") + std::to_string(i + 1);
  }
  return s.empty() ? "none" : s;
}

void run(const TdaOptions& o) {
  const CellModel cell = load_cell_argument(o.cell);
  const Pose pose = parse_pose(o.pose, "--pose");
  const Wrench w_e = parse_vec6(o.wrench, "--wrench");
  const KinematicModel model = o.model.empty() ? cell.kinematic_model : parse_model(o.model);

  TdaSettings settings = cell.control.tda;
  if (!o.method.empty()) settings.method = parse_method(o.method);
  if (!o.selection.empty()) {
    if (o.selection == "corners") settings.selection = SotdaSelection::kCorners;
    else if (o.selection == "grid") settings.selection = SotdaSelection::kGrid;
    else throw CommandFailure("--selection: '" + o.selection + "', expected corners or grid", 2);
  }
  if (o.grid) {
    if (*o.grid < 2 || *o.grid > 2000) {
      throw CommandFailure("--grid: " + std::to_string(*o.grid) + ", expected 2..2000", 2);
    }
    settings.grid_resolution = *o.grid;
  }
  if (o.nu) {
    if (!(*o.nu >= 0.0 && *o.nu <= 1.0)) {
      throw CommandFailure("--nu: " + std::to_string(*o.nu) + ", expected 0 <= nu <= 1", 2);
    }
    settings.nu = *o.nu;
  }
  if (!o.direction.empty()) {
    const auto d = parse_numbers(o.direction, 3, "--direction");
    settings.disturbance_direction = Vec3(d[0], d[1], d[2]);
    if (!(settings.disturbance_direction.norm() > 0.0)) {
      throw CommandFailure("--direction: zero vector, expected a non-zero direction", 2);
    }
  }
  settings.probe_wrench = o.probe.empty() ? w_e : parse_vec6(o.probe, "--probe");

  MassProperties body = cell.platform;
  if (o.mass) {
    if (!(*o.mass >= 0.0) || !std::isfinite(*o.mass)) {
      throw CommandFailure("--mass: " + std::to_string(*o.mass) + ", expected >= 0 kg", 2);
    }
    if (body.mass > 0.0) body.inertia_at_com *= *o.mass / body.mass;
    body.mass = *o.mass;
  }
  const double t_min = o.t_min.value_or(cell.tension.min);
  const double t_max = o.t_max.value_or(cell.tension.max);
  if (!(t_min >= 0.0) || !(t_max >= t_min)) {
    throw CommandFailure("--tmin/--tmax: " + std::to_string(t_min) + " / " + std::to_string(t_max) +
                             " N, expected 0 <= tmin <= tmax", 2);
  }

  CableGeometry geometry;
  geometry.reset(cell);
  const GeometryStatus gs = compute_cable_geometry(cell, model, pose, geometry);
  if (gs == GeometryStatus::kInsideSheave || gs == GeometryStatus::kDegenerate) {
    throw CommandFailure(std::string("--pose: inverse geometric model failed: ") + to_string(gs), 1);
  }
  TdaInput in = make_tda_input(cell, geometry, static_cable_wrench(body, pose, w_e));
  in.t_min.setConstant(t_min);
  in.t_max.setConstant(t_max);
  in.settings = settings;
  TensionDistributor tda;
  TdaResult r;
  const TdaStatus status = tda.solve(in, r);
  if (!r.polygon_valid && status == TdaStatus::kOk) {
    // Direct methods skip the null space: show lambda and the feasible polygon for information.
    NullSpaceTracker tracker;
    WrenchDecomposition d;
    if (tracker.decompose(in.W, in.wrench, d) == DecompositionStatus::kOk) {
      r.particular = d.particular;
      r.null_space = d.N;
      r.lambda = d.N.transpose() * (r.tensions - d.particular);
      compute_feasible_polygon(r.particular, r.null_space, in.t_min, in.t_max, r.polygon, true);
      r.polygon_valid = true;
    }
  }

  constexpr double kDeg = 180.0 / std::numbers::pi;
  const char* selection = settings.selection == SotdaSelection::kCorners ? "corners" : "grid";
  if (o.json) {
    nlohmann::json j;
    j["cell"] = cell.name;
    j["model"] = model == KinematicModel::kPoints ? "points" : "pulleys";
    j["pose"] = pose_json(pose);
    j["method"] = to_string(settings.method);
    j["selection"] = selection;
    j["grid"] = settings.grid_resolution;
    j["nu"] = settings.nu;
    j["direction"] = vector_json(settings.disturbance_direction.normalized());
    j["mass"] = body.mass;
    j["t_min"] = t_min;
    j["t_max"] = t_max;
    j["external_wrench"] = vector_json(w_e);
    j["wrench"] = vector_json(in.wrench);
    j["feasible"] = r.feasible;
    j["status"] = to_string(status);
    j["tensions"] = r.feasible ? vector_json(r.tensions) : nlohmann::json(nullptr);
    j["particular"] = vector_json(r.particular);
    j["null_space"] = to_json(r.null_space);
    j["lambda"] = r.feasible ? vector_json(r.lambda) : nlohmann::json(nullptr);
    nlohmann::json polygon = nlohmann::json::array();
    if (r.polygon_valid) {
      for (int k = 0; k < r.polygon.count; ++k) {
        const Vec2& v = r.polygon.vertices[static_cast<std::size_t>(k)];
        polygon.push_back({v.x(), v.y()});
      }
    }
    j["polygon"] = polygon;
    j["polygon_area"] = r.polygon_valid ? nlohmann::json(r.polygon.area) : nlohmann::json(nullptr);
    j["barycenter"] = r.polygon_valid && !r.polygon.empty() ? vector_json(r.polygon.centroid)
                                                           : nlohmann::json(nullptr);
    const bool so = settings.method == TdaMethod::kStiffnessOriented && r.feasible;
    j["lambda_so"] = so ? vector_json(r.lambda_stiffness) : nlohmann::json(nullptr);
    j["chosen_vertex"] = so && r.chosen_vertex >= 0 ? nlohmann::json(r.chosen_vertex) : nlohmann::json(nullptr);
    j["candidates"] = r.candidates;
    j["probe"] = vector_json(r.feasible ? r.probe : effective_probe(settings.probe_wrench, settings.disturbance_direction));
    j["displacement"] = r.has_displacement ? vector_json(r.displacement) : nlohmann::json(nullptr);
    j["criterion"] = r.has_displacement ? nlohmann::json(r.criterion) : nlohmann::json(nullptr);
    j["criterion_barycenter"] = so && r.has_displacement ? nlohmann::json(r.criterion_barycenter) : nlohmann::json(nullptr);
    j["blocking_cables"] = cable_list(r.blocking_cables);
    j["saturated_cables"] = cable_list(r.feasible ? r.saturated_cables : 0u);
    j["residual"] = r.feasible ? nlohmann::json(r.residual) : nlohmann::json(nullptr);
    print_json(j);
    return;
  }
  std::printf("cell %s, model %s, pose (%.4f, %.4f, %.4f) m, (%.2f, %.2f, %.2f) deg\n",
              cell.name.c_str(), model == KinematicModel::kPoints ? "points" : "pulleys",
              pose.position.x(), pose.position.y(), pose.position.z(),
              xyz_rpy_from_pose(pose)(3) * kDeg + 0.0, xyz_rpy_from_pose(pose)(4) * kDeg + 0.0,
              xyz_rpy_from_pose(pose)(5) * kDeg + 0.0);
  std::printf("mass %.3f kg, external wrench [%g %g %g N, %g %g %g N·m]\n", body.mass, w_e(0),
              w_e(1), w_e(2), w_e(3), w_e(4), w_e(5));
  std::printf("cable wrench W t = -(w_g + w_e) = [%.3f %.3f %.3f N, %.3f %.3f %.3f N·m]\n",
              in.wrench(0), in.wrench(1), in.wrench(2), in.wrench(3), in.wrench(4), in.wrench(5));
  std::printf("method %s, bounds %.1f .. %.1f N: %s\n", to_string(settings.method), t_min, t_max,
              r.feasible ? "FEASIBLE" : "NOT FEASIBLE");
  if (!r.feasible) {
    std::printf("reason: %s\n", to_string(status));
    if (r.blocking_cables != 0) {
      std::printf("blocking cables: %s\n", cable_text(r.blocking_cables).c_str());
    }
  } else {
    std::printf("tensions [N]:");
    for (int i = 0; i < kCableCount; ++i) std::printf(" %8.3f", r.tensions(i));
    std::printf("\ncables at a bound: %s; residual |W t - w| = %.3g\n",
                cable_text(r.saturated_cables).c_str(), r.residual);
    std::printf("lambda = (%.4f, %.4f) N\n", r.lambda.x(), r.lambda.y());
  }
  if (r.polygon_valid && !r.polygon.empty()) {
    std::printf("feasible polygon: %d vertices, area %.4g N^2, barycenter (%.4f, %.4f)\n",
                r.polygon.count, r.polygon.area, r.polygon.centroid.x(), r.polygon.centroid.y());
    for (int k = 0; k < r.polygon.count; ++k) {
      const Vec2& v = r.polygon.vertices[static_cast<std::size_t>(k)];
      std::printf("  %2d (%10.4f, %10.4f)%s\n", k, v.x(), v.y(),
                  k == r.chosen_vertex ? "  <- SO corner" : "");
    }
  }
  if (settings.method == TdaMethod::kStiffnessOriented && r.feasible) {
    std::printf("SOTDA (%s, nu %.3f, d = (%.3f, %.3f, %.3f)): %d candidates, lambda_SO = (%.4f, %.4f)\n",
                selection, settings.nu, settings.disturbance_direction.x(),
                settings.disturbance_direction.y(), settings.disturbance_direction.z(),
                r.candidates, r.lambda_stiffness.x(), r.lambda_stiffness.y());
  }
  if (r.has_displacement) {
    std::printf("probe dw = [%g %g %g N, %g %g %g N·m]\n", r.probe(0), r.probe(1), r.probe(2),
                r.probe(3), r.probe(4), r.probe(5));
    std::printf("displacement K^-1 dw: [%.4f %.4f %.4f] mm, [%.4f %.4f %.4f] mrad; |d^T dp| = %.4f mm",
                r.displacement(0) * 1e3, r.displacement(1) * 1e3, r.displacement(2) * 1e3,
                r.displacement(3) * 1e3, r.displacement(4) * 1e3, r.displacement(5) * 1e3,
                r.criterion * 1e3);
    if (settings.method == TdaMethod::kStiffnessOriented) {
      std::printf(" (barycenter: %.4f mm)", r.criterion_barycenter * 1e3);
    }
    std::printf("\n");
  }
}

void setup(CLI::App& cmd) {
  auto o = std::make_shared<TdaOptions>();
  cmd.footer(
      "Wrench convention: w = W t is the wrench the cables apply on the platform at P (base "
      "frame).\nThe distribution holds the platform: W t = -(w_g + w_e), w_g = gravity of --mass "
      "(default: the\ncell's platform), w_e = --wrench. Example: ROWC water-jet reaction "
      "--wrench 0,30,0,0,0,0.\nThe displacement is K(t)^-1 dw [m, rad] for dw = --probe "
      "(default --wrench; 1 N along --direction\nif both are zero). Exit code 0 also when the "
      "distribution is infeasible (see \"feasible\").");
  cmd.add_option("--cell", o->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--pose", o->pose, "x,y,z,roll,pitch,yaw [m, deg]")->required();
  cmd.add_option("--wrench", o->wrench, "external wrench w_e fx,fy,fz,mx,my,mz [N, N·m] besides gravity");
  cmd.add_option("--method", o->method,
                 "pinv | closed-form | closed-form-improved | barycenter | sotda (default: cell)");
  cmd.add_option("--selection", o->selection, "SOTDA candidates: corners | grid (default: cell)");
  cmd.add_option("--grid", o->grid, "R of the R x R SOTDA grid (default: cell)");
  cmd.add_option("--nu", o->nu, "intermediate solution nu in [0, 1] (default: cell)");
  cmd.add_option("--direction", o->direction, "disturbance direction dx,dy,dz (default: cell)");
  cmd.add_option("--probe", o->probe, "probe wrench dw fx,...,mz [N, N·m] (default: --wrench)");
  cmd.add_option("--tmin", o->t_min, "minimum tension [N] (default: cell)");
  cmd.add_option("--tmax", o->t_max, "maximum tension [N] (default: cell)");
  cmd.add_option("--mass", o->mass, "total moving mass [kg] (default: the cell's platform)");
  cmd.add_option("--model", o->model, "points | pulleys (default: the cell's model)");
  cmd.add_flag("--json", o->json, "one JSON object on stdout");
  cmd.callback([o] { run(*o); });
}

const CommandRegistration registration{"tda", "Tension distribution at a pose", &setup};

}  // namespace
}  // namespace cdpr::tools
