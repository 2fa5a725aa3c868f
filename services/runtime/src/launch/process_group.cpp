#include "cdpr/runtime/launch/process_group.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"

extern char** environ;

namespace cdpr::runtime::launch {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPollInterval{2};
constexpr std::chrono::seconds kKillReapTimeout{5};

// ---- Process-wide safety nets: registry of live child process groups --------------------------
// Fixed array of lock-free atomics so that the signal handler and the atexit handler may read it.
constexpr std::size_t kRegistrySize = 512;
std::array<std::atomic<pid_t>, kRegistrySize> g_groups{};
static_assert(std::atomic<pid_t>::is_always_lock_free);

constexpr std::array<int, 5> kFatalSignals{SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL};
constexpr std::array<int, 4> kStopSignals{SIGINT, SIGTERM, SIGHUP, SIGQUIT};
constexpr int kMaxSignal = 65;
struct sigaction g_previous[kMaxSignal];  // NOLINT: previous dispositions, indexed by signal
std::atomic<bool> g_handling[kMaxSignal];

void kill_registered_groups() noexcept {
  for (auto& slot : g_groups) {
    const pid_t group = slot.load();
    if (group > 0) (void)::kill(-group, SIGKILL);
  }
}

void register_group(pid_t group) noexcept {
  for (auto& slot : g_groups) {
    pid_t expected = 0;
    if (slot.compare_exchange_strong(expected, group)) return;
  }
  // Registry full: the destructor and PR_SET_PDEATHSIG still apply.
}

void unregister_group(pid_t group) noexcept {
  for (auto& slot : g_groups) {
    pid_t expected = group;
    if (slot.compare_exchange_strong(expected, 0)) return;
  }
}

extern "C" void on_exit_kill_children() { kill_registered_groups(); }

extern "C" void on_signal_kill_children(int signal_number, siginfo_t* info, void* context) {
  const int saved_errno = errno;
  kill_registered_groups();
  if (signal_number > 0 && signal_number < kMaxSignal) {
    const struct sigaction& previous = g_previous[signal_number];
    if ((previous.sa_flags & SA_SIGINFO) != 0 && previous.sa_sigaction != nullptr) {
      previous.sa_sigaction(signal_number, info, context);
    } else if (previous.sa_handler != SIG_DFL && previous.sa_handler != SIG_IGN &&
               previous.sa_handler != nullptr) {
      previous.sa_handler(signal_number);
    } else if (previous.sa_handler == SIG_DFL) {
      // Default action: restore it and re-raise (the signal is blocked until we return).
      (void)::sigaction(signal_number, &previous, nullptr);
      (void)::raise(signal_number);
    }
  }
  errno = saved_errno;
}

void install_handler(int signal_number, bool only_if_default) {
  struct sigaction previous {};
  if (::sigaction(signal_number, nullptr, &previous) != 0) return;
  const bool is_default = (previous.sa_flags & SA_SIGINFO) == 0 && previous.sa_handler == SIG_DFL;
  if (only_if_default && !is_default) return;  // the application handles it (e.g. ServiceHost)
  if ((previous.sa_flags & SA_SIGINFO) == 0 && previous.sa_handler == SIG_IGN) return;
  g_previous[signal_number] = previous;
  struct sigaction action {};
  action.sa_sigaction = on_signal_kill_children;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_SIGINFO | SA_RESTART;
  (void)::sigaction(signal_number, &action, nullptr);
  g_handling[signal_number].store(true);
}

void install_safety_nets() {
  static std::once_flag once;
  std::call_once(once, [] {
    (void)std::atexit(on_exit_kill_children);
    for (const int s : kFatalSignals) install_handler(s, false);
    for (const int s : kStopSignals) install_handler(s, true);
  });
}

// ---- Helpers --------------------------------------------------------------------------------------

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int number = WTERMSIG(status);
    const char* text = ::strsignal(number);
    return "killed by signal " + std::to_string(number) + (text != nullptr ? std::string(" (") + text + ")" : "");
  }
  return "status " + std::to_string(status);
}

