#include "foxglove_channels.hpp"

namespace cdpr::gateway {

namespace {

namespace scene = foxglove_scene;

scene::Point point(const hmi::Vector3& v) { return {v.x(), v.y(), v.z()}; }

scene::PoseValue pose(const hmi::Pose& p) {
  scene::PoseValue out;
  out.position = point(p.position());
  if (p.has_orientation()) {
    out.orientation = {p.orientation().x(), p.orientation().y(), p.orientation().z(), p.orientation().w()};
  }
  return out;
}

template <typename Message>
std::shared_ptr<const std::string> serialized(const Message& message) {
  return std::make_shared<const std::string>(message.SerializeAsString());
}

} // namespace

void FoxgloveChannels::to_static(const hmi::CellGeometry* geometry, const hmi::ProgramText* program,
                                 scene::CellStatic& out) {
  out = {};
  if (geometry != nullptr) {
    for (const auto& cable : geometry->cables()) {
      out.pulleys.push_back({point(cable.exit_point()),
                             cable.has_pulley_axis() ? point(cable.pulley_axis()) : scene::Point{0, 0, 1},
                             cable.pulley_radius()});
    }
    out.platform_size = point(geometry->platform_size());
    for (const auto& stand : geometry->stands()) {
      out.stands.push_back({point(stand.centre()), point(stand.size())});
    }
    if (geometry->has_workspace()) {
      out.workspace = std::array<scene::Point, 2>{point(geometry->workspace().min()), point(geometry->workspace().max())};
    }
  }
  if (program != nullptr) {
    out.planned_path.reserve(static_cast<std::size_t>(program->planned_path_size()));
    for (const auto& p : program->planned_path()) {
      out.planned_path.push_back(point(p.position()));
    }
  }
}

void FoxgloveChannels::to_state(const hmi::CellSnapshot& snapshot, scene::CellState& out) {
  out.stamp_ns = snapshot.stamp_ns();
  out.pose_estimate.reset();
  out.pose_setpoint.reset();
  out.centre_of_mass.reset();
  if (snapshot.has_pose_estimate() && snapshot.pose_source() != hmi::POSE_SOURCE_UNKNOWN) {
    out.pose_estimate = pose(snapshot.pose_estimate());
  }
  if (snapshot.has_pose_setpoint()) {
    out.pose_setpoint = pose(snapshot.pose_setpoint());
  }
  out.cables.resize(static_cast<std::size_t>(snapshot.cables_size()));
  for (int i = 0; i < snapshot.cables_size(); ++i) {
    const hmi::CableState& c = snapshot.cables(i);
    scene::CableValue& v = out.cables[static_cast<std::size_t>(i)];
    v.tangent_point = c.has_tangent_point() ? std::optional(point(c.tangent_point())) : std::nullopt;
    v.anchor_point = c.has_anchor_point() ? std::optional(point(c.anchor_point())) : std::nullopt;
    v.tension = c.tension();
    v.tension_min = c.tension_min();
    v.tension_max = c.tension_max();
    v.swivel_angle = c.swivel_angle();
  }
  out.plates.resize(static_cast<std::size_t>(snapshot.plates_size()));
  for (int i = 0; i < snapshot.plates_size(); ++i) {
    const hmi::Plate& p = snapshot.plates(i);
    scene::PlateValue& v = out.plates[static_cast<std::size_t>(i)];
    v.name = p.name();
    v.category = p.category();
    v.pose = pose(p.pose());
    v.size = point(p.size());
    v.attached = p.attached();
  }
  if (snapshot.has_payload() && snapshot.payload().valid() && snapshot.payload().has_centre_of_mass()) {
    out.centre_of_mass = point(snapshot.payload().centre_of_mass());
  }
}

std::vector<FoxgloveChannels::Payload> FoxgloveChannels::update(const hmi::CellSnapshot& snapshot,
                                                                 const hmi::CellGeometry* geometry,
                                                                 std::uint64_t geometry_version,
                                                                 const hmi::ProgramText* program,
                                                                 std::uint64_t program_version) {
  const bool statics_changed = !sent_static_ || geometry_version != static_geometry_version_ ||
                               program_version != static_program_version_;
  if (statics_changed) {
    to_static(geometry, program, cell_);
  }
  const bool include_static = statics_changed || ++since_static_ >= static_period_;
  if (include_static) {
    since_static_ = 0;
    sent_static_ = true;
    static_geometry_version_ = geometry_version;
    static_program_version_ = program_version;
  }
  to_state(snapshot, state_);

  std::vector<Payload> out;
  out.reserve(6);
  ::foxglove::FrameTransforms transforms;
  scene::frame_transforms(cell_, state_, transforms);
  out.push_back({ServerChannel::transforms, serialized(transforms)});
  ::foxglove::SceneUpdate update;
  scene::scene_update(cell_, state_, include_static, update);
  out.push_back({ServerChannel::scene, serialized(update)});
  ::foxglove::PoseInFrame pose_message;
  if (state_.pose_estimate) {
    scene::pose_in_frame(state_.stamp_ns, *state_.pose_estimate, pose_message);
    out.push_back({ServerChannel::pose_estimate, serialized(pose_message)});
  }
  if (state_.pose_setpoint) {
    scene::pose_in_frame(state_.stamp_ns, *state_.pose_setpoint, pose_message);
    out.push_back({ServerChannel::pose_setpoint, serialized(pose_message)});
  }
  out.push_back({ServerChannel::safety, serialized(snapshot.safety())});
  out.push_back({ServerChannel::motion, serialized(snapshot.motion())});
  return out;
}

} // namespace cdpr::gateway
