#include "cdpr/recorder/foxglove_track.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>

namespace cdpr::recorder {

namespace scene = foxglove_scene;

namespace {

scene::Point point(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// A pose from position [m] and a unit quaternion stored (w, x, y, z), as the DDS topics carry it.
scene::PoseValue pose_value(const double (&position)[3], const double (&wxyz)[4]) {
  return {{position[0], position[1], position[2]}, {wxyz[1], wxyz[2], wxyz[3], wxyz[0]}};
}

}  // namespace

FoxgloveTrack::FoxgloveTrack(const CellModel& cell, std::uint32_t decimation, double rate_hz)
    : cell_(cell),
      decimation_(std::max<std::uint32_t>(1, decimation)),
      static_period_cycles_(static_cast<std::uint64_t>(std::max(1.0, std::round(rate_hz)))),
      plates_(cell) {
  for (int i = 0; i < kCableCount; ++i) {
    const auto& pulley = cell.pulleys[static_cast<std::size_t>(i)];
    static_.pulleys.push_back({point(cell.exit_points.col(i)), point(pulley.swivel_axis), pulley.radius});
  }
  static_.platform_size = point(cell.platform_size);
  if ((cell.workspace.max - cell.workspace.min).minCoeff() > 0.0) {
    static_.workspace = std::array<scene::Point, 2>{point(cell.workspace.min), point(cell.workspace.max)};
  }
  for (const Plate& plate : cell.plates) {
    if (const auto stand = plate_stand(plate)) static_.stands.push_back({point(stand->centre), point(stand->size)});
  }
  state_.cables.resize(kCableCount);
  for (auto& c : state_.cables) {
    c.tension = std::nan("");
    c.tension_min = cell.tension.min;
    c.tension_max = cell.tension.max;
  }
  geometry_.reset(cell);
}

void FoxgloveTrack::observe(const cdpr_PlatformSetpoint& setpoint) {
  state_.pose_setpoint = pose_value(setpoint.position, setpoint.orientation);
}

void FoxgloveTrack::observe(const cdpr_CableTension& tension) {
  for (int i = 0; i < kCableCount; ++i) {
    state_.cables[static_cast<std::size_t>(i)].tension =
        tension.sensor_status[i] == cdpr_SENSOR_OK ? tension.t[i] : std::nan("");
  }
}

void FoxgloveTrack::observe(const cdpr_SimTruth& truth) {
  const std::string_view id(truth.attached_plate_id, strnlen(truth.attached_plate_id, sizeof truth.attached_plate_id));
  attached_plate_ = -1;
  for (std::size_t i = 0; i < cell_.plates.size(); ++i) {
    if (!id.empty() && cell_.plates[i].id == id) attached_plate_ = static_cast<int>(i);
  }
}

bool FoxgloveTrack::observe(const cdpr_PoseEstimate& estimate, std::uint64_t stamp_ns) {
  if (!estimate.valid || estimate.cycle % decimation_ != 0) return false;
  const scene::PoseValue shown = pose_value(estimate.position, estimate.orientation);
  Pose pose;
  pose.position = Vec3(estimate.position[0], estimate.position[1], estimate.position[2]);
  pose.rotation = Eigen::Quaterniond(estimate.orientation[0], estimate.orientation[1], estimate.orientation[2],
                                     estimate.orientation[3])
                      .normalized()
                      .toRotationMatrix();
  const bool have_geometry =
      compute_cable_geometry(cell_, KinematicModel::kPulleys, pose, geometry_) != GeometryStatus::kDegenerate;
  state_.stamp_ns = stamp_ns;
  state_.pose_estimate = shown;
  for (int i = 0; i < kCableCount; ++i) {
    auto& c = state_.cables[static_cast<std::size_t>(i)];
    if (have_geometry) {
      c.tangent_point = point(geometry_.exit.col(i));
      c.anchor_point = point(geometry_.anchor.col(i));
      c.swivel_angle = geometry_.swivel_angle(i);
    } else {
      c.tangent_point.reset();
      c.anchor_point.reset();
    }
  }
  plates_.update(attached_plate_, pose);
  state_.plates.resize(cell_.plates.size());
  for (std::size_t i = 0; i < cell_.plates.size(); ++i) {
    const Plate& plate = cell_.plates[i];
    const PlatePose& where = plates_.plates()[i];
    const Eigen::Quaterniond q(where.pose.rotation);
    state_.plates[i] = {plate.id, plate.category, {point(where.pose.position), {q.x(), q.y(), q.z(), q.w()}},
                        point(plate.size), where.attached};
  }
  const bool include_static =
      !last_static_cycle_ || estimate.cycle < *last_static_cycle_ || estimate.cycle - *last_static_cycle_ >= static_period_cycles_;
  if (include_static) last_static_cycle_ = estimate.cycle;
  scene::frame_transforms(static_, state_, transforms_);
  scene::scene_update(static_, state_, include_static, scene_);
  scene::pose_in_frame(stamp_ns, shown, pose_estimate_);
  if (state_.pose_setpoint) scene::pose_in_frame(stamp_ns, *state_.pose_setpoint, pose_setpoint_);
  return true;
}

}  // namespace cdpr::recorder
