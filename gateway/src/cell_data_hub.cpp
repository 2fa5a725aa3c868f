#include "cdpr/gateway/cell_data_hub.hpp"

#include <utility>

namespace cdpr::gateway {

CellDataHub::CellDataHub(std::size_t max_queued_part_events, std::size_t max_queued_log_lines)
    : max_queued_part_events_(max_queued_part_events), max_queued_log_lines_(max_queued_log_lines) {}

void CellDataHub::publish_snapshot(hmi::CellSnapshot snapshot) { snapshot_.store(std::move(snapshot)); }

void CellDataHub::publish_geometry(hmi::CellGeometry geometry) { geometry_.store(std::move(geometry)); }

void CellDataHub::publish_program(hmi::ProgramText program) { program_.store(std::move(program)); }

void CellDataHub::publish_part_event(hmi::PartEvent event) {
  const std::lock_guard lock(part_events_mutex_);
  if (part_events_.size() >= max_queued_part_events_) {
    part_events_.pop_front();
    ++dropped_part_events_;
  }
  part_events_.push_back(std::move(event));
}

std::vector<hmi::PartEvent> CellDataHub::take_part_events() {
  std::deque<hmi::PartEvent> taken;
  {
    const std::lock_guard lock(part_events_mutex_);
    taken.swap(part_events_);
  }
  return {std::make_move_iterator(taken.begin()), std::make_move_iterator(taken.end())};
}

std::uint64_t CellDataHub::dropped_part_events() const {
  const std::lock_guard lock(part_events_mutex_);
  return dropped_part_events_;
}

void CellDataHub::publish_log(::foxglove::Log line) {
  const std::lock_guard lock(log_mutex_);
  if (log_lines_.size() >= max_queued_log_lines_) {
    log_lines_.pop_front();
    ++dropped_log_lines_;
  }
  log_lines_.push_back(std::move(line));
}

std::vector<::foxglove::Log> CellDataHub::take_log_lines() {
  std::deque<::foxglove::Log> taken;
  {
    const std::lock_guard lock(log_mutex_);
    taken.swap(log_lines_);
  }
  return {std::make_move_iterator(taken.begin()), std::make_move_iterator(taken.end())};
}

std::uint64_t CellDataHub::dropped_log_lines() const {
  const std::lock_guard lock(log_mutex_);
  return dropped_log_lines_;
}

} // namespace cdpr::gateway
