#include "example_cell_messages.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace cdpr::gateway::testing {
namespace {

constexpr std::size_t cable_count = 8;
constexpr std::uint64_t drive_period_ns = 2'000'000; // 500 Hz
constexpr std::uint64_t epoch_ns = 1'700'000'000'000'000'000ULL;

void set_vector(hmi::Vector3* vector, double x, double y, double z) {
  vector->set_x(x);
  vector->set_y(y);
  vector->set_z(z);
}

void set_pose(hmi::Pose* pose, double x, double y, double z, double yaw) {
  set_vector(pose->mutable_position(), x, y, z);
  pose->mutable_orientation()->set_x(0.0);
  pose->mutable_orientation()->set_y(0.0);
  pose->mutable_orientation()->set_z(std::sin(yaw / 2.0));
  pose->mutable_orientation()->set_w(std::cos(yaw / 2.0));
}

// Frame corners of the example cell [m]: 4 m x 3 m x 2.5 m, pulleys at the top corners (twice).
constexpr double frame_x = 4.0;
constexpr double frame_y = 3.0;
constexpr double frame_z = 2.5;

void exit_point(std::size_t cable, double& x, double& y, double& z) {
  const std::size_t corner = cable / 2;
  x = (corner == 1 || corner == 2) ? frame_x / 2.0 : -frame_x / 2.0;
  y = (corner >= 2) ? frame_y / 2.0 : -frame_y / 2.0;
  z = frame_z - 0.05 * static_cast<double>(cable % 2);
}

} // namespace

hmi::CellSnapshot example_snapshot(std::uint64_t cycle, std::size_t plate_count) {
  hmi::CellSnapshot snapshot;
  const double t = static_cast<double>(cycle) * 0.002; // [s]
  snapshot.set_stamp_ns(epoch_ns + cycle * drive_period_ns);
  snapshot.set_cycle(cycle);
  const double px = 0.5 * std::cos(0.2 * t);
  const double py = 0.5 * std::sin(0.2 * t);
  const double pz = 1.0;
  set_pose(snapshot.mutable_pose_estimate(), px + 0.001, py - 0.001, pz, 0.01);
  set_pose(snapshot.mutable_pose_setpoint(), px, py, pz, 0.0);
  for (std::size_t i = 0; i < cable_count; ++i) {
    double ex = 0.0;
    double ey = 0.0;
    double ez = 0.0;
    exit_point(i, ex, ey, ez);
    const double dx = px - ex;
    const double dy = py - ey;
    const double dz = pz - ez;
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    auto* cable = snapshot.add_cables();
    set_vector(cable->mutable_direction(), dx / length, dy / length, dz / length);
    cable->set_tension(400.0 + 25.0 * static_cast<double>(i));
    cable->set_tension_min(100.0);
    cable->set_tension_max(3000.0);
    cable->set_swivel_angle(std::atan2(dy, dx));
    cable->set_tension_measured(true);
    cable->set_length(length);
    // Tangent point: 4 cm from the exit point towards the platform; anchor near the platform centre.
    set_vector(cable->mutable_tangent_point(), ex + 0.04 * dx / length, ey + 0.04 * dy / length, ez + 0.04 * dz / length);
    set_vector(cable->mutable_anchor_point(), px + (ex > 0 ? 0.2 : -0.2), py + (ey > 0 ? 0.15 : -0.15), pz + 0.1);
  }
  for (std::uint32_t i = 0; i < 4; ++i) {
    auto* magnet = snapshot.add_magnets();
    magnet->set_index(i);
    magnet->set_on(i == 0);
    magnet->set_plate_attached(i == 0);
    if (i == 0) {
      magnet->set_plate_id(7);
      magnet->set_plate_category("steel-600x400");
    }
  }
  for (std::size_t i = 0; i < plate_count; ++i) {
    auto* plate = snapshot.add_plates();
    plate->set_id(static_cast<std::uint32_t>(7 + i));
    plate->set_category(i % 2 == 0 ? "steel-600x400" : "aluminium-400x300");
    set_pose(plate->mutable_pose(), -1.5 + 0.7 * static_cast<double>(i), 1.0, 0.01, 0.0);
    set_vector(plate->mutable_size(), 0.6, 0.4, 0.01);
    plate->set_mass(i % 2 == 0 ? 18.8 : 3.2);
    plate->set_attached(i == 0);
    std::string name = std::to_string(7 + i);
    name.insert(name.begin(), 'M'); // (not "M" + ...: GCC 12 -Wrestrict false positive at -O3)
    plate->set_name(name);
  }
  auto* payload = snapshot.mutable_payload();
  payload->set_mass(18.6);
  set_vector(payload->mutable_centre_of_mass(), 0.01, -0.02, -0.15);
  payload->set_valid(true);
  payload->set_source("tensions");
  auto* safety = snapshot.mutable_safety();
  safety->set_state(hmi::SAFETY_STATE_OPERATIONAL);
  safety->set_stop_category(hmi::STOP_CATEGORY_NONE);
  safety->set_reset_allowed(false);
  safety->set_seq(42);
  auto* motion = snapshot.mutable_motion();
  motion->set_state(hmi::MOTION_STATE_RUNNING);
  motion->set_program_name("pick_and_place");
  motion->set_running_line(12);
  motion->set_progress(0.25);
  motion->mutable_work_offset()->set_code("G56");
  motion->mutable_work_offset()->set_work_piece("stand 2");
  set_vector(motion->mutable_work_offset()->mutable_origin(), 0.3, 1.4, 0.5);
  motion->mutable_work_offset()->set_rotation(0.0);
  auto* control = snapshot.mutable_control();
  for (std::size_t i = 0; i < cable_count; ++i) {
    control->add_joint_error(1e-4 * static_cast<double>(i));
    control->add_alpha(0.5);
  }
  control->set_tda_feasible(true);
  control->set_tda_feasible_area(1.25e5);
  control->set_compute_time(1.5e-4);
  snapshot.mutable_io()->set_water_jet_on(false);
  snapshot.mutable_io()->set_tool_axis_deployed(false);
  snapshot.set_simulated(true);
  snapshot.set_pose_source(hmi::POSE_SOURCE_ESTIMATE);
  return snapshot;
}

