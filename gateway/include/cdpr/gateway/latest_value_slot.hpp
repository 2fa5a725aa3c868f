#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>

namespace cdpr::gateway {

// A single-value mailbox between a producer thread and consumer threads.
//
// store() allocates the new value outside the lock and only swaps a pointer under it; the previous
// value is released after the lock is dropped. load() copies a shared pointer under the lock. So
// neither side ever waits for more than a pointer swap, whatever the other side is doing.
template <typename T>
class LatestValueSlot {
public:
  struct Snapshot {
    std::shared_ptr<const T> value; // null until the first store()
    std::uint64_t version = 0;      // increments with every store(); 0 until the first one
  };

  void store(T value) {
    auto fresh = std::make_shared<const T>(std::move(value));
    {
      const std::lock_guard lock(mutex_);
      fresh.swap(value_);
      ++version_;
    }
    // `fresh` now holds the previous value and is released here, outside the lock.
  }

  [[nodiscard]] Snapshot load() const {
    const std::lock_guard lock(mutex_);
    return Snapshot{value_, version_};
  }

private:
  mutable std::mutex mutex_;
  std::shared_ptr<const T> value_;
  std::uint64_t version_ = 0;
};

} // namespace cdpr::gateway
