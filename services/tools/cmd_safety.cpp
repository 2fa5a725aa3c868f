// cdpr safety: talk to a running cdpr-safety over DDS.
//   cdpr safety estop [--category sto|ss1] [--reason TEXT] [--operator NAME]
//   cdpr safety reset --operator NAME
//   cdpr safety status [--json]
// Common: --cell NAME|FILE --domain N --partition NAME (live_cell.hpp: the convention of every
// subcommand that talks to a running cell)
//         --timeout-ms N (default 5000) --json
// estop / reset write a SafetyRequest, wait (bounded) for cdpr-safety's answer (ServiceStatus
// message "request <id> ...") and the SafetyState that follows, print the state and the causes.
// Exit codes: 0 accepted, 1 refused, 2 bad usage, 3 no answer (no cdpr-safety in the domain and
// partition, or too slow).

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/dds/owned_sample.hpp"
#include "cdpr/runtime/dds/participant.hpp"
#include "cdpr/runtime/dds/publisher.hpp"
#include "cdpr/runtime/dds/qos_profiles.hpp"
#include "cdpr/runtime/dds/reader.hpp"
#include "cdpr/runtime/dds/subscriber.hpp"
#include "cdpr/runtime/dds/writer.hpp"
#include "cdpr/runtime/service/monotonic_clock.hpp"
#include "cdpr/safety/safety_cause.hpp"
#include "cli_support.hpp"
#include "live_cell.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

namespace dds = runtime::dds;
using Clock = std::chrono::steady_clock;

struct SafetyCliOptions {
  std::string cell;  // empty: live_cell.hpp
  std::optional<std::uint32_t> domain;
  std::string partition;
  int timeout_ms = 5000;
  bool json = false;
  std::string category;  // estop: sto|ss1 (empty: the cell's operator stop)
  std::string reason;
  std::string operator_name;
};

enum class Action { kEstop, kReset, kStatus };

struct SafetySnapshot {
  bool have = false;
  std::uint64_t seq = 0;
  std::uint64_t cycle = 0;
  std::string state;
  std::string stop_category;
  bool latched = false;
  bool reset_allowed = false;
  nlohmann::json causes = nlohmann::json::array();
};

SafetySnapshot snapshot_of(const cdpr_SafetyState& s) {
  SafetySnapshot out;
  out.have = true;
  out.seq = s.seq;
  out.cycle = s.cycle;
  out.state = to_string(static_cast<SafetyStateKind>(s.state));
  out.stop_category = to_string(static_cast<SafetyStopCategory>(s.stop_category));
  out.latched = s.latched;
  out.reset_allowed = s.reset_allowed;
  for (std::uint32_t i = 0; i < s.causes._length; ++i) {
    const cdpr_SafetyCause& c = s.causes._buffer[i];
    out.causes.push_back({{"code", to_string(static_cast<SafetyCauseCode>(c.code))},
                          {"category", to_string(static_cast<SafetyStopCategory>(c.category))},
                          {"text", c.text != nullptr ? c.text : ""},
                          {"cycle", c.cycle},
                          {"active", c.active}});
  }
  return out;
}

class SafetyClient {
 public:
  SafetyClient(const SafetyCliOptions& o, const std::string& partition, double rate)
      : participant_(dds::resolve_domain_config(o.domain), "cdpr-safety-cli"),
        publisher_(participant_, partition),
        subscriber_(participant_, partition),
        states_(subscriber_, dds::qos_for(dds::TopicKind::safety_state, rate)),
        statuses_(subscriber_, dds::qos_for(dds::TopicKind::service_status, rate)),
        requests_(publisher_, dds::qos_for(dds::TopicKind::safety_request, rate)) {}

