// drive_latency: DriveState published -> DriveCommand received, over Cyclone DDS on loopback, with
// the real cdpr-sim (realtime, 500 Hz) and cdpr-control processes, and the ddsperf ping-pong
// round trip on the same machine and configuration as the floor (run one after the other, so they
// do not disturb each other).
//
// Measurement: this process subscribes to DriveState and DriveCommand. For every DriveCommand of
// cycle k it takes latency = (time it is taken here) - (source timestamp of DriveState k), both
// on CLOCK_REALTIME of this machine: the sim's publication, control's reaction and compute, and
// one hop back, i.e. what the drives see. ddsperf reports one line of round-trip percentiles per
// second; its figures here are the median over the seconds of p50 and p99, and the largest max.
//
//   drive_latency [--cell romp] [--duration 60] [--ddsperf-duration 60] [--json FILE]

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "cdpr/runtime/config/cell_loader.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/waitset.hpp"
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

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  const auto index = std::min(values.size() - 1, static_cast<std::size_t>(p * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index), values.end());
  return values[index];
}

std::int64_t now_realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Percentiles measure_cell(const fs::path& bin, const fs::path& cell_file, const cdpr::CellModel& cell,
                         const dds::DomainConfig& domain, const fs::path& xml, const std::string& partition,
                         double seconds, const fs::path& log_dir) {
  launch::ProcessGroup group({.log_directory = log_dir, .domain = domain, .partition = partition});
  const std::vector<std::string> common{"--cell", cell_file.string(), "--domain", std::to_string(domain.domain_id),
                                        "--partition", partition, "--log-level", "warn"};
  const std::vector<std::string> env{"CDPR_CYCLONEDDS_CONFIG=" + xml.string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> arguments = common;
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    return arguments;
  };
  group.start({.name = "sim", .executable = bin / "services/sim/cdpr-sim", .arguments = with({"--mode", "realtime"}),
               .environment = env, .unset_environment = {"CYCLONEDDS_URI"}, .status_name = "sim"});
  group.start({.name = "control", .executable = bin / "services/control/cdpr-control",
               .arguments = with({"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}),
               .environment = env, .unset_environment = {"CYCLONEDDS_URI"}, .status_name = "control"});
  if (const auto ready = group.wait_ready({"sim", "control"}, 60s); !ready) {
    throw std::runtime_error("services not ready: " + ready.message);
  }

  dds::Participant participant(domain);
  dds::Subscriber subscriber(participant, partition);
  auto state_qos = dds::qos_for(dds::TopicKind::drive_state, cell.control.rate);
  state_qos.keep_last(64);
  auto command_qos = dds::qos_for(dds::TopicKind::drive_command, cell.control.rate);
  command_qos.keep_last(64);
  dds::Reader<cdpr_DriveState> states(subscriber, state_qos);
  dds::Reader<cdpr_DriveCommand> commands(subscriber, command_qos);
  dds::WaitSet waitset(participant);
  waitset.attach(states, 1);
  waitset.attach(commands, 2);

  std::unordered_map<std::uint64_t, std::int64_t> published;  // cycle -> DriveState source stamp [ns]
  std::vector<double> latencies_us;
  latencies_us.reserve(static_cast<std::size_t>(seconds * cell.control.rate * 1.1));
  std::array<cdpr_DriveState, 64> state_batch{};
  std::array<dds::SampleInfo, 64> state_infos{};
  std::array<cdpr_DriveCommand, 64> command_batch{};
  std::array<dds::WaitSet::Token, 4> fired{};
  const auto warmup_end = std::chrono::steady_clock::now() + 2s;
  const auto end = warmup_end + std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds));
  while (std::chrono::steady_clock::now() < end) {
    (void)waitset.wait(100ms, fired);
    const auto taken_states = states.take_all(state_batch, state_infos);
    for (std::size_t i = 0; i < taken_states.count; ++i) published[state_batch[i].cycle] = state_infos[i].source_timestamp_ns;
    const auto taken_commands = commands.take_all(command_batch);
    const std::int64_t received = now_realtime_ns();
    const bool measuring = std::chrono::steady_clock::now() >= warmup_end;
    for (std::size_t i = 0; i < taken_commands.count; ++i) {
      const auto it = published.find(command_batch[i].cycle);
      if (it == published.end()) continue;
      if (measuring) latencies_us.push_back(static_cast<double>(received - it->second) * 1e-3);
      published.erase(it);
    }
    if (published.size() > 10000) published.clear();
  }
  group.stop_all();
  Percentiles result;
  result.count = latencies_us.size();
  result.p50_us = quantile(latencies_us, 0.5);
  result.p99_us = quantile(latencies_us, 0.99);
  result.max_us = latencies_us.empty() ? 0.0 : *std::max_element(latencies_us.begin(), latencies_us.end());
  return result;
}

