#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace cdpr::gateway {

// The single teleoperation lease of a cell.
//
// Rules:
// - A free lease is taken by the first client whose teleop input has the dead-man held.
// - While held, teleop input from any other client is refused.
// - The holder releases it by an input with the dead-man released, by disconnecting, or by
//   sending no input for longer than `timeout` (stale input).
// Not thread-safe; the CommandRouter serializes access.
class TeleopLease {
public:
  using Clock = std::chrono::steady_clock;

  struct Holder {
    std::uint64_t session_id = 0;
    std::string name;
    Clock::time_point last_input;
  };

  enum class Decision : std::uint8_t {
    acquired, // the lease was free and the input took it: forward
    renewed,  // the sender already held it: forward
    released, // the holder released the dead-man: forward (a stop) and the lease is free
    refused,  // someone else holds it: refuse, forward nothing
    ignored,  // dead-man released while not holding the lease: nothing to forward
  };

  explicit TeleopLease(std::chrono::milliseconds timeout);

  [[nodiscard]] Decision on_input(std::uint64_t session_id, const std::string& name, bool dead_man,
                                  Clock::time_point now);
  // Releases the lease if `session_id` holds it; true if it did.
  bool release(std::uint64_t session_id);
  // Releases the lease if its last input is older than the timeout; returns the former holder.
  std::optional<Holder> expire_stale(Clock::time_point now);

  [[nodiscard]] const std::optional<Holder>& holder() const { return holder_; }
  [[nodiscard]] std::chrono::milliseconds timeout() const { return timeout_; }

private:
  std::chrono::milliseconds timeout_;
  std::optional<Holder> holder_;
};

} // namespace cdpr::gateway
