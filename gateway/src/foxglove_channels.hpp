#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cdpr/foxglove/cell_scene.hpp"
#include "cdpr/gateway/channel_catalog.hpp"
#include "cdpr/proto/hmi.pb.h"

namespace cdpr::gateway {

// The Foxglove channels of one fan-out tick, derived from the HMI's messages: /tf, /cell/scene,
// /cell/pose_estimate, /cell/pose_setpoint, /cell/safety and /cell/motion (channel_catalog.hpp).
// The scene's static entities (frame, pulleys, workspace, path, the geometry's stands) go out with the first update,
// when the geometry or the program changes, and every `static_period` updates for late
// subscribers. Not thread-safe (the fan-out's strand owns it).
class FoxgloveChannels {
public:
  struct Payload {
    ServerChannel channel;
    std::shared_ptr<const std::string> bytes;
  };

  explicit FoxgloveChannels(std::uint32_t static_period) : static_period_(static_period) {}

  // The payloads of one snapshot (geometry and program may be null before they are known).
  [[nodiscard]] std::vector<Payload> update(const hmi::CellSnapshot& snapshot, const hmi::CellGeometry* geometry,
                                            std::uint64_t geometry_version, const hmi::ProgramText* program,
                                            std::uint64_t program_version);

  // The HMI messages as the scene's input.
  static void to_static(const hmi::CellGeometry* geometry, const hmi::ProgramText* program,
                        foxglove_scene::CellStatic& out);
  static void to_state(const hmi::CellSnapshot& snapshot, foxglove_scene::CellState& out);

private:
  std::uint32_t static_period_;
  std::uint32_t since_static_ = 0;
  bool sent_static_ = false;
  std::uint64_t static_geometry_version_ = 0;
  std::uint64_t static_program_version_ = 0;
  foxglove_scene::CellStatic cell_;
  foxglove_scene::CellState state_;
};

} // namespace cdpr::gateway