LifecycleState to_state(cdpr_LifecycleState state) noexcept {
  switch (state) {
    case cdpr_LIFECYCLE_CONFIGURING: return LifecycleState::configuring;
    case cdpr_LIFECYCLE_READY: return LifecycleState::ready;
    case cdpr_LIFECYCLE_ACTIVE: return LifecycleState::active;
    case cdpr_LIFECYCLE_STOPPING: return LifecycleState::stopping;
    case cdpr_LIFECYCLE_FINISHED: return LifecycleState::finished;
    case cdpr_LIFECYCLE_FAULT: return LifecycleState::fault;
  }
  return LifecycleState::fault;
}

std::string variable_name(const std::string& assignment) {
  const auto equal = assignment.find('=');
  return equal == std::string::npos ? assignment : assignment.substr(0, equal);
}

// The child's environment: the parent's, minus `unset`, with `set` applied over it.
std::vector<std::string> child_environment(const ProcessSpec& spec) {
  std::set<std::string> removed(spec.unset_environment.begin(), spec.unset_environment.end());
  for (const auto& assignment : spec.environment) removed.insert(variable_name(assignment));
  std::vector<std::string> result;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    const std::string assignment(*entry);
    if (removed.count(variable_name(assignment)) == 0) result.push_back(assignment);
  }
  for (const auto& assignment : spec.environment) {
    if (assignment.find('=') == std::string::npos) {
      throw std::invalid_argument("process " + spec.name + ": environment entry \"" + assignment +
                                  "\": expected NAME=VALUE");
    }
    result.push_back(assignment);
  }
  return result;
}

int open_log(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "open log file " + path.string());
  return fd;
}