hmi::CellGeometry example_geometry() {
  hmi::CellGeometry geometry;
  geometry.set_stamp_ns(epoch_ns);
  geometry.set_cell_name("romp");
  for (std::size_t i = 0; i < cable_count; ++i) {
    double ex = 0.0;
    double ey = 0.0;
    double ez = 0.0;
    exit_point(i, ex, ey, ez);
    auto* cable = geometry.add_cables();
    set_vector(cable->mutable_exit_point(), ex, ey, ez);
    set_vector(cable->mutable_anchor(), ex > 0 ? 0.2 : -0.2, ey > 0 ? 0.15 : -0.15, 0.1);
    cable->set_pulley_radius(0.04);
    set_vector(cable->mutable_pulley_axis(), 0.0, 0.0, 1.0);
    cable->set_tension_min(100.0);
    cable->set_tension_max(3000.0);
  }
  set_vector(geometry.mutable_frame_size(), frame_x, frame_y, frame_z);
  set_pose(geometry.mutable_home_pose(), 0.0, 0.0, 1.0, 0.0);
  set_vector(geometry.mutable_workspace()->mutable_min(), -1.6, -1.1, 0.2);
  set_vector(geometry.mutable_workspace()->mutable_max(), 1.6, 1.1, 2.0);
  geometry.mutable_camera()->set_stream_url("http://127.0.0.1:8081/stream.mjpg");
  set_pose(geometry.mutable_camera()->mutable_mount(), 0.0, 0.0, -0.1, 0.0);
  geometry.mutable_camera()->set_horizontal_fov(1.2);
  geometry.mutable_camera()->set_width(1280);
  geometry.mutable_camera()->set_height(720);
  geometry.set_magnet_count(4);
  set_vector(geometry.mutable_platform_size(), 0.5, 0.4, 0.2);
  for (std::uint32_t i = 0; i < 4; ++i) {
    auto* magnet = geometry.add_magnets();
    magnet->set_index(i);
    set_vector(magnet->mutable_position(), i % 2 == 0 ? 0.15 : -0.15, i < 2 ? 0.1 : -0.1, -0.1);
    magnet->set_radius(0.05);
    magnet->set_capacity(150.0);
  }
  return geometry;
}

