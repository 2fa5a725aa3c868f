#include "cdpr/runtime/service/signal_handler.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <stdexcept>
#include <system_error>

namespace cdpr::runtime {
namespace {

// Process-wide state touched by the signal handler: lock-free atomics only.
std::atomic<bool> g_installed{false};
std::atomic<bool> g_stop_requested{false};
std::atomic<int> g_first_signal{0};
std::atomic<int> g_signal_count{0};
std::atomic<int> g_pipe_write{-1};
int g_pipe_read = -1;
struct sigaction g_previous_int{};
struct sigaction g_previous_term{};

static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

constexpr unsigned char kQuitByte = 0;  // sent by the destructor to end the watcher

extern "C" void handle_stop_signal(int signal_number) {
  const int saved_errno = errno;
  if (g_signal_count.fetch_add(1) > 0) {
    // Second signal: default action (terminate) now.
    ::signal(signal_number, SIG_DFL);
    ::raise(signal_number);
  }
  int expected = 0;
  (void)g_first_signal.compare_exchange_strong(expected, signal_number);
  g_stop_requested.store(true);
  const unsigned char byte = static_cast<unsigned char>(signal_number);
  const int fd = g_pipe_write.load();
  if (fd >= 0) {
    const ssize_t written = ::write(fd, &byte, 1);  // non-blocking; a full pipe already wakes the watcher
    (void)written;
  }
  errno = saved_errno;
}

}  // namespace

SignalHandler::SignalHandler(Callback on_stop) : on_stop_(std::move(on_stop)) {
  if (g_installed.exchange(true)) throw std::logic_error("SignalHandler: only one instance per process");
  int fds[2] = {-1, -1};
  if (::pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0) {
    g_installed.store(false);
    throw std::system_error(errno, std::generic_category(), "SignalHandler: pipe2");
  }
  g_pipe_read = fds[0];
  g_pipe_write.store(fds[1]);
  g_stop_requested.store(false);
  g_first_signal.store(0);
  g_signal_count.store(0);

  struct sigaction action{};
  action.sa_handler = handle_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &action, &g_previous_int);
  ::sigaction(SIGTERM, &action, &g_previous_term);
  watcher_ = std::thread([this] { watch(); });
}

SignalHandler::~SignalHandler() {
  ::sigaction(SIGINT, &g_previous_int, nullptr);
  ::sigaction(SIGTERM, &g_previous_term, nullptr);
  const int fd = g_pipe_write.exchange(-1);
  const unsigned char quit = kQuitByte;
  // Blocking write of the quit byte: make the descriptor blocking first.
  ::fcntl(fd, F_SETFL, 0);
  while (::write(fd, &quit, 1) < 0 && errno == EINTR) {
  }
  if (watcher_.joinable()) watcher_.join();
  ::close(fd);
  ::close(g_pipe_read);
  g_pipe_read = -1;
  g_installed.store(false);
}

bool SignalHandler::stop_requested() const noexcept { return g_stop_requested.load(); }
int SignalHandler::signal_number() const noexcept { return g_first_signal.load(); }

void SignalHandler::watch() {
  bool notified = false;
  for (;;) {
    pollfd descriptor{g_pipe_read, POLLIN, 0};
    if (::poll(&descriptor, 1, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    unsigned char byte = 0;
    const ssize_t got = ::read(g_pipe_read, &byte, 1);
    if (got <= 0) continue;
    if (byte == kQuitByte) return;
    if (!notified && on_stop_) {
      notified = true;
      on_stop_(static_cast<int>(byte));
    }
  }
}

}  // namespace cdpr::runtime