  // Takes what arrived; true if a new SafetyState was taken.
  bool poll() {
    bool fresh = false;
    if (states_.take_latest(state_).count > 0) {
      latest_ = snapshot_of(*state_);
      fresh = true;
    }
    for (;;) {
      const dds::TakeResult r = statuses_.take_all(status_batch_);
      for (std::size_t k = 0; k < r.count; ++k) {
        const cdpr_ServiceStatus& st = *status_batch_[k];
        if (st.name != nullptr && std::string(st.name) == "safety" && st.message != nullptr) {
          safety_message_ = st.message;
        }
      }
      if (r.count < status_batch_.size()) break;
    }
    return fresh;
  }
  bool wait_for_state(Clock::time_point deadline) {
    while (Clock::now() < deadline) {
      poll();
      if (latest_.have) return true;
      (void)states_.wait_for_data(std::chrono::milliseconds(20));
    }
    return latest_.have;
  }
  bool wait_for_safety(Clock::time_point deadline) const {
    const auto left = deadline - Clock::now();
    return requests_.wait_for_readers(1, std::chrono::duration_cast<std::chrono::nanoseconds>(left));
  }
  void send(std::uint64_t id, cdpr_SafetyRequestKind kind, const std::string& who, cdpr_StopCategory category,
            const std::string& reason) {
    cdpr_SafetyRequest r{};
    r.request_id = id;
    r.kind = kind;
    r.operator_id = const_cast<char*>(who.c_str());  // dds_write only reads the strings
    r.category = category;
    r.reason = const_cast<char*>(reason.c_str());
    if (requests_.write(r) != dds::WriteResult::ok) throw CommandFailure("writing the SafetyRequest failed", 3);
    (void)requests_.wait_for_acknowledgments(std::chrono::seconds(2));
  }
  [[nodiscard]] const SafetySnapshot& latest() const { return latest_; }
  [[nodiscard]] const std::string& safety_message() const { return safety_message_; }

 private:
  dds::Participant participant_;
  dds::Publisher publisher_;
  dds::Subscriber subscriber_;
  dds::Reader<cdpr_SafetyState> states_;
  dds::Reader<cdpr_ServiceStatus> statuses_;
  dds::Writer<cdpr_SafetyRequest> requests_;
  dds::OwnedSample<cdpr_SafetyState> state_;
  std::array<dds::OwnedSample<cdpr_ServiceStatus>, 8> status_batch_;
  SafetySnapshot latest_;
  std::string safety_message_;
};

void print_state(const SafetySnapshot& s) {
  std::printf("state          %s\n", s.state.c_str());
  std::printf("stop category  %s\n", s.stop_category.c_str());
  std::printf("latched        %s\n", s.latched ? "yes" : "no");
  std::printf("reset allowed  %s\n", s.reset_allowed ? "yes" : "no");
  std::printf("cycle          %llu (seq %llu)\n", static_cast<unsigned long long>(s.cycle),
              static_cast<unsigned long long>(s.seq));
  if (s.causes.empty()) {
    std::printf("causes         none\n");
    return;
  }
  std::printf("causes\n");
  int n = 1;
  for (const auto& c : s.causes) {
    std::printf("  %d. %-15s %-4s %-8s %s\n", n++, c["code"].get<std::string>().c_str(),
                c["category"].get<std::string>().c_str(), c["active"].get<bool>() ? "active" : "cleared",
                c["text"].get<std::string>().c_str());
  }
}

nlohmann::json state_json(const SafetySnapshot& s) {
  return {{"state", s.state},          {"stop_category", s.stop_category}, {"latched", s.latched},
          {"reset_allowed", s.reset_allowed}, {"cycle", s.cycle},         {"seq", s.seq},
          {"causes", s.causes}};
}

