// drive_latency: DriveState published -> DriveCommand received, over Cyclone DDS on loopback, with
// the real cdpr-sim (realtime, 500 Hz) and cdpr-control processes, and the ddsperf ping-pong
// round trip on the same machine and configuration as the floor (run one after the other, so they
// do not disturb each other).
//
// Measurement, where the drives are: cdpr-sim (--command-latency-out) stamps the write of DriveState
// k and, in its DriveCommand listener on the receive thread, the arrival of the first command
// answering k (one monotonic clock): one hop out, control's reaction and compute, one hop back.
// Nothing else subscribes to the loop's topics. ddsperf reports one line of round-trip
// percentiles per second and its figures here are the median over the seconds of p50 and p99 and
// the largest max; the cell's figures are given both over all samples and as ddsperf states them
// (per second, median over the seconds), and the ratio compares the latter (like for like).
//
//   drive_latency [--cell romp] [--duration 60] [--ddsperf-duration 60] [--rt-priority N] [--json FILE]

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/launch/process_group.hpp"

namespace fs = std::filesystem;
namespace dds = cdpr::runtime::dds;
namespace launch = cdpr::runtime::launch;
using namespace std::chrono_literals;

namespace {

struct Percentiles {
  double p50_us{0}, p99_us{0}, max_us{0};
  std::size_t count{0};
};

// The cell loop and cdpr-control's own cycle (inputs taken, law computed, DriveCommand written:
// the compute-time figures of its ServiceStatus, over the whole run).
struct CellFigures {
  Percentiles round_trip;            // over all samples
  Percentiles round_trip_per_second;  // ddsperf's statistic: median over the seconds of p50, p99
  Percentiles control_cycle;
};

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  const auto index = std::min(values.size() - 1, static_cast<std::size_t>(p * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index), values.end());
  return values[index];
}

Percentiles percentiles_of(const std::vector<double>& values) {
  Percentiles result;
  result.count = values.size();
  result.p50_us = quantile(values, 0.5);
  result.p99_us = quantile(values, 0.99);
  result.max_us = values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
  return result;
}

CellFigures measure_cell(const fs::path& bin, const fs::path& cell_file, const cdpr::CellModel& cell,
                         const dds::DomainConfig& domain, const fs::path& xml, const std::string& partition,
                         double seconds, int rt_priority, const fs::path& log_dir, const fs::path& samples_file) {
  launch::ProcessGroup group({.log_directory = log_dir, .domain = domain, .partition = partition});
  std::vector<std::string> common{"--cell", cell_file.string(), "--domain", std::to_string(domain.domain_id),
                                  "--partition", partition, "--log-level", "warn"};
  if (rt_priority > 0) {
    common.push_back("--rt-priority");
    common.push_back(std::to_string(rt_priority));
  }
  const std::vector<std::string> env{"CDPR_CYCLONEDDS_CONFIG=" + xml.string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> arguments = common;
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    return arguments;
  };
  const fs::path latency_file = samples_file.empty() ? log_dir / "command_latency.txt" : samples_file;
  group.start({.name = "sim", .executable = bin / "services/sim/cdpr-sim",
               .arguments = with({"--mode", "realtime", "--command-latency-out", latency_file.string()}),
               .environment = env, .unset_environment = {"CYCLONEDDS_URI"}, .status_name = "sim"});
  group.start({.name = "control", .executable = bin / "services/control/cdpr-control",
               .arguments = with({"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}),
               .environment = env, .unset_environment = {"CYCLONEDDS_URI"}, .status_name = "control"});
  if (const auto ready = group.wait_ready({"sim", "control"}, 60s); !ready) {
    throw std::runtime_error("services not ready: " + ready.message);
  }

  // Measured where the drives are: cdpr-sim stamps each DriveState write and, in its DriveCommand
  // listener, the arrival of the command answering it (--command-latency-out). Nothing else
  // subscribes to the loop's topics, so the loop is two processes, one hop each way, as ddsperf's.
  std::this_thread::sleep_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds + 2.0)));
  const auto control_status = group.last_status("control");
  group.stop_all();
  std::vector<double> latencies_us;
  std::ifstream in(latency_file);
  std::uint64_t first_cycle = 0;
  bool have_first = false;
  const auto warmup_cycles = static_cast<std::uint64_t>(2.0 * cell.control.rate);
  const auto measured_cycles = static_cast<std::uint64_t>(seconds * cell.control.rate);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() == '#') continue;
    std::istringstream fields(line);
    std::uint64_t cycle = 0;
    std::int64_t ns = 0;
    if (!(fields >> cycle >> ns)) continue;
    if (!have_first) {
      first_cycle = cycle;
      have_first = true;
    }
    if (cycle < first_cycle + warmup_cycles || cycle >= first_cycle + warmup_cycles + measured_cycles) continue;
    latencies_us.push_back(static_cast<double>(ns) * 1e-3);
  }
  CellFigures figures{percentiles_of(latencies_us), {}, {}};
  const auto per_second = static_cast<std::size_t>(cell.control.rate);
  std::vector<double> p50s, p99s;
  for (std::size_t begin = 0; begin + per_second <= latencies_us.size(); begin += per_second) {
    const std::vector<double> second(latencies_us.begin() + static_cast<std::ptrdiff_t>(begin),
                                     latencies_us.begin() + static_cast<std::ptrdiff_t>(begin + per_second));
    p50s.push_back(quantile(second, 0.5));
    p99s.push_back(quantile(second, 0.99));
  }
  figures.round_trip_per_second = Percentiles{.p50_us = quantile(p50s, 0.5), .p99_us = quantile(p99s, 0.5),
                                              .max_us = figures.round_trip.max_us, .count = latencies_us.size()};
  if (control_status) {
    figures.control_cycle = Percentiles{.p50_us = 1e-3 * static_cast<double>(control_status->compute_p50_ns),
                                        .p99_us = 1e-3 * static_cast<double>(control_status->compute_p99_ns),
                                        .max_us = 1e-3 * static_cast<double>(control_status->compute_max_ns),
                                        .count = control_status->cycles};
  }
  return figures;
}

