#include "synthetic_cell_source.hpp"

#include "example_cell_messages.hpp"

#include "cdpr/foxglove/cell_scene.hpp"

namespace cdpr::gateway::testing {

SyntheticCellSource::SyntheticCellSource() : SyntheticCellSource(Options{}) {}

SyntheticCellSource::SyntheticCellSource(Options options) : options_(options) {}

SyntheticCellSource::~SyntheticCellSource() { stop(); }

void SyntheticCellSource::start(CellDataSink& sink) {
  if (running_.exchange(true)) {
    return;
  }
  sink.publish_geometry(example_geometry());
  sink.publish_program(example_program());
  thread_ = std::thread([this, &sink] { run(sink); });
}

void SyntheticCellSource::stop() {
  running_.store(false);
  if (thread_.joinable()) {
    thread_.join();
  }
}

void SyntheticCellSource::run(CellDataSink& sink) {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.snapshot_rate));
  auto next = Clock::now();
  auto next_part_event = next + options_.part_event_period;
  std::uint64_t cycle = 0;
  std::uint32_t plate_id = 100;
  while (running_.load()) {
    // 500 Hz drive cycles elapse between two snapshots at snapshot_rate.
    cycle += static_cast<std::uint64_t>(500.0 / options_.snapshot_rate) + 1;
    hmi::CellSnapshot snapshot = example_snapshot(cycle, options_.plate_count);
    // Cable 8 passes its upper limit (3000 N) for 0.3 s of every 0.6 s of drive time, so clients
    // see the tension colours change.
    if ((cycle / 150) % 2 == 1) {
      snapshot.mutable_cables(7)->set_tension(snapshot.cables(7).tension_max() + 100.0);
    }
    sink.publish_snapshot(std::move(snapshot));
    snapshots_published_.fetch_add(1);
    const auto now = Clock::now();
    if (now >= next_part_event) {
      sink.publish_part_event(example_part_event(plate_id++));
      next_part_event = now + options_.part_event_period;
      // A log line of a service with the part event (foxglove.Log on /log).
      ::foxglove::Log line;
      const auto wall = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch()).count();
      foxglove_scene::log_line(static_cast<std::uint64_t>(wall), "info", "trajectory",
                               "plate " + std::to_string(plate_id - 1) + " picked", "trajectory_service.cpp", 123,
                               line);
      sink.publish_log(std::move(line));
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
}

CommandResult SyntheticCellSource::submit(const OperatorCommand& command) {
  if (options_.answer != CommandStatus::accepted) {
    return {options_.answer, "synthetic source configured to refuse"};
  }
  {
    const std::lock_guard lock(mutex_);
    commands_.push_back(command);
  }
  commands_changed_.notify_all();
  return {};
}

std::vector<OperatorCommand> SyntheticCellSource::commands() const {
  const std::lock_guard lock(mutex_);
  return commands_;
}

bool SyntheticCellSource::wait_for_commands(std::size_t count, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return commands_changed_.wait_for(lock, timeout, [&] { return commands_.size() >= count; });
}

} // namespace cdpr::gateway::testing
