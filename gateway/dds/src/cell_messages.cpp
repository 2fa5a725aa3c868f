#include "cdpr/gateway_dds/cell_messages.hpp"

#include "cdpr/model/plate_poses.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "cdpr/gateway_dds/snapshot_assembler.hpp"
#include "cdpr/trajectory/builtin_programs.hpp"
#include "cdpr/trajectory/program_loader.hpp"
#include "cdpr/trajectory/workspace_checker.hpp"

namespace cdpr::gateway_dds {
namespace {

void set_vector(const Vec3& v, hmi::Vector3& out) {
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
}

}  // namespace

hmi::CellGeometry make_cell_geometry(const CellModel& cell, std::uint64_t stamp_ns) {
  hmi::CellGeometry geometry;
  geometry.set_stamp_ns(stamp_ns);
  geometry.set_cell_name(cell.name);
  for (int i = 0; i < kCableCount; ++i) {
    auto& cable = *geometry.add_cables();
    const auto& pulley = cell.pulleys[static_cast<std::size_t>(i)];
    set_vector(cell.exit_points.col(i), *cable.mutable_exit_point());
    set_vector(cell.anchors_platform.col(i), *cable.mutable_anchor());
    cable.set_pulley_radius(pulley.radius);
    set_vector(pulley.swivel_axis, *cable.mutable_pulley_axis());
    cable.set_tension_min(cell.tension.min);
    cable.set_tension_max(cell.tension.max);
  }
  // Frame: the box of the exit points, from the floor (z = 0) up.
  const Vec3 lo = cell.exit_points.rowwise().minCoeff();
  const Vec3 hi = cell.exit_points.rowwise().maxCoeff();
  set_vector(Vec3(hi.x() - lo.x(), hi.y() - lo.y(), std::max(hi.z(), hi.z() - lo.z())), *geometry.mutable_frame_size());
  set_pose(cell.home, *geometry.mutable_home_pose());
  set_vector(cell.workspace.min, *geometry.mutable_workspace()->mutable_min());
  set_vector(cell.workspace.max, *geometry.mutable_workspace()->mutable_max());
  const auto& camera = cell.hmi.camera;
  if (camera.vertical_fov > 0.0) {
    auto& info = *geometry.mutable_camera();
    info.set_stream_url(camera.stream_url);
    // Cell file: x right, y down, z forward. HMI: looks along -z, x right, y up (rotated pi about x).
    Pose mount;
    mount.position = camera.position_platform;
    mount.rotation = camera.rotation_platform * Vec3(1.0, -1.0, -1.0).asDiagonal();
    set_pose(mount, *info.mutable_mount());
    constexpr unsigned width = 1280;
    constexpr unsigned height = 720;
    info.set_width(width);
    info.set_height(height);
    info.set_horizontal_fov(2.0 * std::atan(std::tan(camera.vertical_fov / 2.0) * width / height));
  }
  for (const Plate& plate : cell.plates) {
    const auto stand = plate_stand(plate);
    if (!stand) continue;
    auto& message = *geometry.add_stands();
    message.set_plate(plate.id);
    set_vector(stand->centre, *message.mutable_centre());
    set_vector(stand->size, *message.mutable_size());
  }
  geometry.set_magnet_count(static_cast<std::uint32_t>(cell.magnets.size()));
  set_vector(cell.platform_size, *geometry.mutable_platform_size());
  for (std::size_t m = 0; m < cell.magnets.size(); ++m) {
    auto& magnet = *geometry.add_magnets();
    magnet.set_index(static_cast<std::uint32_t>(m));
    set_vector(cell.magnets[m].position_platform, *magnet.mutable_position());
    magnet.set_radius(cell.magnets[m].radius);
    magnet.set_capacity(cell.magnets[m].capacity);
  }
  return geometry;
}

PlannedPath plan_program_path(const CellModel& cell, std::string_view name, std::string_view text, bool builtin,
                              const Pose& start, const PathOptions& options) {
  PlannedPath result;
  try {
    const BoxWorkspaceChecker checker(cell);
    ProgramOptions program_options;
    program_options.start = start;
    program_options.checker = &checker;
    program_options.dynamic_check = false;
    const LoadedProgram program = builtin ? load_builtin_program(name, cell, program_options)
                                          : load_gcode_program(text, name, cell, program_options);
    if (!program.ok()) {
      result.error = program.errors.empty() ? std::string("program not planned") : program.errors.front().to_string();
      return result;
    }
    const Trajectory& trajectory = *program.trajectory;
    result.duration = trajectory.duration();
    const std::size_t samples = std::max<std::size_t>(2, options.max_points);
    TrajectorySample sample;
    Vec3 last = Vec3::Constant(1e300);
    for (std::size_t k = 0; k < samples; ++k) {
      const double t = result.duration * static_cast<double>(k) / static_cast<double>(samples - 1);
      trajectory.sample(t, sample);
      const bool final_point = k + 1 == samples;
      if (!final_point && (sample.pose.position - last).norm() < options.min_spacing) continue;
      last = sample.pose.position;
      auto& point = *result.points.Add();
      set_vector(sample.pose.position, *point.mutable_position());
      point.set_line(static_cast<std::uint32_t>(std::max(0, sample.line)));
    }
    result.ok = true;
  } catch (const std::exception& error) {
    result.error = error.what();
  }
  return result;
}

}  // namespace cdpr::gateway_dds
