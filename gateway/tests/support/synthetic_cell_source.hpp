#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "cdpr/gateway/cell_bridge.hpp"

namespace cdpr::gateway::testing {

// Test fixture standing in for the DDS bridge: publishes example snapshots from its own thread at
// a fixed rate (plus geometry, program, part events with a log line of "trajectory" each; cable 8 passes its upper tension limit
// for 0.3 s of every 0.6 s of drive time) and records every command it is given.
// Not product code: the product bridge is the DDS one.
class SyntheticCellSource final : public CellBridge {
public:
  struct Options {
    double snapshot_rate = 200.0;                        // [Hz], faster than the gateway fan-out
    std::size_t plate_count = 3;                         // more plates make larger snapshots
    std::chrono::milliseconds part_event_period{250};    // one PartEvent per period
    CommandStatus answer = CommandStatus::accepted;      // what submit() answers
  };

  SyntheticCellSource();
  explicit SyntheticCellSource(Options options);
  ~SyntheticCellSource() override;
  SyntheticCellSource(const SyntheticCellSource&) = delete;
  SyntheticCellSource& operator=(const SyntheticCellSource&) = delete;

  void start(CellDataSink& sink) override;
  void stop() override;
  [[nodiscard]] CommandResult submit(const OperatorCommand& command) override;

  [[nodiscard]] std::vector<OperatorCommand> commands() const;
  // Waits until at least `count` commands were submitted; false on timeout.
  [[nodiscard]] bool wait_for_commands(std::size_t count, std::chrono::milliseconds timeout) const;
  [[nodiscard]] std::uint64_t snapshots_published() const { return snapshots_published_.load(); }

private:
  void run(CellDataSink& sink);

  const Options options_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> snapshots_published_{0};
  mutable std::mutex mutex_;
  mutable std::condition_variable commands_changed_;
  std::vector<OperatorCommand> commands_;
};

} // namespace cdpr::gateway::testing
