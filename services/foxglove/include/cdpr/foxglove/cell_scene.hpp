#pragma once
// The cell as Foxglove well-known messages, for Foxglove's (and Lichtblick's) 3D, Plot and Log
// panels. Input: plain cell data (base frame, z up, SI units); output: Protobuf messages of the
// schemas generated from @foxglove/schemas (idl/foxglove). Used by the gateway and the recorder.
//
// Frames (FrameTransforms, parent "base"):
//   base -> platform            the estimated platform pose
//   base -> platform_setpoint   the setpoint pose
//   base -> pulley_<i>          i = 1..8: at the pulley exit point, rotated about the pulley's
//                               swivel axis by the swivel angle
// Scene entities (SceneUpdate, ids stable so every update replaces the previous one):
//   frame            posts from the floor to the pulley exit points (lines)              static
//   pulleys          a sphere of the pulley radius at each exit point                     static
//   workspace        the workspace box (line list)                                        static
//   path             the planned path of the loaded program (line strip)                  static
//   stands           the stands the plates rest on (boxes)                                static
//   platform         the platform box, in frame "platform"                                dynamic
//   cables           8 lines from the tangent point A'_i to the anchor B_i, coloured by   dynamic
//                    tension against the limits with the HMI's colours
//   plates           plate boxes at their poses, coloured by part category               dynamic
//   centre_of_mass   a sphere at the estimated centre of mass, in frame "platform"        dynamic
// Static entities change only with the geometry or the program; a publisher sends them with the
// first update, when they change, and now and then for late subscribers.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace cdpr::foxglove_scene {

using Point = std::array<double, 3>;       // [m] x, y, z
using Quaternion = std::array<double, 4>;  // x, y, z, w (unit, Hamilton)

struct PoseValue {
  Point position{};                   // [m] platform frame origin in the base frame
  Quaternion orientation{0, 0, 0, 1};
};

// The HMI's tension classification (hmi/src/model/tension.ts): red at or past a limit, amber
// within 10 % of a limit value, green inside the band, grey without a valid tension or band.
enum class TensionLevel : std::uint8_t { ok, near, limit, unknown };
inline constexpr double kNearLimitFraction = 0.1;  // [1]
[[nodiscard]] TensionLevel tension_level(double tension, double tension_min, double tension_max) noexcept;
[[nodiscard]] std::uint32_t tension_colour(TensionLevel level) noexcept;  // 0xRRGGBB, as the HMI

struct PulleyValue {
  Point exit_point{};            // [m] pulley exit point, base frame (home swivel angle)
  Point swivel_axis{0, 0, 1};    // unit swivel axis, base frame
  double radius{0.0};            // [m]
};

struct BoxValue {
  Point centre{};  // [m] base frame, axis aligned
  Point size{};    // [m]
};

// What does not change from cycle to cycle.
struct CellStatic {
  std::vector<PulleyValue> pulleys;     // one per cable
  Point platform_size{};                // [m] platform bounding box, platform frame
  std::optional<std::array<Point, 2>> workspace;  // [m] axis-aligned box min, max; base frame
  std::vector<Point> planned_path;      // [m] platform centre along the loaded program, base frame
  std::vector<BoxValue> stands;         // the stands the plates rest on
};

struct CableValue {
  std::optional<Point> tangent_point;  // [m] A'_i, base frame (IGM II at the estimated pose)
  std::optional<Point> anchor_point;   // [m] B_i, base frame at the estimated pose
  double tension{0.0};                 // [N]
  double tension_min{0.0};             // [N]
  double tension_max{0.0};             // [N]
  double swivel_angle{0.0};            // [rad]
};

struct PlateValue {
  std::string name;      // plate name of the cell file
  std::string category;  // part category
  PoseValue pose;        // plate centre, base frame
  Point size{};          // [m]
  bool attached{false};
};

// One update of the changing state.
struct CellState {
  std::uint64_t stamp_ns{0};                   // [ns] time stamp of every message
  std::optional<PoseValue> pose_estimate;
  std::optional<PoseValue> pose_setpoint;
  std::vector<CableValue> cables;
  std::vector<PlateValue> plates;
  std::optional<Point> centre_of_mass;         // [m] platform frame
};

inline constexpr std::string_view kBaseFrame = "base";
inline constexpr std::string_view kPlatformFrame = "platform";
inline constexpr std::string_view kSetpointFrame = "platform_setpoint";
[[nodiscard]] std::string pulley_frame(std::size_t index);  // "pulley_1" for index 0

// base -> platform, base -> platform_setpoint (each when known) and base -> pulley_<i>.
void frame_transforms(const CellStatic& cell, const CellState& state, ::foxglove::FrameTransforms& out);

// The dynamic entities (platform, cables, plates, centre_of_mass); with include_static also the
// static ones (frame, pulleys, workspace, path, stands).
void scene_update(const CellStatic& cell, const CellState& state, bool include_static, ::foxglove::SceneUpdate& out);

// A pose in the base frame.
void pose_in_frame(std::uint64_t stamp_ns, const PoseValue& pose, ::foxglove::PoseInFrame& out);

// A log line: level ("trace", "debug", "info", "warning"/"warn", "error", "critical"/"fatal"),
// logger name (the service), file and line (empty / 0 when the line has no source location).
// With dropped_before > 0 the message ends with "[N earlier lines not published]".
void log_line(std::uint64_t stamp_ns, std::string_view level, std::string_view name, std::string_view message,
              std::string_view file, std::uint32_t line, ::foxglove::Log& out, std::uint32_t dropped_before = 0);

}  // namespace cdpr::foxglove_scene
