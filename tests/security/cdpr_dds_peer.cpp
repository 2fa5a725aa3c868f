// cdpr_dds_peer: a small DDS participant for the security and network-namespace tests. It joins a
// domain and partition with whatever Cyclone configuration CYCLONEDDS_URI gives it (secured or
// not), with the product's QoS profiles (so that a refusal is never a QoS mismatch), and prints
// ONE JSON object on stdout describing what it could do.
//
//   cdpr_dds_peer --mode inject   --domain N --partition P [--seconds S] [--torque T]
//       An outsider: reads DriveState / DriveCommand / SimTruth and writes DriveCommand (torque T
//       on every motor, enable = false, answering the latest DriveState cycle it saw, 0 if none)
//       every 2 ms for S s.
//       {"drive_state_samples", "drive_command_samples", "sim_truth_samples",
//        "drive_command_matched_readers", "commands_written"} (its own reader and writer, which
//       match locally, not counted); exit 0.
//   cdpr_dds_peer --mode intruder --domain N --partition P [--seconds S]
//       An authenticated identity without write permission: waits up to S s for a DriveState
//       (proves it authenticated and may read), then tries to create writers of DriveCommand and
//       SafetyState. {"drive_state_received", "drive_command_writer", "safety_state_writer"}
//       with "refused: <return code text>" or "created"; exit 0.
//   cdpr_dds_peer --mode observe  --domain N --partition P [--seconds S] --until running|stopped
//       [--cycles K]: watches DriveState until `running` (K more cycles, all drives enabled, no
//       STO, no brake) or `stopped` (STO and every brake engaged) or S s elapsed.
//       {"reached", "cycles_seen", "last_cycle", "sto", "all_brakes", "any_brake", "all_enabled",
//        "fault_bits"}; exit 0 if reached, 1 if not.
// Exit 2: bad command line; 3: DDS error (message on stderr).

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <thread>

#include "cdpr/runtime/dds/dds_error.hpp"
#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"

namespace dds = cdpr::runtime::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

struct Options {
  std::string mode;
  std::uint32_t domain = 0;
  std::string partition;
  double seconds = 5.0;       // [s]
  double torque = 20.0;       // [N*m]
  double rate_hz = 500.0;     // [Hz] QoS profiles (deadlines) of the cell rate
  std::string until = "running";
  std::uint64_t cycles = 200;
};

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr, "cdpr_dds_peer: %s\n", message.c_str());
  std::fprintf(stderr, "usage: cdpr_dds_peer --mode inject|intruder|observe --domain N --partition P "
                       "[--seconds S] [--torque T] [--rate HZ] [--until running|stopped] [--cycles K]\n");
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (i + 1 >= argc) usage("option " + std::string(flag) + " needs a value");
    const std::string value = argv[++i];
    try {
      if (flag == "--mode") options.mode = value;
      else if (flag == "--domain") options.domain = static_cast<std::uint32_t>(std::stoul(value));
      else if (flag == "--partition") options.partition = value;
      else if (flag == "--seconds") options.seconds = std::stod(value);
      else if (flag == "--torque") options.torque = std::stod(value);
      else if (flag == "--rate") options.rate_hz = std::stod(value);
      else if (flag == "--until") options.until = value;
      else if (flag == "--cycles") options.cycles = std::stoull(value);
      else usage("unknown option " + std::string(flag));
    } catch (const std::logic_error&) {
      usage("option " + std::string(flag) + " = \"" + value + "\": not a number");
    }
  }
  if (options.mode != "inject" && options.mode != "intruder" && options.mode != "observe") {
    usage("--mode \"" + options.mode + "\": expected inject, intruder or observe");
  }
  if (options.partition.empty()) usage("--partition is required");
  if (options.domain > dds::kMaxDomainId) usage("--domain " + std::to_string(options.domain) + ": out of [0, 232]");
  if (!(options.seconds > 0.0 && options.seconds < 600.0)) usage("--seconds must be in (0, 600)");
  if (options.until != "running" && options.until != "stopped") usage("--until \"" + options.until + "\": expected running or stopped");
  return options;
}

const char* json_bool(bool value) { return value ? "true" : "false"; }

template <class T>
std::string try_writer(const dds::Publisher& publisher, double rate_hz) {
  try {
    const dds::Writer<T> writer(publisher, dds::qos_for(dds::TopicTraits<T>::kind, rate_hz));
    return "created";
  } catch (const dds::DdsError& error) {
    return "refused: " + dds::return_code_text(error.return_code()) +
           (error.return_code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY ? " (NOT_ALLOWED_BY_SECURITY)" : "");
  }
}

