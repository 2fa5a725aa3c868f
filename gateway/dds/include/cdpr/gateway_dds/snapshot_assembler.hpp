#pragma once
// SnapshotAssembler: turns the latest DDS samples of a cell into the HMI's hmi::CellSnapshot.
// Pure (no DDS entity, no I/O): the bridge thread calls it at the snapshot rate.
//
// Sources (docs/design/architecture.md "Topics and QoS"):
//  - pose_estimate: PoseEstimate when valid and at most `pose_stale_cycles` older than DriveState
//    (pose_source ESTIMATE); else the latest PlatformSetpoint, which is what control holds or
//    tracks (pose_source SETPOINT); else absent (UNKNOWN). No forward kinematics here.
//  - cables: geometry (IGM II tangent points, directions from the exit towards the anchor, swivel
//    angles, lengths) at the displayed pose via compute_cable_geometry; tensions from CableTension
//    (sensor OK: measured) or else the raw motor torques t = (N / r_w) tau (estimated); limits
//    from the cell file.
//  - magnets and plates: IoState (+ SimTruth's attached plate on the simulator); plates start at
//    their cell-file rest positions and follow the platform while attached.
//  - payload: PayloadEstimate; safety: SafetyState; motion: MotionStatus (+ move-to target);
//    control: ControlStatus; io: IoState; simulated: SimTruth seen.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/plate_poses.hpp"
#include "cdpr/proto/hmi.pb.h"
#include "idl/dds/control.h"
#include "idl/dds/drive.h"
#include "idl/dds/estimation.h"
#include "idl/dds/io.h"
#include "idl/dds/motion.h"
#include "idl/dds/safety.h"
#include "idl/dds/sim.h"

namespace cdpr::gateway_dds {

// The latest samples the bridge holds; absent = never received (or, for safety, stale).
struct CellInputs {
  std::optional<cdpr_DriveState> drive;
  std::optional<cdpr_CableTension> tension;      // only when fresh (same cycle window as drive)
  std::optional<cdpr_PlatformSetpoint> setpoint;
  std::optional<cdpr_PoseEstimate> pose;
  std::optional<cdpr_PayloadEstimate> payload;
  std::optional<cdpr_ControlStatus> control;
  std::optional<cdpr_IoState> io;
  std::optional<cdpr_SimTruth> truth;
  const cdpr_SafetyState* safety = nullptr;      // not owned; null = unknown (none or stale)
  const cdpr_MotionStatus* motion = nullptr;     // not owned; null = unknown
  std::optional<hmi::Pacing> pacing;             // the simulated drives' ServiceStatus figures
  std::optional<Pose> motion_target;             // target of the move-to / home last requested
  bool motion_homing = false;                    // that request was HOME
};

struct SnapshotOptions {
  std::uint64_t pose_stale_cycles = 250;  // [cycles] older PoseEstimates fall back to the setpoint
  std::uint64_t tension_stale_cycles = 25; // [cycles] older CableTension falls back to torques
};

class SnapshotAssembler {
 public:
  explicit SnapshotAssembler(const CellModel& cell, SnapshotOptions options = {});

  // Fills `out` (cleared first) from `in`. The teleop field is left to the gateway.
  void assemble(const CellInputs& in, hmi::CellSnapshot& out);

  [[nodiscard]] const CellModel& cell() const noexcept { return *cell_; }

 private:
  void update_plates(const CellInputs& in, const std::optional<Pose>& platform);

  const CellModel* cell_;
  SnapshotOptions options_;
  CableGeometry geometry_;
  PlatePoses plates_;
};

// Helpers shared with the bridge and the tests.
[[nodiscard]] Pose pose_of(const double (&position)[3], const double (&orientation_wxyz)[4]);
void set_pose(const Pose& pose, hmi::Pose& out);
[[nodiscard]] Pose pose_of(const hmi::Pose& pose);  // unset orientation: identity
[[nodiscard]] hmi::MotionStateKind motion_state_of(cdpr_MotionState state, bool homing);
[[nodiscard]] hmi::SafetyStateKind safety_state_of(cdpr_SafetyStateKind state);
[[nodiscard]] hmi::StopCategory stop_category_of(cdpr_StopCategory category);
// Index of the plate named `name` in cell.plates, or -1.
[[nodiscard]] int plate_index(const CellModel& cell, std::string_view name);

}  // namespace cdpr::gateway_dds
