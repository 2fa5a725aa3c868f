#include "cdpr/launcher/service_plan.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <sstream>

namespace cdpr::launcher {
namespace {

std::string number_text(double value) {
  std::ostringstream text;
  text.precision(10);
  text << value;
  return text.str();
}

void add(std::vector<std::string>& arguments, const std::string& flag, const std::optional<std::string>& value) {
  if (value) {
    arguments.push_back(flag);
    arguments.push_back(*value);
  }
}

void add(std::vector<std::string>& arguments, const std::string& flag, const std::optional<double>& value) {
  if (value) {
    arguments.push_back(flag);
    arguments.push_back(number_text(*value));
  }
}

}  // namespace

PlanPaths container_plan_paths() {
  return {"/etc/cdpr/cell.textproto", "/var/lib/cdpr/run", "/run/secrets/gateway_tokens", "/opt/cdpr/share/cdpr/hmi"};
}

PlanPaths system_plan_paths(const std::filesystem::path& prefix) {
  return {"/etc/cdpr/cell.textproto", "/var/lib/cdpr/run", "/etc/cdpr/gateway.tokens", prefix / "share" / "cdpr" / "hmi"};
}

std::vector<ServiceLaunch> service_plan(const LaunchOptions& options, const PlanPaths& paths,
                                        std::uint32_t domain_id, const std::string& partition) {
  // Realtime pacing with --rt-priority: the loop services under SCHED_FIFO, the drives' clock (the
  // sim) highest, then the loop's answer (control), the supervision, the rest.
  const std::map<std::string, int> rt_offset{{"sim", 0}, {"control", 1}, {"safety", 2}, {"trajectory", 3}, {"estimation", 3}};
  const auto common = [&](const std::string& name) {
    std::vector<std::string> arguments{"--cell",      paths.cell_file.string(), "--domain", std::to_string(domain_id),
                                       "--partition", partition,                "--log-level", options.log_level};
    const auto offset = rt_offset.find(name);
    if (options.pacing == Pacing::realtime && options.rt_priority > 0 && offset != rt_offset.end()) {
      arguments.push_back("--rt-priority");
      arguments.push_back(std::to_string(std::max(1, options.rt_priority - offset->second)));
    }
    if (!options.calibration_file.empty() && name != "gateway" && name != "recorder") {
      arguments.push_back("--calibration");
      arguments.push_back(options.calibration_file);
    }
    return arguments;
  };

  std::vector<ServiceLaunch> plan;

  ServiceLaunch sim{"sim", "cdpr-sim", common("sim")};
  const bool follows = options.pacing != Pacing::realtime;
  const char* mode = options.pacing == Pacing::lockstep ? "lockstep" : options.pacing == Pacing::paced ? "paced" : "realtime";
  sim.arguments.insert(sim.arguments.end(), {"--mode", mode, "--require-safety"});
  if (follows) {
    // Lockstep and paced: the sim also waits for the setpoint, the safety verdict and the payload
    // estimate of each cycle, so a loaded machine slows the run down instead of letting a service
    // lag behind.
    sim.arguments.insert(sim.arguments.end(), {"--lockstep-follow", "setpoint,safety,payload"});
  }
  if (options.home_stops) sim.arguments.push_back("--home-stops");
  if (options.sim_start_motors) {
    sim.arguments.push_back("--start-motors");
    sim.arguments.push_back(*options.sim_start_motors);
  }
  if (!options.load.empty()) {
    sim.arguments.push_back("--load");
    sim.arguments.push_back(options.load);
  }
  plan.push_back(std::move(sim));

  ServiceLaunch safety{"safety", "cdpr-safety", common("safety")};
  // Supervised: every service of the plan (the gateway only when it runs).
  safety.arguments.insert(safety.arguments.end(),
                          {"--services", options.headless ? "drives,control,trajectory,estimation"
                                                          : "drives,control,trajectory,estimation,gateway"});
  if (!options.require_reset) safety.arguments.push_back("--auto-reset-at-start");
  if (follows) safety.arguments.insert(safety.arguments.end(), {"--heartbeat-cycles", "1"});
  plan.push_back(std::move(safety));

  ServiceLaunch estimation{"estimation", "cdpr-estimation", common("estimation")};
  add(estimation.arguments, "--model", options.estimator_model);
  add(estimation.arguments, "--source", options.estimator_source);
  plan.push_back(std::move(estimation));

  ServiceLaunch control{"control", "cdpr-control", common("control")};
  add(control.arguments, "--architecture", options.architecture);
  add(control.arguments, "--controller", options.controller);
  add(control.arguments, "--tda", options.tda);
  add(control.arguments, "--nu", options.nu);
  add(control.arguments, "--known-mass", options.known_mass);
  add(control.arguments, "--pce-mass", options.pce_mass);
  plan.push_back(std::move(control));

  ServiceLaunch trajectory{"trajectory", "cdpr-trajectory", common("trajectory")};
  if (!paths.run_dir.empty()) {
    trajectory.arguments.push_back("--parts-log");
    trajectory.arguments.push_back((paths.run_dir / "parts.jsonl").string());
  }
  plan.push_back(std::move(trajectory));

  if (options.record) {
    ServiceLaunch recorder{"recorder", "cdpr-recorder", common("recorder")};
    recorder.arguments.insert(recorder.arguments.end(),
                              {"--out", (paths.run_dir / "recordings").string(), "--max-file-mb",
                               std::to_string(options.record_max_file_mb), "--max-file-s", "600", "--max-total-mb",
                               std::to_string(options.record_max_total_mb)});
    plan.push_back(std::move(recorder));
  }

  if (!options.headless) {
    ServiceLaunch gateway{"gateway", "cdpr-gateway", common("gateway")};
    if (!options.bind_address.empty()) gateway.arguments.insert(gateway.arguments.end(), {"--bind", options.bind_address});
    gateway.arguments.insert(gateway.arguments.end(), {"--port", std::to_string(options.port)});
    if (options.teleop_lease_timeout_ms) {
      gateway.arguments.insert(gateway.arguments.end(),
                               {"--teleop-lease-timeout-ms", std::to_string(*options.teleop_lease_timeout_ms)});
    }
    if (!paths.hmi_dir.empty()) gateway.arguments.insert(gateway.arguments.end(), {"--hmi-dir", paths.hmi_dir.string()});
    if (!paths.run_dir.empty()) {
      // The HMI's manual calibration (maintainer) writes here; restart with --calibration FILE to use it.
      gateway.arguments.insert(gateway.arguments.end(),
                               {"--calibration-out", (paths.run_dir / "calibration.textproto").string()});
      // Every operator command and refusal, append-only JSON lines (rotated by the gateway).
      gateway.arguments.insert(gateway.arguments.end(), {"--audit-log", (paths.run_dir / "audit.jsonl").string()});
    }
    if (!paths.tokens_file.empty()) {
      gateway.arguments.insert(gateway.arguments.end(), {"--tokens", paths.tokens_file.string()});
    }
    plan.push_back(std::move(gateway));
  }
  return plan;
}

std::string plan_json(const std::vector<ServiceLaunch>& plan) {
  nlohmann::json services = nlohmann::json::array();
  for (const ServiceLaunch& service : plan) {
    services.push_back({{"name", service.name}, {"executable", service.executable}, {"arguments", service.arguments}});
  }
  return nlohmann::json{{"services", services}}.dump(2);
}

}  // namespace cdpr::launcher