void run(Action action, const SafetyCliOptions& o) {
  if (!(o.timeout_ms > 0 && o.timeout_ms <= 600000)) {
    throw CommandFailure("--timeout-ms: " + std::to_string(o.timeout_ms) + ", expected 1 .. 600000", 2);
  }
  cdpr_StopCategory category = cdpr_STOP_CATEGORY_NONE;
  if (action == Action::kEstop && !o.category.empty()) {
    if (o.category == "sto" || o.category == "STO") {
      category = cdpr_STOP_CATEGORY_STO;
    } else if (o.category == "ss1" || o.category == "SS1") {
      category = cdpr_STOP_CATEGORY_SS1;
    } else {
      throw CommandFailure("--category: '" + o.category + "', expected sto or ss1", 2);
    }
  }
  if (action == Action::kReset && o.operator_name.empty()) {
    throw CommandFailure("--operator NAME is required for a reset", 2);
  }
  std::string partition = o.partition;
  double rate = 500.0;
  {
    const CellModel cell = load_cell_argument(resolve_live_cell(o.cell, o.partition, o.domain).cell);
    if (partition.empty()) partition = cell.name;
    rate = cell.control.rate;
  }
  const auto deadline = Clock::now() + std::chrono::milliseconds(o.timeout_ms);
  SafetyClient client(o, partition, rate);
  const bool have_state = client.wait_for_state(deadline);
  if (action == Action::kStatus) {
    if (!have_state) {
      throw CommandFailure("no SafetyState from cdpr-safety within " + std::to_string(o.timeout_ms) +
                               " ms (partition \"" + partition + "\")",
                           3);
    }
    if (o.json) {
      print_json(state_json(client.latest()));
    } else {
      print_state(client.latest());
    }
    return;
  }
  if (!client.wait_for_safety(deadline)) {
    throw CommandFailure("no cdpr-safety reads SafetyRequest in partition \"" + partition + "\" (waited " +
                             std::to_string(o.timeout_ms) + " ms)",
                         3);
  }
  const std::uint64_t baseline = client.latest().have ? client.latest().seq : 0;
  const auto id = static_cast<std::uint64_t>(runtime::monotonic_now_ns()) ^ (static_cast<std::uint64_t>(::getpid()) << 48);
  const std::string who = o.operator_name.empty() && action == Action::kEstop ? std::string("cli") : o.operator_name;
  const std::string kind = action == Action::kEstop ? "EMERGENCY_STOP" : "RESET";
  client.send(id, action == Action::kEstop ? cdpr_SAFETY_REQUEST_EMERGENCY_STOP : cdpr_SAFETY_REQUEST_RESET, who,
              category, o.reason);
  const std::string prefix = "request " + std::to_string(id) + " ";
  std::string answer;
  bool state_after = false;
  while (Clock::now() < deadline) {
    if (client.poll() && client.latest().seq > baseline) state_after = true;
    if (answer.empty() && client.safety_message().rfind(prefix, 0) == 0) answer = client.safety_message();
    if (!answer.empty() && state_after) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (answer.empty()) {
    throw CommandFailure("no answer from cdpr-safety to request " + std::to_string(id) + " within " +
                             std::to_string(o.timeout_ms) + " ms",
                         3);
  }
  // The stop or reset shows in the next states: give them a moment (SS1: STOPPING first).
  const auto settle = std::min(deadline, Clock::now() + std::chrono::milliseconds(200));
  while (Clock::now() < settle) {
    client.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::size_t colon = answer.find(": ", prefix.size());
  const std::string result = colon == std::string::npos ? answer : answer.substr(colon + 2);
  const bool accepted = result.rfind("accepted", 0) == 0;
  if (o.json) {
    nlohmann::json j = state_json(client.latest());
    j["request"] = {{"id", id}, {"kind", kind}, {"operator", who}, {"accepted", accepted}, {"answer", result}};
    print_json(j);
  } else {
    std::printf("%s %s\n", kind.c_str(), result.c_str());
    print_state(client.latest());
  }
  if (!accepted) throw CommandFailure(kind + " " + result, 1);
}

void add_common(CLI::App& sub, SafetyCliOptions& o) {
  sub.add_option("--cell", o.cell, kLiveCellHelp);
  sub.add_option("--domain", o.domain, "DDS domain id (default: CDPR_DOMAIN, else 0)");
  sub.add_option("--partition", o.partition, "DDS partition (default: the cell name)");
  sub.add_option("--timeout-ms", o.timeout_ms, "[ms] longest wait for cdpr-safety (default 5000)");
  sub.add_flag("--json", o.json, "one JSON object");
}

void setup(CLI::App& cmd) {
  static SafetyCliOptions options;
  cmd.require_subcommand(1);
  CLI::App* estop = cmd.add_subcommand("estop", "Emergency stop (category of the cell's operator stop by default)");
  add_common(*estop, options);
  estop->add_option("--category", options.category, "sto|ss1 (default: the cell's operator stop)");
  estop->add_option("--reason", options.reason, "free text for the log");
  estop->add_option("--operator", options.operator_name, "operator name (default cli)");
  estop->callback([] { run(Action::kEstop, options); });
  CLI::App* reset = cmd.add_subcommand("reset", "Reset the latched stop (refused while a cause is present)");
  add_common(*reset, options);
  reset->add_option("--operator", options.operator_name, "operator name (mandatory)");
  reset->callback([] { run(Action::kReset, options); });
  CLI::App* status = cmd.add_subcommand("status", "Print the SafetyState and its causes");
  add_common(*status, options);
  status->callback([] { run(Action::kStatus, options); });
}

const CommandRegistration registration{"safety", "Operator requests to cdpr-safety (estop, reset, status)", &setup};

}  // namespace
}  // namespace cdpr::tools