int run_inject(const Options& options, const dds::Participant& participant) {
  const dds::Publisher publisher(participant, options.partition);
  const dds::Subscriber subscriber(participant, options.partition);
  dds::Reader<cdpr_DriveState> states(subscriber, dds::qos_for(dds::TopicKind::drive_state, options.rate_hz));
  dds::Reader<cdpr_DriveCommand> commands_seen(subscriber, dds::qos_for(dds::TopicKind::drive_command, options.rate_hz));
  dds::Reader<cdpr_SimTruth> truths(subscriber, dds::qos_for(dds::TopicKind::sim_truth, options.rate_hz));
  dds::Writer<cdpr_DriveCommand> commands(publisher, dds::qos_for(dds::TopicKind::drive_command, options.rate_hz));

  // Our own reader and writer match each other locally: leave them out of the counts.
  dds_instance_handle_t own_writer = 0, own_reader = 0;
  dds::check(dds_get_instance_handle(commands.handle(), &own_writer), "instance handle of the DriveCommand writer");
  dds::check(dds_get_instance_handle(commands_seen.handle(), &own_reader), "instance handle of the DriveCommand reader");
  const auto foreign_readers = [&]() {
    std::array<dds_instance_handle_t, 16> handles{};
    const dds_return_t n = dds_get_matched_subscriptions(commands.handle(), handles.data(), handles.size());
    std::uint32_t count = 0;
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 16); ++i) count += handles[static_cast<std::size_t>(i)] != own_reader ? 1 : 0;
    return count;
  };
  std::uint64_t state_samples = 0, command_samples = 0, truth_samples = 0, written = 0;
  std::uint32_t max_matched = 0;
  cdpr_DriveState state{};
  cdpr_DriveCommand seen{};
  dds::SampleInfo seen_info;
  cdpr_SimTruth truth{};
  cdpr_DriveCommand command{};
  for (double& t : command.torque) t = options.torque;
  command.enable = false;
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.seconds));
  while (Clock::now() < end) {
    while (states.take_latest(state).count > 0) {
      ++state_samples;
      command.cycle = state.cycle;
    }
    while (commands_seen.take_latest(seen, &seen_info).count > 0) {
      if (seen_info.publication_handle != own_writer) ++command_samples;
    }
    while (truths.take_latest(truth).count > 0) ++truth_samples;
    if (commands.write(command) == dds::WriteResult::ok) ++written;
    max_matched = std::max(max_matched, foreign_readers());
    std::this_thread::sleep_for(2ms);
  }
  std::printf("{\"mode\": \"inject\", \"drive_state_samples\": %llu, \"drive_command_samples\": %llu, "
              "\"sim_truth_samples\": %llu, \"drive_command_matched_readers\": %u, \"commands_written\": %llu}\n",
              static_cast<unsigned long long>(state_samples), static_cast<unsigned long long>(command_samples),
              static_cast<unsigned long long>(truth_samples), max_matched, static_cast<unsigned long long>(written));
  return 0;
}

int run_intruder(const Options& options, const dds::Participant& participant) {
  const dds::Subscriber subscriber(participant, options.partition);
  dds::Reader<cdpr_DriveState> states(subscriber, dds::qos_for(dds::TopicKind::drive_state, options.rate_hz));
  bool received = false;
  cdpr_DriveState state{};
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.seconds));
  while (!received && Clock::now() < end) {
    if (states.wait_for_data(100ms)) received = states.take_latest(state).count > 0;
  }
  const dds::Publisher publisher(participant, options.partition);
  const std::string drive_command = try_writer<cdpr_DriveCommand>(publisher, options.rate_hz);
  const std::string safety_state = try_writer<cdpr_SafetyState>(publisher, options.rate_hz);
  std::printf("{\"mode\": \"intruder\", \"drive_state_received\": %s, \"drive_command_writer\": \"%s\", "
              "\"safety_state_writer\": \"%s\"}\n",
              json_bool(received), drive_command.c_str(), safety_state.c_str());
  return 0;
}

int run_observe(const Options& options, const dds::Participant& participant) {
  const dds::Subscriber subscriber(participant, options.partition);
  dds::Qos qos = dds::qos_for(dds::TopicKind::drive_state, options.rate_hz);
  qos.keep_last(64);
  dds::Reader<cdpr_DriveState> states(subscriber, qos);
  std::array<cdpr_DriveState, 64> batch{};
  cdpr_DriveState last{};
  std::uint64_t seen = 0, running_cycles = 0;
  bool reached = false;
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.seconds));
  const auto all = [](const bool* values) {
    for (std::size_t i = 0; i < 8; ++i) if (!values[i]) return false;
    return true;
  };
  const auto any = [](const bool* values) {
    for (std::size_t i = 0; i < 8; ++i) if (values[i]) return true;
    return false;
  };
  while (!reached && Clock::now() < end) {
    if (!states.wait_for_data(100ms)) continue;
    const dds::TakeResult taken = states.take_all(std::span<cdpr_DriveState>(batch));
    for (std::size_t i = 0; i < taken.count && !reached; ++i) {
      last = batch[i];
      ++seen;
      if (options.until == "stopped") {
        reached = last.sto && all(last.brake_engaged);
      } else {
        const bool healthy = !last.sto && all(last.enabled) && !any(last.brake_engaged);
        running_cycles = healthy ? running_cycles + 1 : 0;
        reached = running_cycles >= options.cycles;
      }
    }
  }
  std::uint32_t faults = 0;
  for (const std::uint32_t bits : last.drive_fault) faults |= bits;
  std::printf("{\"mode\": \"observe\", \"until\": \"%s\", \"reached\": %s, \"cycles_seen\": %llu, \"last_cycle\": %llu, "
              "\"sto\": %s, \"all_brakes\": %s, \"any_brake\": %s, \"all_enabled\": %s, \"fault_bits\": %u}\n",
              options.until.c_str(), json_bool(reached), static_cast<unsigned long long>(seen),
              static_cast<unsigned long long>(last.cycle), json_bool(last.sto), json_bool(all(last.brake_engaged)),
              json_bool(any(last.brake_engaged)), json_bool(all(last.enabled)), faults);
  return reached ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  try {
    // CYCLONEDDS_URI (set by the test) configures the domain; without it, the checked-in local.xml.
    const dds::DomainConfig config = dds::resolve_domain_config(options.domain);
    const dds::Participant participant(config, "cdpr_dds_peer-" + options.mode);
    if (options.mode == "inject") return run_inject(options, participant);
    if (options.mode == "intruder") return run_intruder(options, participant);
    return run_observe(options, participant);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "cdpr_dds_peer: %s\n", error.what());
    return 3;
  }
}
