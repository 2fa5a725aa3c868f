#include "cdpr/foxglove/cell_scene.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

namespace cdpr::foxglove_scene {

namespace {

namespace fg = ::foxglove;

void set_time(std::uint64_t stamp_ns, google::protobuf::Timestamp& out) {
  out.set_seconds(static_cast<std::int64_t>(stamp_ns / 1'000'000'000ULL));
  out.set_nanos(static_cast<std::int32_t>(stamp_ns % 1'000'000'000ULL));
}

void set_point(const Point& p, fg::Point3& out) {
  out.set_x(p[0]);
  out.set_y(p[1]);
  out.set_z(p[2]);
}

void set_pose(const PoseValue& pose, fg::Pose& out) {
  out.mutable_position()->set_x(pose.position[0]);
  out.mutable_position()->set_y(pose.position[1]);
  out.mutable_position()->set_z(pose.position[2]);
  out.mutable_orientation()->set_x(pose.orientation[0]);
  out.mutable_orientation()->set_y(pose.orientation[1]);
  out.mutable_orientation()->set_z(pose.orientation[2]);
  out.mutable_orientation()->set_w(pose.orientation[3]);
}

void set_identity(fg::Pose& out) { out.mutable_orientation()->set_w(1.0); }

void set_colour(std::uint32_t rgb, double alpha, fg::Color& out) {
  out.set_r(static_cast<double>((rgb >> 16) & 0xFF) / 255.0);
  out.set_g(static_cast<double>((rgb >> 8) & 0xFF) / 255.0);
  out.set_b(static_cast<double>(rgb & 0xFF) / 255.0);
  out.set_a(alpha);
}

fg::SceneEntity& entity(fg::SceneUpdate& out, std::uint64_t stamp_ns, std::string_view frame, std::string_view id) {
  fg::SceneEntity& e = *out.add_entities();
  set_time(stamp_ns, *e.mutable_timestamp());
  e.set_frame_id(std::string(frame));
  e.set_id(std::string(id));
  e.set_frame_locked(frame != kBaseFrame);
  return e;
}

fg::LinePrimitive& line(fg::SceneEntity& e, fg::LinePrimitive::Type type, double thickness, std::uint32_t rgb,
                        double alpha) {
  fg::LinePrimitive& l = *e.add_lines();
  l.set_type(type);
  set_identity(*l.mutable_pose());
  l.set_thickness(thickness);
  l.set_scale_invariant(false);
  set_colour(rgb, alpha, *l.mutable_color());
  return l;
}

// Rotation by `angle` [rad] about the unit axis `axis`, as a quaternion (x, y, z, w).
Quaternion axis_angle(const Point& axis, double angle) {
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(n > 0.0) || !std::isfinite(angle)) return {0, 0, 0, 1};
  const double s = std::sin(0.5 * angle) / n;
  return {axis[0] * s, axis[1] * s, axis[2] * s, std::cos(0.5 * angle)};
}

// A stable colour per part category (the same category always gets the same colour).
std::uint32_t category_colour(const std::string& category) {
  static constexpr std::array<std::uint32_t, 6> palette{0x4e79a7, 0xf28e2b, 0x76b7b2, 0xedc948, 0xb07aa1, 0x9c755f};
  return palette[std::hash<std::string>{}(category) % palette.size()];
}

constexpr std::uint32_t kFrameColour = 0x6b7280;
constexpr std::uint32_t kPulleyColour = 0xc0c6cf;
constexpr std::uint32_t kPlatformColour = 0x3b82f6;
constexpr std::uint32_t kWorkspaceColour = 0x22d3ee;
constexpr std::uint32_t kPathColour = 0xf5f5f5;
constexpr std::uint32_t kCentreOfMassColour = 0xe11d48;
constexpr std::uint32_t kStandColour = 0x52525b;

}  // namespace

TensionLevel tension_level(double tension, double tension_min, double tension_max) noexcept {
  if (!std::isfinite(tension) || !std::isfinite(tension_min) || !std::isfinite(tension_max) ||
      tension_max <= tension_min) {
    return TensionLevel::unknown;
  }
  if (tension <= tension_min || tension >= tension_max) return TensionLevel::limit;
  const double near_min = tension_min + std::abs(tension_min) * kNearLimitFraction;
  const double near_max = tension_max - std::abs(tension_max) * kNearLimitFraction;
  if (tension < near_min || tension > near_max) return TensionLevel::near;
  return TensionLevel::ok;
}

std::uint32_t tension_colour(TensionLevel level) noexcept {
  switch (level) {
    case TensionLevel::ok:
      return 0x2ecc71;
    case TensionLevel::near:
      return 0xffb000;
    case TensionLevel::limit:
      return 0xff3b30;
    case TensionLevel::unknown:
      break;
  }
  return 0x8a8f98;
}

std::string pulley_frame(std::size_t index) { return "pulley_" + std::to_string(index + 1); }

void frame_transforms(const CellStatic& cell, const CellState& state, fg::FrameTransforms& out) {
  out.Clear();
  const auto add = [&](std::string_view child, const PoseValue& pose) {
    fg::FrameTransform& t = *out.add_transforms();
    set_time(state.stamp_ns, *t.mutable_timestamp());
    t.set_parent_frame_id(std::string(kBaseFrame));
    t.set_child_frame_id(std::string(child));
    t.mutable_translation()->set_x(pose.position[0]);
    t.mutable_translation()->set_y(pose.position[1]);
    t.mutable_translation()->set_z(pose.position[2]);
    t.mutable_rotation()->set_x(pose.orientation[0]);
    t.mutable_rotation()->set_y(pose.orientation[1]);
    t.mutable_rotation()->set_z(pose.orientation[2]);
    t.mutable_rotation()->set_w(pose.orientation[3]);
  };
  if (state.pose_estimate) add(kPlatformFrame, *state.pose_estimate);
  if (state.pose_setpoint) add(kSetpointFrame, *state.pose_setpoint);
  for (std::size_t i = 0; i < cell.pulleys.size(); ++i) {
    const double swivel = i < state.cables.size() ? state.cables[i].swivel_angle : 0.0;
    add(pulley_frame(i), {cell.pulleys[i].exit_point, axis_angle(cell.pulleys[i].swivel_axis, swivel)});
  }
}

void scene_update(const CellStatic& cell, const CellState& state, bool include_static, fg::SceneUpdate& out) {
  out.Clear();
  const std::uint64_t t = state.stamp_ns;
  if (include_static) {
    fg::SceneEntity& frame = entity(out, t, kBaseFrame, "frame");
    fg::LinePrimitive& posts = line(frame, fg::LinePrimitive::LINE_LIST, 0.04, kFrameColour, 1.0);
    for (const PulleyValue& p : cell.pulleys) {
      if (p.exit_point[2] <= 0.01) continue;  // a floor pulley has no post
      set_point({p.exit_point[0], p.exit_point[1], 0.0}, *posts.add_points());
      set_point(p.exit_point, *posts.add_points());
    }
    fg::SceneEntity& pulleys = entity(out, t, kBaseFrame, "pulleys");
    for (const PulleyValue& p : cell.pulleys) {
      fg::SpherePrimitive& s = *pulleys.add_spheres();
      set_pose({p.exit_point, {0, 0, 0, 1}}, *s.mutable_pose());
      const double d = std::max(2.0 * p.radius, 0.05);  // [m] diameter, visible for point exits
      s.mutable_size()->set_x(d);
      s.mutable_size()->set_y(d);
      s.mutable_size()->set_z(d);
      set_colour(kPulleyColour, 1.0, *s.mutable_color());
    }
    if (cell.workspace) {
      const Point& lo = (*cell.workspace)[0];
      const Point& hi = (*cell.workspace)[1];
      fg::SceneEntity& box = entity(out, t, kBaseFrame, "workspace");
      fg::LinePrimitive& edges = line(box, fg::LinePrimitive::LINE_LIST, 0.01, kWorkspaceColour, 0.8);
      const auto corner = [&](int k) -> Point {
        return {(k & 1) != 0 ? hi[0] : lo[0], (k & 2) != 0 ? hi[1] : lo[1], (k & 4) != 0 ? hi[2] : lo[2]};
      };
      for (int a = 0; a < 8; ++a) {
        for (int bit = 1; bit < 8; bit <<= 1) {
          if ((a & bit) != 0) continue;
          set_point(corner(a), *edges.add_points());
          set_point(corner(a | bit), *edges.add_points());
        }
      }
    }
    fg::SceneEntity& path = entity(out, t, kBaseFrame, "path");
    if (cell.planned_path.size() >= 2) {
      fg::LinePrimitive& strip = line(path, fg::LinePrimitive::LINE_STRIP, 0.01, kPathColour, 0.9);
      for (const Point& p : cell.planned_path) set_point(p, *strip.add_points());
    }
    fg::SceneEntity& stands = entity(out, t, kBaseFrame, "stands");
    for (const BoxValue& b : cell.stands) {
      fg::CubePrimitive& cube = *stands.add_cubes();
      set_pose({b.centre, {0, 0, 0, 1}}, *cube.mutable_pose());
      cube.mutable_size()->set_x(b.size[0]);
      cube.mutable_size()->set_y(b.size[1]);
      cube.mutable_size()->set_z(b.size[2]);
      set_colour(kStandColour, 1.0, *cube.mutable_color());
    }
  }

  if (state.pose_estimate) {
    fg::SceneEntity& platform = entity(out, t, kPlatformFrame, "platform");
    fg::CubePrimitive& body = *platform.add_cubes();
    set_identity(*body.mutable_pose());
    body.mutable_size()->set_x(cell.platform_size[0]);
    body.mutable_size()->set_y(cell.platform_size[1]);
    body.mutable_size()->set_z(cell.platform_size[2]);
    set_colour(kPlatformColour, 0.7, *body.mutable_color());
  }

  fg::SceneEntity& cables = entity(out, t, kBaseFrame, "cables");
  for (std::size_t i = 0; i < state.cables.size(); ++i) {
    const CableValue& c = state.cables[i];
    if (!c.tangent_point || !c.anchor_point) continue;
    const std::uint32_t colour = tension_colour(tension_level(c.tension, c.tension_min, c.tension_max));
    fg::LinePrimitive& l = line(cables, fg::LinePrimitive::LINE_STRIP, 0.012, colour, 1.0);
    set_point(*c.tangent_point, *l.add_points());
    set_point(*c.anchor_point, *l.add_points());
    fg::KeyValuePair& tension = *cables.add_metadata();
    tension.set_key("tension_" + std::to_string(i + 1));
    tension.set_value(std::to_string(c.tension));
  }

  fg::SceneEntity& plates = entity(out, t, kBaseFrame, "plates");
  for (const PlateValue& p : state.plates) {
    fg::CubePrimitive& cube = *plates.add_cubes();
    set_pose(p.pose, *cube.mutable_pose());
    cube.mutable_size()->set_x(p.size[0]);
    cube.mutable_size()->set_y(p.size[1]);
    cube.mutable_size()->set_z(p.size[2]);
    set_colour(category_colour(p.category), p.attached ? 1.0 : 0.85, *cube.mutable_color());
  }

  fg::SceneEntity& com = entity(out, t, kPlatformFrame, "centre_of_mass");
  if (state.centre_of_mass && state.pose_estimate) {
    fg::SpherePrimitive& s = *com.add_spheres();
    set_pose({*state.centre_of_mass, {0, 0, 0, 1}}, *s.mutable_pose());
    s.mutable_size()->set_x(0.06);
    s.mutable_size()->set_y(0.06);
    s.mutable_size()->set_z(0.06);
    set_colour(kCentreOfMassColour, 1.0, *s.mutable_color());
  }
}

void pose_in_frame(std::uint64_t stamp_ns, const PoseValue& pose, fg::PoseInFrame& out) {
  out.Clear();
  set_time(stamp_ns, *out.mutable_timestamp());
  out.set_frame_id(std::string(kBaseFrame));
  set_pose(pose, *out.mutable_pose());
}

void log_line(std::uint64_t stamp_ns, std::string_view level, std::string_view name, std::string_view message,
              std::string_view file, std::uint32_t line_number, fg::Log& out, std::uint32_t dropped_before) {
  out.Clear();
  set_time(stamp_ns, *out.mutable_timestamp());
  fg::Log::Level l = fg::Log::UNKNOWN;
  if (level == "trace" || level == "debug") l = fg::Log::DEBUG;
  else if (level == "info") l = fg::Log::INFO;
  else if (level == "warning" || level == "warn") l = fg::Log::WARNING;
  else if (level == "error" || level == "err") l = fg::Log::ERROR;
  else if (level == "critical" || level == "fatal") l = fg::Log::FATAL;
  out.set_level(l);
  out.set_name(std::string(name));
  std::string text(message);
  if (dropped_before > 0) text += " [" + std::to_string(dropped_before) + " earlier lines not published]";
  out.set_message(std::move(text));
  out.set_file(std::string(file));
  out.set_line(line_number);
}

}  // namespace cdpr::foxglove_scene
