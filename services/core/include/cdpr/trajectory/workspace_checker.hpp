#pragma once
// Feasibility of a platform state for planning and teleoperation, behind a small interface:
//  - BoxWorkspaceChecker: P inside cell.workspace and the tool axis inside its stroke;
//  - TensionWorkspaceChecker: the box, plus a tension distribution t in [t_min, t_max] with
//    W t = I_p vdot + C v - w_g - w_e (static when Options::dynamic is false) for the given
//    payload, with the jet's reaction wrench w_e while the jet is on (wrench_feasibility.hpp).
// check_trajectory samples a Trajectory at the cell rate and returns the first failure.
//
// Checkers keep mutable work buffers: one instance per thread.

#include <cstdint>
#include <optional>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/platform_dynamics.hpp"
#include "cdpr/trajectory/trajectory.hpp"

namespace cdpr {

struct WorkspaceQuery {
  Pose pose;
  Twist twist = Twist::Zero();         // [m/s, rad/s]
  Twist acceleration = Twist::Zero();  // [m/s^2, rad/s^2]
  double tool_axis = 0.0;              // [m]
  IoState io;                          // jet on: its reaction wrench applies
  // Body picked by the magnets (plate_contact.hpp), added to the checker's payload; null = none.
  const MassProperties* carried = nullptr;
};

enum class [[nodiscard]] PoseCheckStatus {
  kFeasible,
  kOutsideBox,          // P outside cell.workspace
  kToolAxisRange,       // tool axis outside [0, stroke]
  kInfeasibleTension,   // no t in [t_min, t_max] with W t = w
  kGeometry,            // the cable geometry is degenerate at this pose
};
[[nodiscard]] const char* to_string(PoseCheckStatus status);

struct PoseCheck {
  PoseCheckStatus status = PoseCheckStatus::kFeasible;
  std::uint32_t blocking_cables = 0;  // bit i-1: cable i (tension failures)
  [[nodiscard]] bool feasible() const { return status == PoseCheckStatus::kFeasible; }
};

class WorkspaceChecker {
 public:
  virtual ~WorkspaceChecker() = default;
  [[nodiscard]] virtual PoseCheck check(const WorkspaceQuery& query) const = 0;
};

class BoxWorkspaceChecker : public WorkspaceChecker {
 public:
  explicit BoxWorkspaceChecker(const CellModel& cell) : cell_(&cell) {}
  [[nodiscard]] PoseCheck check(const WorkspaceQuery& query) const override;

 private:
  const CellModel* cell_;
};

class TensionWorkspaceChecker : public WorkspaceChecker {
 public:
  struct Options {
    std::optional<MassProperties> payload;  // total body on the cables; default cell.platform
    bool dynamic = true;                    // include I_p vdot + C v (false: static)
    std::optional<KinematicModel> model;    // default cell.kinematic_model
    bool check_box = true;                  // also require P inside cell.workspace
  };
  explicit TensionWorkspaceChecker(const CellModel& cell) : TensionWorkspaceChecker(cell, Options{}) {}
  TensionWorkspaceChecker(const CellModel& cell, const Options& options);
  [[nodiscard]] PoseCheck check(const WorkspaceQuery& query) const override;
  [[nodiscard]] const MassProperties& payload() const { return payload_; }

 private:
  const CellModel* cell_;
  Options options_;
  MassProperties payload_;
  CableVector t_min_;
  CableVector t_max_;
  mutable CableGeometry geometry_;
  mutable PlatformDynamics dynamics_;
  mutable MassProperties loaded_;  // payload_ + the carried body of the last query
};

// A point mass of `mass` [kg] at P with the platform's inertia scaled by mass (CLI --mass).
[[nodiscard]] MassProperties payload_with_mass(const CellModel& cell, double mass);

struct TrajectoryCheckFailure {
  double time = 0.0;          // [s]
  TrajectorySample sample;    // the failing sample
  PoseCheck check;
  double carried_mass = 0.0;  // [kg] plate carried by the magnets at the failing sample
};

// Samples at `rate` [Hz] (every k / rate and the end) and checks every sample. A magnet switch-on
// at a pose where a magnet touches a plate of the cell (plate_contact.hpp, within the cell's
// contact tolerance + 5 mm) adds that plate to the payload of the following samples until every
// magnet is off again (only with `cell`, whose plates are used).
[[nodiscard]] std::optional<TrajectoryCheckFailure> check_trajectory(
    const Trajectory& trajectory, const WorkspaceChecker& checker, double rate,
    const CellModel* cell = nullptr);

}  // namespace cdpr
