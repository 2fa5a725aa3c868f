#pragma once
// SignalHandler: turns SIGINT / SIGTERM into an orderly stop.
//
// The signal handler itself only does async-signal-safe work: it sets a lock-free atomic flag and
// writes the signal number to a self-pipe. A watcher thread reads the pipe and calls `on_stop`
// (in a normal thread context, so it may log, trigger a DDS guard condition, publish STOPPING).
// A SECOND signal while stopping restores the default action and re-raises it: the process ends
// at once (Ctrl-C twice to force; the drives' watchdogs then stop the machine).
//
// Signal dispositions are per process: one SignalHandler may exist at a time (a second throws
// std::logic_error). The previous dispositions are restored on destruction.

#include <chrono>
#include <functional>
#include <thread>

namespace cdpr::runtime {

class SignalHandler {
 public:
  using Callback = std::function<void(int signal_number)>;

  explicit SignalHandler(Callback on_stop = {});
  ~SignalHandler();
  SignalHandler(const SignalHandler&) = delete;
  SignalHandler& operator=(const SignalHandler&) = delete;

  [[nodiscard]] bool stop_requested() const noexcept;
  // The first signal received, 0 if none.
  [[nodiscard]] int signal_number() const noexcept;

 private:
  void watch();
  Callback on_stop_;
  std::thread watcher_;
};

}  // namespace cdpr::runtime
