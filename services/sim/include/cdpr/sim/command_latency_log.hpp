#pragma once
// CommandLatencyLog: the drives' view of the control loop, for the latency benchmark
// (`cdpr-sim --command-latency-out FILE`, tests/latency/drive_latency). For each drive cycle k:
// the time from writing DriveState k to the arrival of the first DriveCommand answering k, on this
// process's monotonic clock. `sent` is called by the drive loop just before the DriveState write,
// `arrived` by the DriveCommand reader's listener (on the DDS receive thread that delivered the
// command). Storage is reserved at construction: neither call allocates; samples beyond the
// capacity are counted, not kept. Thread-safe (one mutex, uncontended but for the final write).

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <vector>

namespace cdpr::sim {

class CommandLatencyLog {
 public:
  static constexpr std::size_t kWindow = 1024;  // [cycles] a command answering an older cycle is ignored

  struct Sample {
    std::uint64_t cycle;
    std::int64_t latency_ns;  // [ns] DriveState written -> DriveCommand arrived
  };

  explicit CommandLatencyLog(std::size_t capacity);

  void sent(std::uint64_t cycle, std::int64_t now_ns) noexcept;
  void arrived(std::uint64_t cycle, std::int64_t now_ns) noexcept;

  [[nodiscard]] std::vector<Sample> samples() const;
  [[nodiscard]] std::uint64_t dropped() const;
  // One line per sample, "cycle latency_ns", after a header line "# cycle latency_ns (dropped N)".
  // Throws std::runtime_error when the file cannot be written.
  void write(const std::filesystem::path& file) const;

 private:
  struct Slot {
    std::uint64_t cycle = ~std::uint64_t{0};
    std::int64_t sent_ns = 0;
    bool answered = true;
  };
  mutable std::mutex mutex_;
  std::vector<Slot> window_;
  std::vector<Sample> samples_;
  std::uint64_t dropped_ = 0;
};

}  // namespace cdpr::sim
