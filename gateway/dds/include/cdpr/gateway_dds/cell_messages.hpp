#pragma once
// HMI messages built from the cell file and from programs (no DDS):
//  - make_cell_geometry: /cell/geometry of a cell (pulleys, anchors, limits, frame, workspace,
//    home, camera, magnets);
//  - plan_program_path: the planned path of a program for /cell/program (the core's program
//    loader with the workspace-box checker only: the trajectory service does the full check).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cdpr/model/cell_model.hpp"
#include "cdpr/proto/hmi.pb.h"

namespace cdpr::gateway_dds {

[[nodiscard]] hmi::CellGeometry make_cell_geometry(const CellModel& cell, std::uint64_t stamp_ns = 0);

struct PathOptions {
  std::size_t max_points = 2000;  // decimation bound of the planned path
  double min_spacing = 0.002;     // [m] consecutive points closer than this are merged
};

struct PlannedPath {
  bool ok = false;
  std::string error;     // first planning error ("name:line:col: message") when !ok
  double duration = 0.0; // [s]
  google::protobuf::RepeatedPtrField<hmi::PathPoint> points;
};

// Plans `text` (or the built-in program `name` when `builtin`) from `start`. Never throws for a
// bad program (ok = false, error says why).
[[nodiscard]] PlannedPath plan_program_path(const CellModel& cell, std::string_view name, std::string_view text,
                                            bool builtin, const Pose& start, const PathOptions& options = {});

}  // namespace cdpr::gateway_dds
