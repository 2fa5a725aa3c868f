#include "cdpr/trajectory/workspace_checker.hpp"

#include <algorithm>
#include <cmath>

#include "cdpr/tda/wrench_feasibility.hpp"
#include "cdpr/trajectory/plate_contact.hpp"

namespace cdpr {

const char* to_string(PoseCheckStatus status) {
  switch (status) {
    case PoseCheckStatus::kFeasible: return "feasible";
    case PoseCheckStatus::kOutsideBox: return "outside the workspace box";
    case PoseCheckStatus::kToolAxisRange: return "tool axis outside its stroke";
    case PoseCheckStatus::kInfeasibleTension: return "no feasible tension distribution";
    case PoseCheckStatus::kGeometry: return "degenerate cable geometry";
  }
  return "unknown";
}

namespace {

PoseCheck check_box(const CellModel& cell, const WorkspaceQuery& q) {
  constexpr double kTol = 1e-9;  // [m]
  const Vec3& p = q.pose.position;
  for (int k = 0; k < 3; ++k) {
    if (!(p(k) >= cell.workspace.min(k) - kTol && p(k) <= cell.workspace.max(k) + kTol)) {
      return {PoseCheckStatus::kOutsideBox, 0};
    }
  }
  const double stroke = cell.tool_axis.present ? cell.tool_axis.stroke : 0.0;
  if (!(q.tool_axis >= -kTol && q.tool_axis <= stroke + kTol)) {
    return {PoseCheckStatus::kToolAxisRange, 0};
  }
  return {};
}

}  // namespace

PoseCheck BoxWorkspaceChecker::check(const WorkspaceQuery& query) const {
  return check_box(*cell_, query);
}

MassProperties payload_with_mass(const CellModel& cell, double mass) {
  MassProperties body = cell.platform;
  if (cell.platform.mass > 0.0) {
    body.inertia_at_com = cell.platform.inertia_at_com * (mass / cell.platform.mass);
  }
  body.mass = mass;
  return body;
}

TensionWorkspaceChecker::TensionWorkspaceChecker(const CellModel& cell, const Options& options)
    : cell_(&cell), options_(options), payload_(options.payload.value_or(cell.platform)) {
  t_min_.setConstant(cell.tension.distribution_min());
  t_max_.setConstant(cell.tension.distribution_max());
  geometry_.reset(cell);
}

PoseCheck TensionWorkspaceChecker::check(const WorkspaceQuery& query) const {
  if (options_.check_box) {
    const PoseCheck box = check_box(*cell_, query);
    if (!box.feasible()) return box;
  }
  const KinematicModel model = options_.model.value_or(cell_->kinematic_model);
  const GeometryStatus g = compute_cable_geometry(*cell_, model, query.pose, geometry_);
  if (g == GeometryStatus::kDegenerate || g == GeometryStatus::kInsideSheave) {
    return {PoseCheckStatus::kGeometry, 0};
  }
  const MassProperties* body = &payload_;
  if (query.carried != nullptr) {
    loaded_ = combine(payload_, *query.carried);
    body = &loaded_;
  }
  compute_platform_dynamics(*body, query.pose, options_.dynamic ? query.twist : Twist::Zero(),
                            dynamics_);
  Wrench external = Wrench::Zero();
  if (query.io.jet && cell_->water_jet.present) external = cell_->water_jet.reaction;
  const Twist acc = options_.dynamic ? query.acceleration : Twist::Zero();
  const Wrench w = required_cable_wrench(dynamics_, acc, external);
  FeasibilityResult result;
  const FeasibilityStatus status =
      check_wrench_feasibility(geometry_.W, w, t_min_, t_max_, result);
  if (status != FeasibilityStatus::kFeasible) {
    return {PoseCheckStatus::kInfeasibleTension, result.blocking_cables};
  }
  return {};
}

std::optional<TrajectoryCheckFailure> check_trajectory(const Trajectory& trajectory,
                                                       const WorkspaceChecker& checker,
                                                       double rate, const CellModel* cell) {
  TrajectoryCursor cursor(trajectory);
  TrajectorySample s;
  WorkspaceQuery q;
  MassProperties carried;
  bool carrying = false;
  std::uint32_t magnets = 0;
  const double T = trajectory.duration();
  const auto n = static_cast<long>(std::ceil(T * rate - 1e-9));
  for (long k = 0; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) / rate, T);
    (void)cursor.advance(t, s);
    // A hold keeps the pose: one sample at its start is enough (long dwells stay cheap).
    const int piece = trajectory.piece_at(t);
    if (piece >= 0) {
      const TimedPiece& p = trajectory.pieces[static_cast<std::size_t>(piece)];
      if (p.element_begin == p.element_end && p.duration > 0.0) {
        k = std::max(k, static_cast<long>(std::floor((p.t0 + p.duration) * rate)) - 1);
      }
    }
    q.pose = s.pose;
    q.twist = s.twist;
    q.acceleration = s.acceleration;
    q.tool_axis = s.tool_axis;
    q.io = s.io;
    if (s.io.magnets == 0u) {
      carrying = false;
    } else if (!carrying && s.io.magnets != magnets && cell != nullptr) {
      const int plate = plate_in_contact(*cell, s.pose, s.io.magnets, cell->simulation.contact_tolerance + 0.005);
      if (plate >= 0) {
        carried = carried_plate(cell->plates[static_cast<std::size_t>(plate)], s.pose);
        carrying = true;
      }
    }
    magnets = s.io.magnets;
    q.carried = carrying ? &carried : nullptr;
    const PoseCheck c = checker.check(q);
    if (!c.feasible()) {
      return TrajectoryCheckFailure{t, s, c, carrying ? carried.mass : 0.0};
    }
  }
  return std::nullopt;
}

}  // namespace cdpr
