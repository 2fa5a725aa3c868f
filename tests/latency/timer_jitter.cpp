// timer_jitter: how late a periodic thread wakes on this machine, what cyclictest measures. One
// thread per CPU, pinned to it, sleeps to absolute deadlines of CLOCK_MONOTONIC every period and
// records how late it woke. A cell at 500 Hz needs every service of its loop to run within the
// DriveCommand deadline (5 cycles = 10 ms); a machine whose idle threads wake that late cannot
// hold it, whatever the services do. Stalls seen on every CPU at once (within one period) are
// counted apart: they stop the whole machine (a virtual machine's host, firmware), not one CPU.
//
//   timer_jitter [--period-us 2000] [--duration 60] [--rt-priority 0] [--json FILE]
//
// SIGINT / SIGTERM end the measurement early (the figures so far are printed and written).
// Exit status 0; the figures are the result (the soak test runs it beside the cell).

#include <CLI/CLI.hpp>
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr std::int64_t kNs = 1'000'000'000;
std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop.store(true); }

struct Late {
  std::int64_t at_ns;    // [ns] since the start, when the thread should have woken
  std::int64_t late_ns;  // [ns] how late it woke
};

struct ThreadFigures {
  int cpu = 0;
  std::vector<std::int64_t> late_ns;  // every wake-up
  std::vector<Late> over_1ms;         // wake-ups later than 1 ms
};

std::int64_t now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNs + t.tv_nsec;
}

double quantile_us(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0.0;
  const auto i = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return 1e-3 * static_cast<double>(v[i]);
}

void run_thread(ThreadFigures& figures, std::int64_t start_ns, std::int64_t period_ns, std::int64_t cycles,
                int rt_priority) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(figures.cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (rt_priority > 0) {
    sched_param parameters{};
    parameters.sched_priority = rt_priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &parameters) != 0) {
      std::fprintf(stderr, "timer_jitter: SCHED_FIFO %d refused on CPU %d\n", rt_priority, figures.cpu);
    }
  }
  figures.late_ns.reserve(static_cast<std::size_t>(cycles));
  for (std::int64_t k = 1; k <= cycles && !g_stop.load(std::memory_order_relaxed); ++k) {
    const std::int64_t due = start_ns + k * period_ns;
    timespec t{static_cast<time_t>(due / kNs), static_cast<long>(due % kNs)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) != 0 && !g_stop.load()) {
    }
    const std::int64_t late = now_ns() - due;
    figures.late_ns.push_back(late);
    if (late > 1'000'000) figures.over_1ms.push_back(Late{due - start_ns, late});
  }
}

}  // namespace

int main(int argc, char** argv) {
  long period_us = 2000;
  double duration = 60.0;
  int rt_priority = 0;
  std::string json_file;
  CLI::App app{"timer_jitter: wake-up lateness of a periodic thread on every CPU (cyclictest-like)"};
  app.add_option("--period-us", period_us, "[us] period of the threads")->check(CLI::Range(100L, 1'000'000L))->capture_default_str();
  app.add_option("--duration", duration, "[s] measured time")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority (0: normal scheduling)")->check(CLI::Range(0, 99));
  app.add_option("--json", json_file, "write the figures as JSON");
  CLI11_PARSE(app, argc, argv);

  struct sigaction action{};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const unsigned cpus = std::max(1U, std::thread::hardware_concurrency());
  const std::int64_t period_ns = static_cast<std::int64_t>(period_us) * 1000;
  const auto cycles = static_cast<std::int64_t>(duration * 1e9 / static_cast<double>(period_ns));
  std::vector<ThreadFigures> figures(cpus);
  const std::int64_t start = now_ns() + 100'000'000;
  {
    std::vector<std::jthread> threads;
    for (unsigned c = 0; c < cpus; ++c) {
      figures[c].cpu = static_cast<int>(c);
      threads.emplace_back(run_thread, std::ref(figures[c]), start, period_ns, cycles, rt_priority);
    }
  }

  // Machine-wide stalls: a late wake-up (> 1 ms) of every CPU's thread for the same period.
  std::vector<Late> machine;
  for (const Late& l : figures[0].over_1ms) {
    bool everywhere = true;
    std::int64_t late = l.late_ns;
    for (unsigned c = 1; c < cpus && everywhere; ++c) {
      const auto& other = figures[c].over_1ms;
      const auto it = std::find_if(other.begin(), other.end(), [&](const Late& o) { return o.at_ns == l.at_ns; });
      everywhere = it != other.end();
      if (everywhere) late = std::min(late, it->late_ns);
    }
    if (everywhere) machine.push_back(Late{l.at_ns, late});
  }

  std::printf("timer_jitter: %u CPUs, period %ld us, %.0f s, %s\n", cpus, period_us, duration,
              rt_priority > 0 ? ("SCHED_FIFO " + std::to_string(rt_priority)).c_str() : "normal scheduling");
  std::printf("%-6s %10s %10s %10s %8s %8s\n", "CPU", "p50 [us]", "p99 [us]", "max [us]", ">1 ms", ">10 ms");
  nlohmann::json out{{"period_us", period_us}, {"duration_s", duration}, {"rt_priority", rt_priority}};
  std::int64_t worst = 0;
  for (const ThreadFigures& f : figures) {
    const auto over_10 = std::count_if(f.over_1ms.begin(), f.over_1ms.end(), [](const Late& l) { return l.late_ns > 10'000'000; });
    const std::int64_t max = f.late_ns.empty() ? 0 : *std::max_element(f.late_ns.begin(), f.late_ns.end());
    worst = std::max(worst, max);
    std::printf("%-6d %10.1f %10.1f %10.1f %8zu %8td\n", f.cpu, quantile_us(f.late_ns, 0.5), quantile_us(f.late_ns, 0.99),
                1e-3 * static_cast<double>(max), f.over_1ms.size(), over_10);
    out["cpus"].push_back({{"cpu", f.cpu}, {"p50_us", quantile_us(f.late_ns, 0.5)}, {"p99_us", quantile_us(f.late_ns, 0.99)},
                           {"max_us", 1e-3 * static_cast<double>(max)}, {"over_1ms", f.over_1ms.size()},
                           {"over_10ms", over_10}});
  }
  const auto machine_10 = std::count_if(machine.begin(), machine.end(), [](const Late& l) { return l.late_ns > 10'000'000; });
  std::int64_t machine_max = 0;
  for (const Late& l : machine) machine_max = std::max(machine_max, l.late_ns);
  std::printf("every CPU late at once: %zu times over 1 ms, %td over 10 ms, longest %.1f ms\n", machine.size(),
              machine_10, 1e-6 * static_cast<double>(machine_max));
  for (const Late& l : machine) {
    if (l.late_ns > 5'000'000) std::printf("  at %8.3f s: %.1f ms\n", 1e-9 * static_cast<double>(l.at_ns), 1e-6 * static_cast<double>(l.late_ns));
  }
  out["machine_stalls_over_1ms"] = machine.size();
  out["machine_stalls_over_10ms"] = machine_10;
  out["machine_stall_max_ms"] = 1e-6 * static_cast<double>(machine_max);
  out["max_us"] = 1e-3 * static_cast<double>(worst);
  for (const Late& l : machine) {
    out["machine_stalls"].push_back({{"at_s", 1e-9 * static_cast<double>(l.at_ns)}, {"ms", 1e-6 * static_cast<double>(l.late_ns)}});
  }
  if (!json_file.empty()) std::ofstream(json_file) << out.dump(2) << "\n";
  return 0;
}