Percentiles measure_ddsperf(const dds::DomainConfig& domain, double seconds, const fs::path& log_dir) {
  launch::ProcessGroup group({.log_directory = log_dir, .domain = std::nullopt, .partition = {}});
  const std::string duration = std::to_string(static_cast<int>(std::ceil(seconds)) + 2);
  const std::vector<std::string> env{"CYCLONEDDS_URI=" + domain.config};
  group.start({.name = "ddsperf-pong", .executable = "/usr/bin/ddsperf",
               .arguments = {"-i", std::to_string(domain.domain_id), "-D", duration, "pong"}, .environment = env,
               .unset_environment = {}, .status_name = {}});
  group.start({.name = "ddsperf-ping", .executable = "/usr/bin/ddsperf",
               .arguments = {"-i", std::to_string(domain.domain_id), "-D", duration, "ping", "500Hz"}, .environment = env,
               .unset_environment = {}, .status_name = {}});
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
  CLI::App app{"drive_latency: DriveState -> DriveCommand latency of cdpr-sim + cdpr-control over DDS, beside ddsperf ping-pong"};
  app.add_option("--cell", cell_name, "reference cell")->capture_default_str();
  app.add_option("--duration", duration, "[s] measured time of the cell loop")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--ddsperf-duration", ddsperf_duration, "[s] of ddsperf ping-pong (0: skip)")->capture_default_str();
  app.add_option("--json", json_file, "write the figures as JSON");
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
  const Percentiles loop = measure_cell(bin, cell_file, cell, domain, *local, "latency-" + std::to_string(::getpid()), duration, log_dir);
  Percentiles floor;
  if (ddsperf_duration > 0) {
    std::printf("measuring ddsperf ping-pong at 500 Hz for %.0f s ...\n", ddsperf_duration);
    std::fflush(stdout);
    floor = measure_ddsperf(domain, ddsperf_duration, log_dir);
  }
  std::printf("\n%-38s %10s %10s %10s %8s\n", "round trip [us]", "p50", "p99", "max", "samples");
  std::printf("%-38s %10.1f %10.1f %10.1f %8zu\n", "DriveState -> DriveCommand (cell)", loop.p50_us, loop.p99_us,
              loop.max_us, loop.count);
  if (ddsperf_duration > 0) {
    std::printf("%-38s %10.1f %10.1f %10.1f %8zu\n", "ddsperf ping-pong (floor)", floor.p50_us, floor.p99_us,
                floor.max_us, floor.count);
    std::printf("p99 ratio cell / ddsperf: %.2f (target <= 2)\n", floor.p99_us > 0 ? loop.p99_us / floor.p99_us : 0.0);
  }
  if (!json_file.empty()) {
    const auto as_json = [](const Percentiles& p) {
      return nlohmann::json{{"p50_us", p.p50_us}, {"p99_us", p.p99_us}, {"max_us", p.max_us}, {"samples", p.count}};
    };
    std::ofstream(json_file) << nlohmann::json{{"cell", as_json(loop)}, {"ddsperf", as_json(floor)}}.dump(2) << "\n";
  }
  std::error_code ignored;
  fs::remove_all(log_dir, ignored);
  return loop.count > 0 ? 0 : 1;
}