Percentiles measure_ddsperf(const dds::DomainConfig& domain, double seconds, int rt_priority, const fs::path& log_dir) {
  launch::ProcessGroup group({.log_directory = log_dir, .domain = std::nullopt, .partition = {}});
  const std::string duration = std::to_string(static_cast<int>(std::ceil(seconds)) + 2);
  const std::vector<std::string> env{"CYCLONEDDS_URI=" + domain.config};
  // Under --rt-priority both ddsperf processes run under SCHED_FIFO at the same priority (chrt).
  const auto ddsperf = [&](std::vector<std::string> mode) {
    std::vector<std::string> arguments{"-i", std::to_string(domain.domain_id), "-D", duration};
    arguments.insert(arguments.end(), mode.begin(), mode.end());
    if (rt_priority > 0) arguments.insert(arguments.begin(), {"-f", std::to_string(rt_priority), "/usr/bin/ddsperf"});
    return arguments;
  };
  const fs::path executable = rt_priority > 0 ? "/usr/bin/chrt" : "/usr/bin/ddsperf";
  group.start({.name = "ddsperf-pong", .executable = executable, .arguments = ddsperf({"pong"}), .environment = env,
               .unset_environment = {}, .status_name = {}});
  group.start({.name = "ddsperf-ping", .executable = executable, .arguments = ddsperf({"ping", "500Hz"}),
               .environment = env, .unset_environment = {}, .status_name = {}});
  (void)group.wait_exit("ddsperf-ping", std::chrono::seconds(static_cast<int>(seconds) + 30));
  group.stop_all();
  std::ifstream log(group.info("ddsperf-ping").stdout_log);
  const std::regex line(R"(50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us max ([0-9.]+)us cnt ([0-9]+))");
  std::vector<double> p50, p99;
  Percentiles result;
  int index = 0;
  for (std::string text; std::getline(log, text);) {
    std::smatch match;
    if (!std::regex_search(text, match, line)) continue;
    if (index++ < 2) continue;  // warm-up seconds, as for the cell
    p50.push_back(std::stod(match[1]));
    p99.push_back(std::stod(match[2]));
    result.max_us = std::max(result.max_us, std::stod(match[3]));
    result.count += std::stoul(match[4]);
  }
  result.p50_us = quantile(p50, 0.5);
  result.p99_us = quantile(p99, 0.5);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  std::string cell_name = "romp";
  double duration = 60.0;
  double ddsperf_duration = 60.0;
  std::string json_file;
  std::string samples_file;
  int rt_priority = 0;
  CLI::App app{"drive_latency: DriveState -> DriveCommand latency of cdpr-sim + cdpr-control over DDS, beside ddsperf ping-pong"};
  app.add_option("--cell", cell_name, "reference cell")->capture_default_str();
  app.add_option("--duration", duration, "[s] measured time of the cell loop")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--ddsperf-duration", ddsperf_duration, "[s] of ddsperf ping-pong (0: skip)")->capture_default_str();
  app.add_option("--json", json_file, "write the figures as JSON");
  app.add_option("--samples", samples_file, "keep cdpr-sim's latency samples (lines 'cycle latency_ns') in FILE");
  app.add_option("--rt-priority", rt_priority,
                 "SCHED_FIFO priority of cdpr-sim, cdpr-control, this probe and ddsperf (0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  CLI11_PARSE(app, argc, argv);

  const fs::path bin = CDPR_LATENCY_BINARY_DIR;
  const auto local = dds::find_local_config();
  if (!local) {
    std::fprintf(stderr, "drive_latency: deploy/cyclonedds/local.xml not found\n");
    return 3;
  }
  const std::uint32_t domain_id = 150 + static_cast<std::uint32_t>(::getpid() % 50);
  const dds::DomainConfig domain = dds::domain_config_from_file(domain_id, *local);
  const fs::path cell_file = local->parent_path().parent_path() / "cells" / (cell_name + ".textproto");
  const cdpr::CellModel cell = cdpr::runtime::load_cell(cell_file);
  const fs::path log_dir = fs::temp_directory_path() / ("cdpr-latency-" + std::to_string(::getpid()));
  fs::create_directories(log_dir);

  std::printf("measuring %s at %.0f Hz for %.0f s (realtime cdpr-sim + cdpr-control) ...\n", cell.name.c_str(),
              cell.control.rate, duration);
  std::fflush(stdout);
  if (rt_priority > 0) {
    // The probe's own threads (created with its participant) run at the services' priority.
    sched_param parameters{};
    parameters.sched_priority = rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &parameters) != 0) {
      std::fprintf(stderr, "drive_latency: --rt-priority %d: SCHED_FIFO refused\n", rt_priority);
      return 3;
    }
  }
  const CellFigures cell_figures = measure_cell(bin, cell_file, cell, domain, *local, "latency-" + std::to_string(::getpid()),
                                        duration, rt_priority, log_dir, samples_file);
  const Percentiles& loop = cell_figures.round_trip;
  Percentiles floor;
  if (ddsperf_duration > 0) {
    std::printf("measuring ddsperf ping-pong at 500 Hz for %.0f s ...\n", ddsperf_duration);
    std::fflush(stdout);
    floor = measure_ddsperf(domain, ddsperf_duration, rt_priority, log_dir);
  }
  std::printf("\n%-38s %10s %10s %10s %8s\n", "round trip [us]", "p50", "p99", "max", "samples");
  const auto row = [](const char* name, const Percentiles& p) {
    std::printf("%-38s %10.1f %10.1f %10.1f %8zu\n", name, p.p50_us, p.p99_us, p.max_us, p.count);
  };
  row("DriveState -> DriveCommand (cell)", loop);
  row("  per second, median (as ddsperf)", cell_figures.round_trip_per_second);
  row("  of it: cdpr-control cycle", cell_figures.control_cycle);
  if (ddsperf_duration > 0) {
    std::printf("%-38s %10.1f %10.1f %10.1f %8zu\n", "ddsperf ping-pong (floor)", floor.p50_us, floor.p99_us,
                floor.max_us, floor.count);
    const double like = cell_figures.round_trip_per_second.p99_us;
    std::printf("p99 ratio cell / ddsperf: %.2f per second as ddsperf states it (target <= 2); %.2f with the "
                "cell's p99 over all samples\n",
                floor.p99_us > 0 ? like / floor.p99_us : 0.0, floor.p99_us > 0 ? loop.p99_us / floor.p99_us : 0.0);
  }
  if (!json_file.empty()) {
    const auto as_json = [](const Percentiles& p) {
      return nlohmann::json{{"p50_us", p.p50_us}, {"p99_us", p.p99_us}, {"max_us", p.max_us}, {"samples", p.count}};
    };
    std::ofstream(json_file) << nlohmann::json{{"cell", as_json(loop)},
                                               {"cell_per_second", as_json(cell_figures.round_trip_per_second)},
                                               {"control_cycle", as_json(cell_figures.control_cycle)},
                                               {"ddsperf", as_json(floor)},
                                               {"rt_priority", rt_priority}}
                                    .dump(2)
                             << "\n";
  }
  std::error_code ignored;
  fs::remove_all(log_dir, ignored);
  return loop.count > 0 ? 0 : 1;
}
