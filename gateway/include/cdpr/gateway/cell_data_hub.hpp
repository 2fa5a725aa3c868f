#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

#include "cdpr/gateway/cell_bridge.hpp"
#include "cdpr/gateway/latest_value_slot.hpp"

namespace cdpr::gateway {

// The gateway's CellDataSink: latest-value slots for the state channels and bounded queues for
// part events and log lines. The bridge writes from its threads; the gateway's fan-out reads from its own.
class CellDataHub final : public CellDataSink {
public:
  explicit CellDataHub(std::size_t max_queued_part_events = 256, std::size_t max_queued_log_lines = 256);

  void publish_snapshot(hmi::CellSnapshot snapshot) override;
  void publish_geometry(hmi::CellGeometry geometry) override;
  void publish_program(hmi::ProgramText program) override;
  void publish_part_event(hmi::PartEvent event) override;
  void publish_log(::foxglove::Log line) override;

  [[nodiscard]] LatestValueSlot<hmi::CellSnapshot>::Snapshot snapshot() const { return snapshot_.load(); }
  [[nodiscard]] LatestValueSlot<hmi::CellGeometry>::Snapshot geometry() const { return geometry_.load(); }
  [[nodiscard]] LatestValueSlot<hmi::ProgramText>::Snapshot program() const { return program_.load(); }

  // Removes and returns every queued part event, oldest first.
  [[nodiscard]] std::vector<hmi::PartEvent> take_part_events();
  // Part events dropped because the queue was full, since construction.
  [[nodiscard]] std::uint64_t dropped_part_events() const;
  // Removes and returns every queued log line, oldest first.
  [[nodiscard]] std::vector<::foxglove::Log> take_log_lines();
  // Log lines dropped because the queue was full, since construction.
  [[nodiscard]] std::uint64_t dropped_log_lines() const;

private:
  LatestValueSlot<hmi::CellSnapshot> snapshot_;
  LatestValueSlot<hmi::CellGeometry> geometry_;
  LatestValueSlot<hmi::ProgramText> program_;

  const std::size_t max_queued_part_events_;
  mutable std::mutex part_events_mutex_;
  std::deque<hmi::PartEvent> part_events_;
  std::uint64_t dropped_part_events_ = 0;

  const std::size_t max_queued_log_lines_;
  mutable std::mutex log_mutex_;
  std::deque<::foxglove::Log> log_lines_;
  std::uint64_t dropped_log_lines_ = 0;
};

} // namespace cdpr::gateway
