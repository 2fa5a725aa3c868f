// ServiceHost under systemd: READY / STATUS / STOPPING and the watchdog fed by the service's cycle,
// received on a notify socket of the test (what systemd listens on for a Type=notify unit).

#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cdpr/runtime/service/service_host.hpp"
#include "dds_test_environment.hpp"

namespace cdpr::runtime::test {
namespace {

using namespace std::chrono_literals;

// A datagram socket standing in for systemd's notify socket; sets NOTIFY_SOCKET (and
// WATCHDOG_USEC when given) for the host created afterwards.
class NotifySocket {
 public:
  explicit NotifySocket(std::uint64_t watchdog_usec) {
    path_ = std::filesystem::temp_directory_path() / ("cdpr-notify-" + std::to_string(::getpid()) + ".sock");
    std::filesystem::remove(path_);
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::snprintf(address.sun_path, sizeof(address.sun_path), "%s", path_.c_str());
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    ::unsetenv("WATCHDOG_PID");
    if (watchdog_usec > 0) {
      ::setenv("WATCHDOG_USEC", std::to_string(watchdog_usec).c_str(), 1);
    } else {
      ::unsetenv("WATCHDOG_USEC");
    }
  }
  ~NotifySocket() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    if (fd_ >= 0) ::close(fd_);
    std::filesystem::remove(path_);
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  [[nodiscard]] bool bound() const { return bound_; }

  // Every message received within `window`.
  std::vector<std::string> receive_for(std::chrono::milliseconds window) {
    std::vector<std::string> messages;
    const auto deadline = std::chrono::steady_clock::now() + window;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd entry{fd_, POLLIN, 0};
      if (::poll(&entry, 1, static_cast<int>(left.count())) <= 0) break;
      char buffer[4096];
      const ssize_t length = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (length > 0) messages.emplace_back(buffer, static_cast<std::size_t>(length));
    }
    return messages;
  }

  // Waits (bounded) for a message containing `text`; returns it, empty if none came.
  std::string wait_for(const std::string& text, std::chrono::milliseconds timeout = 5000ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      for (const std::string& message : receive_for(50ms)) {
        if (message.find(text) != std::string::npos) return message;
      }
    }
    return {};
  }

 private:
  std::filesystem::path path_;
  int fd_{-1};
  bool bound_{false};
};

std::size_t count_containing(const std::vector<std::string>& messages, const std::string& text) {
  std::size_t n = 0;
  for (const std::string& message : messages) n += message.find(text) != std::string::npos ? 1 : 0;
  return n;
}

ServiceHostSettings notify_settings(const std::string& name) {
  ServiceHostSettings settings;
  settings.name = name;
  settings.options.partition = unique_partition();
  settings.status_period = 100ms;
  settings.handle_signals = false;
  settings.domain = test_domain();
  return settings;
}

TEST(ServiceHostNotify, ReadyStatusAndStoppingAreSentToTheNotifySocket) {
  NotifySocket socket(0);
  ASSERT_TRUE(socket.bound());
  ServiceHost host(notify_settings("control"));
  EXPECT_EQ(host.watchdog_usec(), 0U);
  host.set_state(LifecycleState::ready);
  const std::string ready = socket.wait_for("READY=1");
  ASSERT_FALSE(ready.empty());
  EXPECT_NE(ready.find("STATUS=READY"), std::string::npos) << ready;
  host.set_state(LifecycleState::active);
  const std::string active = socket.wait_for("STATUS=ACTIVE");
  ASSERT_FALSE(active.empty());
  EXPECT_EQ(active.find("READY=1"), std::string::npos) << "READY=1 is sent once: " << active;
  EXPECT_EQ(host.finish(), 0);
  EXPECT_FALSE(socket.wait_for("STOPPING=1").empty());
  // No watchdog configured: no ping at all.
  EXPECT_EQ(count_containing(socket.receive_for(300ms), "WATCHDOG=1"), 0U);
}

TEST(ServiceHostNotify, WatchdogIsFedByTheCycleOnceActive) {
  NotifySocket socket(400'000);  // [us] WatchdogSec=0.4s: a ping due every 100 ms
  ASSERT_TRUE(socket.bound());
  ServiceHost host(notify_settings("estimation"));
  EXPECT_EQ(host.watchdog_usec(), 400'000U);
  // READY, waiting for inputs: the host's liveness feeds the watchdog.
  host.set_state(LifecycleState::ready);
  ASSERT_FALSE(socket.wait_for("WATCHDOG=1").empty());

  // ACTIVE without a cycle: no ping (after a ping possibly already on its way).
  host.set_state(LifecycleState::active);
  (void)socket.receive_for(150ms);
  EXPECT_EQ(count_containing(socket.receive_for(600ms), "WATCHDOG=1"), 0U)
      << "an ACTIVE service whose cycle does not run must starve the watchdog";

  // The cycle runs again: pings come back.
  std::size_t pings = 0;
  for (int i = 0; i < 40 && pings < 2; ++i) {
    host.set_last_cycle(static_cast<std::uint64_t>(i));
    pings += count_containing(socket.receive_for(50ms), "WATCHDOG=1");
  }
  EXPECT_GE(pings, 2U) << "a cycling service must feed the watchdog";
  EXPECT_EQ(host.finish(), 0);
}

TEST(ServiceHostNotify, NothingIsSentWithoutNotifySocket) {
  ::unsetenv("NOTIFY_SOCKET");
  ::setenv("WATCHDOG_USEC", "100000", 1);
  ServiceHost host(notify_settings("trajectory"));
  EXPECT_EQ(host.watchdog_usec(), 0U) << "WATCHDOG_USEC alone (no NOTIFY_SOCKET) enables nothing";
  host.set_state(LifecycleState::ready);
  EXPECT_EQ(host.finish(), 0);
  ::unsetenv("WATCHDOG_USEC");
}

}  // namespace
}  // namespace cdpr::runtime::test