hmi::ProgramText example_program() {
  hmi::ProgramText program;
  program.set_stamp_ns(epoch_ns + 1'000'000'000ULL);
  program.set_name("pick_and_place");
  program.set_text("G90\nG0 X0 Y0 Z1000\nM100 P0 ; magnet 0 on\nG1 X500 Y200 Z1000 F200\n");
  program.set_builtin(true);
  program.add_builtin_names("pick_and_place");
  program.add_builtin_names("square");
  const double path[4][3] = {{0.0, 0.0, 1.0}, {0.25, 0.1, 1.0}, {0.5, 0.2, 1.0}, {0.5, 0.2, 0.8}};
  for (std::size_t i = 0; i < 4; ++i) {
    auto* point = program.add_planned_path();
    set_vector(point->mutable_position(), path[i][0], path[i][1], path[i][2]);
    point->set_line(i == 0 ? 2U : 4U);
  }
  program.set_planned_duration(12.5);
  return program;
}

hmi::PartEvent example_part_event(std::uint32_t plate_id) {
  hmi::PartEvent event;
  event.set_stamp_ns(epoch_ns + 2'000'000'000ULL + plate_id);
  event.set_kind(hmi::PART_EVENT_PICKED);
  event.set_plate_id(plate_id);
  event.set_category("steel-600x400");
  set_pose(event.mutable_pose(), -1.5, 1.0, 0.01, 0.0);
  event.set_measured_mass(18.6);
  event.set_program_name("pick_and_place");
  event.set_program_line(3);
  event.set_operator_name("alice");
  std::string plate_name = std::to_string(plate_id);
  plate_name.insert(plate_name.begin(), 'M');
  event.set_plate_name(plate_name);
  return event;
}

hmi::SessionState example_session_state() {
  hmi::SessionState state;
  state.set_stamp_ns(epoch_ns + 3'000'000'000ULL);
  state.set_session_id(3);
  state.set_role(hmi::ROLE_OPERATOR);
  state.set_user_name("alice");
  state.set_authenticated(true);
  state.set_lease_held(true);
  state.set_lease_held_by_you(true);
  state.set_lease_holder("alice");
  return state;
}

hmi::TeleopInput example_teleop(std::uint64_t seq, bool dead_man) {
  hmi::TeleopInput input;
  for (const double value : {0.5, -0.25, 0.0, 0.0, 0.0, 0.125}) {
    input.add_twist(value);
  }
  input.set_dead_man(dead_man);
  input.set_seq(seq);
  return input;
}

hmi::MagnetCommand example_magnet_command() {
  hmi::MagnetCommand command;
  command.set_index(2);
  command.set_on(true);
  return command;
}

hmi::ProgramCommand example_program_command() {
  hmi::ProgramCommand command;
  command.set_action(hmi::PROGRAM_ACTION_MOVE_TO);
  set_pose(command.mutable_target(), 0.3, -0.2, 1.1, std::numbers::pi / 2.0);
  return command;
}

hmi::SafetyCommand example_safety_command(hmi::SafetyAction action) {
  hmi::SafetyCommand command;
  command.set_action(action);
  return command;
}

hmi::IoCommand example_io_command() {
  hmi::IoCommand command;
  command.set_action(hmi::IO_ACTION_WATER_JET);
  command.set_on(true);
  return command;
}

hmi::CalibrationCommand example_calibration_command() {
  hmi::CalibrationCommand command;
  command.set_action(hmi::CALIBRATION_ACTION_START);
  command.set_torque(1.0);
  command.set_home_confirmed(true);
  return command;
}

} // namespace cdpr::gateway::testing