void write_all(int fd, const std::string& text) noexcept {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

bool process_alive(pid_t pid) noexcept {
  if (pid <= 0) return false;
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  // A zombie still answers kill(0): look at its state in /proc.
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  std::ifstream stat(path);
  if (!stat) return false;
  std::string content((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto paren = content.rfind(')');
  if (paren == std::string::npos || paren + 2 >= content.size()) return true;
  const char state = content[paren + 2];
  return state != 'Z' && state != 'X';
}

// ---- Children and the ServiceStatus watcher ------------------------------------------------------

struct ProcessGroup::Child {
  ProcessSpec spec;
  pid_t pid = -1;
  bool running = false;
  std::optional<int> wait_status;
  int starts = 0;
  std::filesystem::path stdout_log;
  std::filesystem::path stderr_log;
};

class ProcessGroup::StatusWatcher {
 public:
  StatusWatcher(const dds::DomainConfig& domain, const std::string& partition)
      : participant_(domain, "process-group"),
        subscriber_(participant_, partition),
        reader_(subscriber_, dds::qos_for(dds::TopicKind::service_status, 500.0)) {}

  template <class Sink>
  void drain(Sink&& sink) {
    for (;;) {
      const dds::TakeResult result = reader_.take_all(samples_);
      for (std::size_t i = 0; i < result.count; ++i) sink(*samples_[i]);
      if (result.count < samples_.size()) return;
    }
  }

 private:
  dds::Participant participant_;
  dds::Subscriber subscriber_;
  dds::Reader<cdpr_ServiceStatus> reader_;
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 16> samples_;
};

ProcessGroup::ProcessGroup(ProcessGroupOptions options) : options_(std::move(options)) {
  if (options_.log_directory.empty()) options_.log_directory = std::filesystem::current_path();
  std::filesystem::create_directories(options_.log_directory);
  if (options_.domain) watcher_ = std::make_unique<StatusWatcher>(*options_.domain, options_.partition);
  install_safety_nets();
}

ProcessGroup::~ProcessGroup() {
  try {
    (void)stop_all(options_.grace);
  } catch (...) {
    // Last resort below.
  }
  for (auto& [name, child] : children_) {
    if (child->pid > 0) {
      (void)::kill(-child->pid, SIGKILL);
      if (child->running) {
        int status = 0;
        (void)::waitpid(child->pid, &status, 0);
      }
      unregister_group(child->pid);
    }
  }
}

ProcessGroup::Child& ProcessGroup::child(const std::string& name) {
  const auto found = children_.find(name);
  if (found == children_.end()) throw std::invalid_argument("process group: no process named \"" + name + "\"");
  return *found->second;
}

const ProcessGroup::Child& ProcessGroup::child(const std::string& name) const {
  const auto found = children_.find(name);
  if (found == children_.end()) throw std::invalid_argument("process group: no process named \"" + name + "\"");
  return *found->second;
}

pid_t ProcessGroup::start(ProcessSpec spec) {
  if (spec.name.empty()) throw std::invalid_argument("process group: a process needs a name");
  if (const auto found = children_.find(spec.name); found != children_.end()) {
    reap(*found->second, false);
    if (found->second->running) {
      throw std::invalid_argument("process group: \"" + spec.name + "\" is already running (pid " +
                                  std::to_string(found->second->pid) + ")");
    }
  }
  std::error_code error;
  if (!std::filesystem::is_regular_file(spec.executable, error) || ::access(spec.executable.c_str(), X_OK) != 0) {
    throw std::invalid_argument("process " + spec.name + ": executable " + spec.executable.string() +
                                " does not exist or is not executable");
  }

  auto& slot = children_[spec.name];
  const int previous_starts = slot ? slot->starts : 0;
  auto child = std::make_unique<Child>();
  child->spec = std::move(spec);
  child->starts = previous_starts + 1;
  child->stdout_log = options_.log_directory / (child->spec.name + ".stdout.log");
  child->stderr_log = options_.log_directory / (child->spec.name + ".stderr.log");

  // Everything the child needs is prepared before fork(): after it only async-signal-safe calls.
  std::vector<std::string> arguments;
  arguments.push_back(child->spec.executable.string());
  arguments.insert(arguments.end(), child->spec.arguments.begin(), child->spec.arguments.end());
  std::vector<char*> argv;
  for (auto& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  std::vector<std::string> environment = child_environment(child->spec);
  std::vector<char*> envp;
  for (auto& entry : environment) envp.push_back(entry.data());
  envp.push_back(nullptr);

  const int out_fd = open_log(child->stdout_log);
  const int err_fd = open_log(child->stderr_log);
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int exec_pipe[2] = {-1, -1};
  if (null_fd < 0 || ::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    const int saved = errno;
    ::close(out_fd);
    ::close(err_fd);
    if (null_fd >= 0) ::close(null_fd);
    throw std::system_error(saved, std::generic_category(), "process " + child->spec.name + ": pipe");
  }
  const pid_t parent = ::getpid();
  const int death_signal = child->spec.parent_death_signal;

  const pid_t pid = ::fork();
  if (pid == 0) {
    // Child.
    (void)::setpgid(0, 0);
    if (death_signal != 0) {
      (void)::prctl(PR_SET_PDEATHSIG, death_signal);
      if (::getppid() != parent) ::_exit(127);  // the supervisor died before prctl
    }
    // Reset the dispositions and the mask inherited from the supervisor.
    sigset_t none;
    sigemptyset(&none);
    (void)::sigprocmask(SIG_SETMASK, &none, nullptr);
    for (int s = 1; s < kMaxSignal; ++s) {
      if (g_handling[s].load()) (void)::signal(s, SIG_DFL);
    }
    (void)::dup2(null_fd, STDIN_FILENO);
    (void)::dup2(out_fd, STDOUT_FILENO);
    (void)::dup2(err_fd, STDERR_FILENO);
    ::execve(argv[0], argv.data(), envp.data());
    const int code = errno;
    ssize_t ignored = ::write(exec_pipe[1], &code, sizeof code);
    (void)ignored;
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(exec_pipe[1]);
  ::close(null_fd);
  if (pid < 0) {
    ::close(exec_pipe[0]);
    ::close(out_fd);
    ::close(err_fd);
    throw std::system_error(fork_errno, std::generic_category(), "process " + child->spec.name + ": fork");
  }
  (void)::setpgid(pid, pid);  // also here: no window in which a signal to the group misses it
  register_group(pid);

  const std::string banner = "=== start #" + std::to_string(child->starts) + " pid " + std::to_string(pid) + ": " +
                             child->spec.executable.string() + " ===\n";
  write_all(out_fd, banner);
  write_all(err_fd, banner);
  ::close(out_fd);
  ::close(err_fd);

  int exec_errno = 0;
  ssize_t got = 0;
  do {
    got = ::read(exec_pipe[0], &exec_errno, sizeof exec_errno);
  } while (got < 0 && errno == EINTR);
  ::close(exec_pipe[0]);
  child->pid = pid;
  child->running = true;
  if (got == static_cast<ssize_t>(sizeof exec_errno)) {
    reap(*child, true);
    unregister_group(pid);
    slot = std::move(child);
    throw std::system_error(exec_errno, std::generic_category(),
                            "process " + slot->spec.name + ": exec " + slot->spec.executable.string());
  }
  slot = std::move(child);
  return pid;
}

void ProcessGroup::reap(Child& child, bool block) {
  if (!child.running || child.pid <= 0) return;
  int status = 0;
  pid_t result = 0;
  do {
    result = ::waitpid(child.pid, &status, block ? 0 : WNOHANG);
  } while (result < 0 && errno == EINTR);
  if (result == child.pid) {
    child.running = false;
    child.wait_status = status;
    // The leader is gone; anything it left in its group goes too.
    (void)::kill(-child.pid, SIGKILL);
    unregister_group(child.pid);
  } else if (result < 0 && errno == ECHILD) {
    child.running = false;  // reaped elsewhere (e.g. a SIGCHLD handler of the application)
    unregister_group(child.pid);
  }
}

void ProcessGroup::poll_statuses() {
  if (!watcher_) return;
  watcher_->drain([this](const cdpr_ServiceStatus& status) {
    ServiceStatusView view;
    view.name = std::string(dds::view(status.name));
    view.state = to_state(status.state);
    view.message = std::string(dds::view(status.message));
    view.pid = status.pid;
    view.last_cycle = status.last_cycle;
    view.cycles = status.cycles;
    view.compute_p50_ns = status.compute_p50_ns;
    view.compute_p99_ns = status.compute_p99_ns;
    view.compute_max_ns = status.compute_max_ns;
    statuses_[view.name] = std::move(view);
  });
}

ReadyResult ProcessGroup::wait_ready(const std::vector<std::string>& names, std::chrono::nanoseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  ReadyResult result;
  for (;;) {
    poll_statuses();
    result.not_ready.clear();
    std::string reasons;
    for (const auto& name : names) {
      Child& c = child(name);
      reap(c, false);
      if (!c.running) {
        result.ready = false;
        result.not_ready = {name};
        result.message = name + " (pid " + std::to_string(c.pid) + ") " +
                         (c.wait_status ? describe_status(*c.wait_status) : std::string("is not running")) +
                         " before becoming ready; stderr " + c.stderr_log.string() + ":\n" + stderr_tail(name);
        return result;
      }
      if (!watcher_) continue;
      const std::string& status_name = c.spec.status_name.empty() ? c.spec.name : c.spec.status_name;
      const auto found = statuses_.find(status_name);
      const bool ok = found != statuses_.end() && found->second.pid == c.pid &&
                      (found->second.state == LifecycleState::ready || found->second.state == LifecycleState::active);
      if (ok) continue;
      result.not_ready.push_back(name);
      reasons += "\n  " + name + ": ";
      if (found == statuses_.end()) {
        reasons += "no ServiceStatus \"" + status_name + "\" seen";
      } else {
        reasons += "ServiceStatus " + std::string(to_string(found->second.state)) + " of pid " +
                   std::to_string(found->second.pid) + " (process pid " + std::to_string(c.pid) + ")" +
                   (found->second.message.empty() ? "" : ": " + found->second.message);
      }
    }
    if (result.not_ready.empty()) {
      result.ready = true;
      result.message.clear();
      return result;
    }
    if (Clock::now() >= deadline) {
      result.ready = false;
      result.message = "timeout after " +
                       std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
                       " ms waiting for READY/ACTIVE:" + reasons;
      return result;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool ProcessGroup::kill(const std::string& name, int signal) {
  Child& c = child(name);
  reap(c, false);
  if (!c.running) return false;
  return ::kill(-c.pid, signal) == 0;
}

std::optional<int> ProcessGroup::wait_exit(const std::string& name, std::chrono::nanoseconds timeout) {
  Child& c = child(name);
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    reap(c, false);
    if (!c.running) return c.wait_status;
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(kPollInterval);
  }
}

bool ProcessGroup::stop(const std::string& name, std::chrono::milliseconds grace) {
  Child& c = child(name);
  reap(c, false);
  if (!c.running) return true;
  (void)::kill(-c.pid, SIGTERM);
  if (wait_exit(name, grace)) return true;
  (void)::kill(-c.pid, SIGKILL);
  (void)wait_exit(name, kKillReapTimeout);
  return false;
}

pid_t ProcessGroup::restart(const std::string& name, std::chrono::milliseconds grace) {
  ProcessSpec spec = child(name).spec;
  (void)stop(name, grace);
  return start(std::move(spec));
}

std::vector<std::string> ProcessGroup::stop_all(std::chrono::milliseconds grace) {
  std::vector<std::string> killed;
  for (auto& [name, c] : children_) {
    reap(*c, false);
    if (c->running) (void)::kill(-c->pid, SIGTERM);
  }
  const auto deadline = Clock::now() + grace;
  for (;;) {
    bool any = false;
    for (auto& [name, c] : children_) {
      reap(*c, false);
      any = any || c->running;
    }
    if (!any || Clock::now() >= deadline) break;
    std::this_thread::sleep_for(kPollInterval);
  }
  for (auto& [name, c] : children_) {
    if (!c->running) continue;
    killed.push_back(name);
    (void)::kill(-c->pid, SIGKILL);
    (void)wait_exit(name, kKillReapTimeout);
  }
  return killed;
}

bool ProcessGroup::running(const std::string& name) {
  Child& c = child(name);
  reap(c, false);
  return c.running;
}

pid_t ProcessGroup::pid(const std::string& name) const {
  const auto found = children_.find(name);
  return found == children_.end() ? -1 : found->second->pid;
}

ProcessInfo ProcessGroup::info(const std::string& name) {
  Child& c = child(name);
  reap(c, false);
  ProcessInfo result;
  result.name = name;
  result.pid = c.pid;
  result.running = c.running;
  if (c.wait_status) {
    if (WIFEXITED(*c.wait_status)) result.exit_code = WEXITSTATUS(*c.wait_status);
    if (WIFSIGNALED(*c.wait_status)) result.term_signal = WTERMSIG(*c.wait_status);
  }
  result.starts = c.starts;
  result.stdout_log = c.stdout_log;
  result.stderr_log = c.stderr_log;
  return result;
}

std::vector<ProcessInfo> ProcessGroup::processes() {
  std::vector<ProcessInfo> result;
  for (const auto& [name, c] : children_) result.push_back(info(name));
  return result;
}

std::optional<ServiceStatusView> ProcessGroup::last_status(const std::string& name) {
  poll_statuses();
  const Child& c = child(name);
  const std::string& status_name = c.spec.status_name.empty() ? c.spec.name : c.spec.status_name;
  const auto found = statuses_.find(status_name);
  if (found == statuses_.end()) return std::nullopt;
  return found->second;
}

std::string ProcessGroup::stderr_tail(const std::string& name, std::size_t max_lines) const {
  const Child& c = child(name);
  std::ifstream in(c.stderr_log);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    lines.push_back(line);
    if (lines.size() > max_lines) lines.pop_front();
  }
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

}  // namespace cdpr::runtime::launch
