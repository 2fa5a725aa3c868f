#include "cdpr/gateway_dds/snapshot_assembler.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "cdpr/trajectory/gcode_interpreter.hpp"

namespace cdpr::gateway_dds {
namespace {

void set_vector(const Vec3& v, hmi::Vector3& out) {
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
}

const char* tension_source_name(cdpr_TensionSource source) {
  switch (source) {
    case cdpr_TENSION_SOURCE_SENSORS: return "sensors";
    case cdpr_TENSION_SOURCE_TORQUES: return "torques";
    case cdpr_TENSION_SOURCE_RAW_TORQUES: return "raw torques";
  }
  return "unknown";
}

const char* cause_name(cdpr_SafetyCauseCode code) {
  switch (code) {
    case cdpr_SAFETY_CAUSE_EMERGENCY_STOP: return "emergency stop";
    case cdpr_SAFETY_CAUSE_SERVICE_LOST: return "service lost";
    case cdpr_SAFETY_CAUSE_DEADLINE_MISSED: return "deadline missed";
    case cdpr_SAFETY_CAUSE_TENSION_LOW: return "tension low";
    case cdpr_SAFETY_CAUSE_TENSION_HIGH: return "tension high";
    case cdpr_SAFETY_CAUSE_SPEED: return "speed";
    case cdpr_SAFETY_CAUSE_WORKSPACE: return "workspace";
    case cdpr_SAFETY_CAUSE_PAYLOAD: return "payload";
    case cdpr_SAFETY_CAUSE_CABLE_FAILURE: return "cable failure";
    case cdpr_SAFETY_CAUSE_TDA_INFEASIBLE: return "tension distribution infeasible";
    case cdpr_SAFETY_CAUSE_DRIVE_FAULT: return "drive fault";
    case cdpr_SAFETY_CAUSE_SENSOR_FAULT: return "sensor fault";
    case cdpr_SAFETY_CAUSE_POSE_ESTIMATE: return "pose estimate";
    case cdpr_SAFETY_CAUSE_OTHER: return "other";
  }
  return "unknown";
}

std::string_view bounded(const char* text, std::size_t capacity) {
  return {text, strnlen(text, capacity)};
}

}  // namespace

Pose pose_of(const double (&position)[3], const double (&orientation_wxyz)[4]) {
  Pose pose;
  pose.position = Vec3(position[0], position[1], position[2]);
  Eigen::Quaterniond q(orientation_wxyz[0], orientation_wxyz[1], orientation_wxyz[2], orientation_wxyz[3]);
  pose.rotation = q.norm() > 0.0 ? q.normalized().toRotationMatrix() : Mat3::Identity();
  return pose;
}

void set_pose(const Pose& pose, hmi::Pose& out) {
  set_vector(pose.position, *out.mutable_position());
  const Eigen::Quaterniond q(pose.rotation);
  auto& o = *out.mutable_orientation();
  o.set_x(q.x());
  o.set_y(q.y());
  o.set_z(q.z());
  o.set_w(q.w());
}

Pose pose_of(const hmi::Pose& pose) {
  Pose out;
  out.position = Vec3(pose.position().x(), pose.position().y(), pose.position().z());
  const auto& o = pose.orientation();
  Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
  out.rotation = q.norm() > 0.0 ? q.normalized().toRotationMatrix() : Mat3::Identity();
  return out;
}

hmi::MotionStateKind motion_state_of(cdpr_MotionState state, bool homing) {
  switch (state) {
    case cdpr_MOTION_STATE_IDLE:
    case cdpr_MOTION_STATE_LOADED: return hmi::MOTION_STATE_IDLE;
    case cdpr_MOTION_STATE_RUNNING: return hmi::MOTION_STATE_RUNNING;
    case cdpr_MOTION_STATE_PAUSED: return hmi::MOTION_STATE_PAUSED;
    case cdpr_MOTION_STATE_MOVING: return homing ? hmi::MOTION_STATE_HOMING : hmi::MOTION_STATE_MOVING_TO;
    case cdpr_MOTION_STATE_TELEOP: return hmi::MOTION_STATE_TELEOP;
    case cdpr_MOTION_STATE_STOPPING: return hmi::MOTION_STATE_STOPPING;
    case cdpr_MOTION_STATE_ERROR: return hmi::MOTION_STATE_ERROR;
  }
  return hmi::MOTION_STATE_UNKNOWN;
}

hmi::SafetyStateKind safety_state_of(cdpr_SafetyStateKind state) {
  switch (state) {
    case cdpr_SAFETY_NORMAL: return hmi::SAFETY_STATE_OPERATIONAL;
    case cdpr_SAFETY_STOPPING: return hmi::SAFETY_STATE_STOPPING;
    case cdpr_SAFETY_STOPPED:
    case cdpr_SAFETY_FAULT: return hmi::SAFETY_STATE_STOPPED;
  }
  return hmi::SAFETY_STATE_UNKNOWN;
}

hmi::StopCategory stop_category_of(cdpr_StopCategory category) {
  switch (category) {
    case cdpr_STOP_CATEGORY_NONE: return hmi::STOP_CATEGORY_NONE;
    case cdpr_STOP_CATEGORY_STO: return hmi::STOP_CATEGORY_0;
    case cdpr_STOP_CATEGORY_SS1: return hmi::STOP_CATEGORY_1;
  }
  return hmi::STOP_CATEGORY_NONE;
}

int plate_index(const CellModel& cell, std::string_view name) {
  for (std::size_t i = 0; i < cell.plates.size(); ++i) {
    if (cell.plates[i].id == name) return static_cast<int>(i);
  }
  return -1;
}

SnapshotAssembler::SnapshotAssembler(const CellModel& cell, SnapshotOptions options)
    : cell_(&cell), options_(options), plates_(cell) {
  geometry_.reset(cell);
}

void SnapshotAssembler::update_plates(const CellInputs& in, const std::optional<Pose>& platform) {
  int attached = -1;
  if (in.truth) {
    attached = plate_index(*cell_, bounded(in.truth->attached_plate_id, sizeof in.truth->attached_plate_id));
  }
  plates_.update(attached, platform);
}

void SnapshotAssembler::assemble(const CellInputs& in, hmi::CellSnapshot& out) {
  out.Clear();
  const CellModel& cell = *cell_;
  const std::uint64_t cycle = in.drive ? in.drive->cycle : 0;
  if (in.drive) {
    out.set_cycle(in.drive->cycle);
    out.set_stamp_ns(static_cast<std::uint64_t>(std::max<std::int64_t>(0, in.drive->stamp_ns)));
  }
  out.set_simulated(in.truth.has_value());

  // Pose: estimate, else the setpoint (no forward kinematics in the gateway).
  std::optional<Pose> shown;
  const bool estimate_fresh = in.pose && in.pose->valid &&
                              (cycle < in.pose->cycle || cycle - in.pose->cycle <= options_.pose_stale_cycles);
  if (estimate_fresh) {
    shown = pose_of(in.pose->position, in.pose->orientation);
    out.set_pose_source(hmi::POSE_SOURCE_ESTIMATE);
  } else if (in.setpoint) {
    shown = pose_of(in.setpoint->position, in.setpoint->orientation);
    out.set_pose_source(hmi::POSE_SOURCE_SETPOINT);
  } else {
    out.set_pose_source(hmi::POSE_SOURCE_UNKNOWN);
  }
  if (shown) set_pose(*shown, *out.mutable_pose_estimate());
  if (in.setpoint) set_pose(pose_of(in.setpoint->position, in.setpoint->orientation), *out.mutable_pose_setpoint());

  // Cables.
  bool have_geometry = false;
  if (shown) {
    const GeometryStatus status = compute_cable_geometry(cell, KinematicModel::kPulleys, *shown, geometry_);
    have_geometry = status != GeometryStatus::kDegenerate;
  }
  const bool tension_fresh =
      in.tension && (cycle < in.tension->cycle || cycle - in.tension->cycle <= options_.tension_stale_cycles);
  for (int i = 0; i < kCableCount; ++i) {
    auto& cable = *out.add_cables();
    cable.set_tension_min(cell.tension.min);
    cable.set_tension_max(cell.tension.max);
    if (tension_fresh && in.tension->sensor_status[i] == cdpr_SENSOR_OK) {
      cable.set_tension(in.tension->t[i]);
      cable.set_tension_measured(true);
    } else if (in.drive) {
      const auto& drive = cell.drives[static_cast<std::size_t>(i)];
      cable.set_tension(in.drive->torque_measured[i] * drive.gear_ratio / drive.winch_radius);
      cable.set_tension_measured(false);
    }
    if (have_geometry) {
      // The model's e_i points from the anchor towards the exit; the HMI wants exit -> anchor.
      set_vector(-geometry_.direction.col(i), *cable.mutable_direction());
      cable.set_swivel_angle(geometry_.swivel_angle(i));
      cable.set_length(geometry_.length(i));
      set_vector(geometry_.exit.col(i), *cable.mutable_tangent_point());
      set_vector(geometry_.anchor.col(i), *cable.mutable_anchor_point());
    }
  }

  // Magnets, plates, I/O.
  update_plates(in, shown);
  const std::size_t magnet_count =
      in.io ? std::min<std::size_t>(in.io->magnet_count, cdpr_MAX_MAGNETS) : cell.magnets.size();
  int attached = -1;
  if (in.truth) attached = plate_index(cell, bounded(in.truth->attached_plate_id, sizeof in.truth->attached_plate_id));
  for (std::size_t m = 0; m < magnet_count; ++m) {
    auto& magnet = *out.add_magnets();
    magnet.set_index(static_cast<std::uint32_t>(m));
    if (!in.io) continue;
    magnet.set_on(in.io->magnet_on[m]);
    magnet.set_plate_attached(in.io->magnet_holding[m]);
    if (in.io->magnet_holding[m] && attached >= 0) {
      magnet.set_plate_id(static_cast<std::uint32_t>(attached + 1));
      magnet.set_plate_category(cell.plates[static_cast<std::size_t>(attached)].category);
    }
  }
  for (std::size_t p = 0; p < cell.plates.size(); ++p) {
    const auto& plate = cell.plates[p];
    auto& message = *out.add_plates();
    message.set_id(static_cast<std::uint32_t>(p + 1));
    message.set_name(plate.id);
    message.set_category(plate.category);
    set_pose(plates_.plates()[p].pose, *message.mutable_pose());
    set_vector(plate.size, *message.mutable_size());
    message.set_mass(plate.mass);
    message.set_attached(plates_.plates()[p].attached);
  }
  if (in.io) {
    auto& io = *out.mutable_io();
    io.set_water_jet_on(in.io->water_jet_on);
    const double stroke = cell.tool_axis.stroke;
    io.set_tool_axis_deployed(stroke > 0.0 && in.io->tool_axis_position > 0.5 * stroke);
  }

  if (in.payload) {
    auto& payload = *out.mutable_payload();
    payload.set_mass(in.payload->payload_mass);
    set_vector(Vec3(in.payload->center_of_mass[0], in.payload->center_of_mass[1], in.payload->center_of_mass[2]),
               *payload.mutable_centre_of_mass());
    payload.set_valid(in.payload->valid);
    payload.set_source(std::string(tension_source_name(in.payload->source)) +
                       (in.payload->model == cdpr_PAYLOAD_MODEL_PULLEYS ? ", pulleys" : ", points"));
  }

  auto& safety = *out.mutable_safety();
  if (in.safety != nullptr) {
    safety.set_state(safety_state_of(in.safety->state));
    safety.set_stop_category(stop_category_of(in.safety->stop_category));
    for (std::uint32_t c = 0; c < in.safety->causes._length; ++c) {
      const cdpr_SafetyCause& cause = in.safety->causes._buffer[c];
      const bool has_text = cause.text != nullptr && cause.text[0] != '\0';
      const std::string text = has_text ? std::string(cause.text) : std::string(cause_name(cause.code));
      safety.add_causes(text);
      auto& detail = *safety.add_cause_details();
      detail.set_text(text);
      detail.set_category(stop_category_of(cause.category));
      detail.set_cycle(cause.cycle);
      detail.set_active(cause.active);
      const std::int64_t now_stamp = in.drive ? in.drive->stamp_ns : in.safety->causes._buffer[c].stamp_ns;
      detail.set_age_s(std::max<double>(0.0, static_cast<double>(now_stamp - cause.stamp_ns) * 1e-9));
    }
    safety.set_latched(in.safety->latched);
    safety.set_reset_allowed(in.safety->reset_allowed);
    safety.set_seq(in.safety->seq);
  } else {
    safety.set_state(hmi::SAFETY_STATE_UNKNOWN);
  }

  if (in.pacing) *out.mutable_pacing() = *in.pacing;

  auto& motion = *out.mutable_motion();
  if (in.motion != nullptr) {
    motion.set_state(motion_state_of(in.motion->state, in.motion_homing));
    if (in.motion->program_name != nullptr) motion.set_program_name(in.motion->program_name);
    motion.set_running_line(static_cast<std::uint32_t>(std::max(0, in.motion->line)));
    motion.set_progress(std::clamp(in.motion->progress, 0.0, 1.0));
    if (in.motion->error_text != nullptr && in.motion->error_text[0] != '\0') {
      auto& error = *motion.mutable_error();
      error.set_line(static_cast<std::uint32_t>(std::max(0, in.motion->error_line)));
      error.set_column(static_cast<std::uint32_t>(std::max(0, in.motion->error_column)));
      error.set_text(in.motion->error_text);
    }
    if (in.motion->state == cdpr_MOTION_STATE_MOVING && in.motion_target) {
      set_pose(*in.motion_target, *motion.mutable_target());
    }
    const bool program = in.motion->state == cdpr_MOTION_STATE_RUNNING ||
                         in.motion->state == cdpr_MOTION_STATE_PAUSED ||
                         in.motion->state == cdpr_MOTION_STATE_STOPPING;
    if (program && in.motion->work_offset >= 0 && in.motion->work_offset <= 9) {
      auto& offset = *motion.mutable_work_offset();
      offset.set_code(work_offset_code(in.motion->work_offset));
      if (in.motion->work_piece != nullptr) offset.set_work_piece(in.motion->work_piece);
      set_vector(Vec3(in.motion->work_origin[0], in.motion->work_origin[1], in.motion->work_origin[2]),
                 *offset.mutable_origin());
      offset.set_rotation(in.motion->work_origin[3]);
    }
  } else {
    motion.set_state(hmi::MOTION_STATE_UNKNOWN);
  }

  if (in.control) {
    auto& control = *out.mutable_control();
    bool any_alpha = false;
    for (int i = 0; i < kCableCount; ++i) {
      control.add_joint_error(in.control->e_q[i]);
      any_alpha = any_alpha || in.control->alpha[i] != 0.0;
    }
    if (any_alpha) {
      for (int i = 0; i < kCableCount; ++i) control.add_alpha(in.control->alpha[i]);
    }
    control.set_tda_feasible(in.control->tda_feasible);
    control.set_tda_feasible_area(in.control->tda_polygon_area);
    control.set_compute_time(static_cast<double>(in.control->compute_time_ns) * 1e-9);
  }
}

}  // namespace cdpr::gateway_dds
