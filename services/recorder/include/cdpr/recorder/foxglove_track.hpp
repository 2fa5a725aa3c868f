#pragma once
// FoxgloveTrack: the cell in Foxglove's well-known schemas for recordings, so that Foxglove's 3D
// panel shows a recording like the live gateway (services/foxglove/include/cdpr/foxglove/
// cell_scene.hpp). Fed with the recorded DDS samples (PoseEstimate, PlatformSetpoint,
// CableTension, SimTruth); every `decimation`-th valid PoseEstimate cycle it computes IGM II (pulley model)
// at the estimated pose and produces /tf (foxglove.FrameTransforms), /cell/scene
// (foxglove.SceneUpdate: cables from A'_i to B_i coloured by tension against the limits, the
// platform, the frame, pulleys, workspace box, the plate stands and the plates where SimTruth
// says they are: at rest on their stands, or held under the magnets), /cell/pose_estimate and
// /cell/pose_setpoint (foxglove.PoseInFrame). The scene's static entities are included about once
// a second of drive time. DDS-free: it receives the C structs.
#include <cstdint>
#include <optional>

#include "cdpr/foxglove/cell_scene.hpp"
#include "cdpr/model/cable_geometry.hpp"
#include "cdpr/model/cell_model.hpp"
#include "cdpr/model/plate_poses.hpp"
#include "idl/dds/drive.h"
#include "idl/dds/estimation.h"
#include "idl/dds/motion.h"
#include "idl/dds/sim.h"

namespace cdpr::recorder {

class FoxgloveTrack {
 public:
  // decimation: write every decimation-th cycle (>= 1); rate_hz: the cell's drive rate [Hz].
  FoxgloveTrack(const CellModel& cell, std::uint32_t decimation, double rate_hz);

  void observe(const cdpr_PlatformSetpoint& setpoint);
  void observe(const cdpr_CableTension& tension);
  // The plate the magnets hold (attached_plate_id); plates not named in the cell file: none.
  void observe(const cdpr_SimTruth& truth);
  // True when this estimate is due: then the messages below hold the new state.
  [[nodiscard]] bool observe(const cdpr_PoseEstimate& estimate, std::uint64_t stamp_ns);

  [[nodiscard]] const ::foxglove::FrameTransforms& transforms() const noexcept { return transforms_; }
  [[nodiscard]] const ::foxglove::SceneUpdate& scene() const noexcept { return scene_; }
  [[nodiscard]] const ::foxglove::PoseInFrame& pose_estimate() const noexcept { return pose_estimate_; }
  // Absent until a PlatformSetpoint was observed.
  [[nodiscard]] const ::foxglove::PoseInFrame* pose_setpoint() const noexcept {
    return state_.pose_setpoint ? &pose_setpoint_ : nullptr;
  }
  // The IGM II result of the last due estimate (for tests).
  [[nodiscard]] const CableGeometry& geometry() const noexcept { return geometry_; }

 private:
  const CellModel& cell_;
  std::uint32_t decimation_;
  std::uint64_t static_period_cycles_;
  std::optional<std::uint64_t> last_static_cycle_;
  foxglove_scene::CellStatic static_;
  foxglove_scene::CellState state_;
  CableGeometry geometry_;
  PlatePoses plates_;
  int attached_plate_{-1};  // index into cell.plates, -1: none
  ::foxglove::FrameTransforms transforms_;
  ::foxglove::SceneUpdate scene_;
  ::foxglove::PoseInFrame pose_estimate_;
  ::foxglove::PoseInFrame pose_setpoint_;
};

}  // namespace cdpr::recorder
