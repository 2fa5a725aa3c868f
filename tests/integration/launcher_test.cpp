// deploy/run's launcher (cdpr-launch) as a real process: it starts every service of the cell,
// runs a program in lockstep, writes the report with the keys docs/running.md documents, and stops
// everything; a rejected program and a bad cell file end the run with their errors and exit codes;
// Ctrl-C (SIGINT) stops an interactive run cleanly with no process left behind.

#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <thread>
#include <nlohmann/json.hpp>

#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(Launcher, RunsAProgramInLockstepAndWritesTheReport) {
  TestEnvironment env("romp");
  TestSummary summary;
  const fs::path run_dir = env.log_directory() / "run";
  const fs::path report_path = run_dir / "report.json";
  launch::ProcessGroup group(env.group_options());
  const fs::path program = source_dir() / "tests" / "data" / "gcode" / "golden" / "square_g61.ngc";
  group.start(launcher_process(env, {"--lockstep", "--headless", "--program", program.string(),
                                     "--run-dir", run_dir.string(), "--report", report_path.string()}));
  const auto status = group.wait_exit("launcher", 400s);
  ASSERT_TRUE(status.has_value()) << "the launcher did not finish within 400 s";
  EXPECT_EQ(exit_code(status), 0) << group.stderr_tail("launcher", 40);
  ASSERT_TRUE(fs::exists(report_path)) << group.stderr_tail("launcher", 40);
  const nlohmann::json report = nlohmann::json::parse(read_text(report_path));
  summary["report"] = report;

  EXPECT_TRUE(report["completed"].get<bool>());
  EXPECT_EQ(report["joint_error_deg"]["rms"].size(), 8u);
  EXPECT_EQ(report["joint_error_deg"]["max"].size(), 8u);
  EXPECT_GT(report["joint_error_deg"]["samples"].get<int>(), 1000);
  for (const char* key : {"mean", "rms", "max"}) EXPECT_EQ(report["cartesian_error_m"][key].size(), 3u) << key;
  EXPECT_GT(report["cartesian_error_m"]["samples"].get<int>(), 1000);
  EXPECT_EQ(report["tension_n"]["min"].size(), 8u);
  EXPECT_EQ(report["tension_n"]["max"].size(), 8u);
  EXPECT_FALSE(report["tension_n"]["any_slack"].get<bool>());
  for (const char* key : {"truth_kg", "mean_kg", "std_kg", "center_of_mass_mean"}) {
    EXPECT_TRUE(report["payload"].contains(key)) << key;
  }
  EXPECT_TRUE(report["safety_events"].is_array());
  for (const char* key : {"p50", "p99", "max"}) EXPECT_GT(report["compute_time_us"][key].get<double>(), 0.0) << key;
  EXPECT_GT(report["realtime_factor"].get<double>(), 0.0);
  EXPECT_EQ(report["program_runs"].get<int>(), 1);
  // Every service's own figures (ServiceStatus): one process each, every drive cycle processed.
  for (const char* name : {"sim", "control", "trajectory", "estimation", "safety"}) {
    ASSERT_TRUE(report["services"].contains(name)) << name;
    const nlohmann::json& service = report["services"][name];
    EXPECT_EQ(service["starts"].get<int>(), 1) << name;
    EXPECT_GT(service["cycles"].get<std::uint64_t>(), 1000u) << name;
  }
  // The square is followed. ROMP's default PC3 holds the encoders' home reference: the platform
  // sinks by the cable stretch under its weight (about 26 mm, the effect PCE removes), so z is
  // allowed more than x and y.
  EXPECT_LT(report["cartesian_error_m"]["max"][0].get<double>(), 0.02);
  EXPECT_LT(report["cartesian_error_m"]["max"][1].get<double>(), 0.02);
  EXPECT_LT(report["cartesian_error_m"]["max"][2].get<double>(), 0.05);
  // Every service's log is in the run directory, and no process of the run is left.
  for (const char* service : {"sim", "safety", "estimation", "control", "trajectory"}) {
    EXPECT_TRUE(fs::exists(run_dir / (std::string(service) + ".stderr.log"))) << service;
  }
  EXPECT_TRUE(processes_mentioning(env.partition()).empty());
}

TEST(Launcher, ARejectedProgramEndsTheRunWithItsError) {
  TestEnvironment env("romp");
  const fs::path run_dir = env.log_directory() / "run";
  launch::ProcessGroup group(env.group_options());
  const fs::path bad = source_dir() / "tests" / "data" / "gcode" / "bad" / "unknown_word.ngc";
  group.start(launcher_process(env, {"--lockstep", "--headless", "--program", bad.string(), "--run-dir", run_dir.string()}));
  const auto status = group.wait_exit("launcher", 300s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 4);
  const std::string err = read_text(group.info("launcher").stderr_log);
  EXPECT_NE(err.find("unknown_word.ngc:2:15"), std::string::npos) << err;
  EXPECT_TRUE(processes_mentioning(env.partition()).empty());
}

TEST(Launcher, BadCellFileAndBadOptionsAreRefusedBeforeAnythingStarts) {
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  launch::ProcessSpec spec = launcher_process(env, {"--print-plan"});
  spec.arguments[0] = (source_dir() / "tests" / "data" / "cells" / "unknown_field.textproto").string();
  group.start(spec);
  auto status = group.wait_exit("launcher", 60s);
  EXPECT_EQ(exit_code(status), 3);
  EXPECT_FALSE(read_text(group.info("launcher").stderr_log).empty());

  spec = launcher_process(env, {"--architecture", "PC9"});
  spec.name = "launcher-bad-option";
  group.start(spec);
  status = group.wait_exit("launcher-bad-option", 60s);
  EXPECT_EQ(exit_code(status), 2);
  EXPECT_NE(read_text(group.info("launcher-bad-option").stderr_log).find("--architecture 'PC9'"), std::string::npos);

  spec = launcher_process(env, {"--pce-mass", "guess"});
  spec.name = "launcher-bad-pce-mass";
  group.start(spec);
  status = group.wait_exit("launcher-bad-pce-mass", 60s);
  EXPECT_EQ(exit_code(status), 2);
  EXPECT_NE(read_text(group.info("launcher-bad-pce-mass").stderr_log).find("--pce-mass 'guess'"), std::string::npos)
      << read_text(group.info("launcher-bad-pce-mass").stderr_log);

  spec = launcher_process(env, {"--lockstep", "--program", "romp-test-trajectory", "--repeat"});
  spec.name = "launcher-endless-repeat";
  group.start(spec);
  status = group.wait_exit("launcher-endless-repeat", 60s);
  EXPECT_NE(exit_code(status), 0);
  EXPECT_NE(read_text(group.info("launcher-endless-repeat").stderr_log).find("--repeat"), std::string::npos);
}

TEST(Launcher, RepeatStartsTheProgramAgainUntilTheDuration) {
  TestEnvironment env("romp");
  TestSummary summary;
  const fs::path run_dir = env.log_directory() / "run";
  const fs::path report_path = run_dir / "report.json";
  launch::ProcessGroup group(env.group_options());
  const fs::path program = source_dir() / "tests" / "data" / "gcode" / "golden" / "square_g61.ngc";
  group.start(launcher_process(env, {"--lockstep", "--headless", "--program", program.string(), "--repeat",
                                     "--duration", "40", "--run-dir", run_dir.string(), "--report",
                                     report_path.string()}));
  const auto status = group.wait_exit("launcher", 400s);
  ASSERT_TRUE(status.has_value()) << "the launcher did not finish within 400 s";
  EXPECT_EQ(exit_code(status), 0) << group.stderr_tail("launcher", 40);
  ASSERT_TRUE(fs::exists(report_path)) << group.stderr_tail("launcher", 40);
  const nlohmann::json report = nlohmann::json::parse(read_text(report_path));
  summary["program_runs"] = report["program_runs"];
  summary["drive_time_s"] = report["drive_time_s"];
  EXPECT_EQ(report["end_reason"].get<std::string>(), "duration reached");
  EXPECT_TRUE(report["completed"].get<bool>());
  EXPECT_GE(report["program_runs"].get<int>(), 2);
  EXPECT_GE(report["drive_time_s"].get<double>(), 39.0);
  EXPECT_FALSE(report["tension_n"]["any_slack"].get<bool>());
}

TEST(Launcher, PlanListsTheServicesInStartOrder) {
  TestEnvironment env("romp");
  launch::ProcessGroup group(env.group_options());
  group.start(launcher_process(env, {"--print-plan", "--json", "--run-dir", (env.log_directory() / "plan").string()}));
  const auto status = group.wait_exit("launcher", 60s);
  ASSERT_EQ(exit_code(status), 0);
  const nlohmann::json plan = nlohmann::json::parse(read_text(group.info("launcher").stdout_log).substr(
      read_text(group.info("launcher").stdout_log).find('{')));
  std::vector<std::string> names;
  for (const auto& service : plan["services"]) names.push_back(service["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"sim", "safety", "estimation", "control", "trajectory", "gateway"}));
  // Paced by default (deploy/run): the sim follows every service like lockstep, on the wall clock.
  for (const auto& service : plan["services"]) {
    const auto arguments = service["arguments"].get<std::vector<std::string>>();
    const auto has = [&](const std::string& flag, const std::string& value) {
      const auto at = std::find(arguments.begin(), arguments.end(), flag);
      return at != arguments.end() && at + 1 != arguments.end() && *(at + 1) == value;
    };
    if (service["name"] == "sim") {
      EXPECT_TRUE(has("--mode", "paced"));
      EXPECT_TRUE(has("--lockstep-follow", "setpoint,safety,payload"));
    }
    if (service["name"] == "safety") {
      EXPECT_TRUE(has("--heartbeat-cycles", "1"));
    }
  }

  // Lockstep: the sim follows trajectory, safety and estimation; safety publishes every cycle.
  group.start([&] {
    launch::ProcessSpec spec =
        launcher_process(env, {"--print-plan", "--json", "--lockstep", "--sim-start-motors", "rigid", "--run-dir",
                               (env.log_directory() / "plan-lockstep").string()});
    spec.name = "launcher-lockstep";
    return spec;
  }());
  ASSERT_EQ(exit_code(group.wait_exit("launcher-lockstep", 60s)), 0);
  const std::string text = read_text(group.info("launcher-lockstep").stdout_log);
  const nlohmann::json lockstep = nlohmann::json::parse(text.substr(text.find('{')));
  const auto arguments_of = [&](const std::string& name) {
    for (const auto& service : lockstep["services"]) {
      if (service["name"] == name) return service["arguments"].get<std::vector<std::string>>();
    }
    return std::vector<std::string>{};
  };
  const auto sim = arguments_of("sim");
  const auto follow = std::find(sim.begin(), sim.end(), "--lockstep-follow");
  ASSERT_NE(follow, sim.end());
  ASSERT_NE(follow + 1, sim.end());
  EXPECT_EQ(*(follow + 1), "setpoint,safety,payload");
  const auto motors = std::find(sim.begin(), sim.end(), "--start-motors");
  ASSERT_NE(motors, sim.end()) << "--sim-start-motors is the sim's --start-motors";
  ASSERT_NE(motors + 1, sim.end());
  EXPECT_EQ(*(motors + 1), "rigid");
  const auto safety = arguments_of("safety");
  EXPECT_NE(std::find(safety.begin(), safety.end(), "--heartbeat-cycles"), safety.end());
  EXPECT_EQ(std::find(sim.begin(), sim.end(), "--rt-priority"), sim.end()) << "lockstep: no SCHED_FIFO";

  // Realtime with --rt-priority: the loop services under SCHED_FIFO, the sim highest.
  group.start([&] {
    launch::ProcessSpec spec = launcher_process(env, {"--print-plan", "--json", "--realtime", "--rt-priority", "40",
                                                      "--run-dir", (env.log_directory() / "plan-rt").string()});
    spec.name = "launcher-rt";
    return spec;
  }());
  ASSERT_EQ(exit_code(group.wait_exit("launcher-rt", 60s)), 0);
  const std::string rt_text = read_text(group.info("launcher-rt").stdout_log);
  const nlohmann::json rt = nlohmann::json::parse(rt_text.substr(rt_text.find('{')));
  const auto priority_of = [&](const std::string& name) -> std::string {
    for (const auto& service : rt["services"]) {
      if (service["name"] != name) continue;
      const auto arguments = service["arguments"].get<std::vector<std::string>>();
      const auto flag = std::find(arguments.begin(), arguments.end(), "--rt-priority");
      return flag == arguments.end() || flag + 1 == arguments.end() ? "" : *(flag + 1);
    }
    return "missing";
  };
  EXPECT_EQ(priority_of("sim"), "40");
  EXPECT_EQ(priority_of("control"), "39");
  EXPECT_EQ(priority_of("safety"), "38");
  EXPECT_EQ(priority_of("trajectory"), "37");
  EXPECT_EQ(priority_of("estimation"), "37");
  EXPECT_EQ(priority_of("gateway"), "");

  // Control overrides reach cdpr-control: PCE on PC3's payload estimate.
  group.start([&] {
    launch::ProcessSpec spec = launcher_process(env, {"--print-plan", "--json", "--architecture", "PCE", "--pce-mass",
                                                      "estimate", "--run-dir", (env.log_directory() / "plan-pce").string()});
    spec.name = "launcher-pce";
    return spec;
  }());
  ASSERT_EQ(exit_code(group.wait_exit("launcher-pce", 60s)), 0);
  const std::string pce_text = read_text(group.info("launcher-pce").stdout_log);
  const nlohmann::json pce = nlohmann::json::parse(pce_text.substr(pce_text.find('{')));
  std::vector<std::string> control_arguments;
  for (const auto& service : pce["services"]) {
    if (service["name"] == "control") control_arguments = service["arguments"].get<std::vector<std::string>>();
  }
  const auto flag = std::find(control_arguments.begin(), control_arguments.end(), "--pce-mass");
  ASSERT_NE(flag, control_arguments.end());
  ASSERT_NE(flag + 1, control_arguments.end());
  EXPECT_EQ(*(flag + 1), "estimate");
}

TEST(Launcher, AnExperimentEndsOnALostServiceOnlyOnceSafetyHasNamedIt) {
  TestEnvironment env("romp");
  TestSummary summary;
  const fs::path run_dir = env.log_directory() / "run";
  const fs::path report_path = run_dir / "report.json";
  launch::ProcessGroup group(env.group_options());
  group.start(launcher_process(env, {"--lockstep", "--headless", "--program", "romp-test-trajectory", "--run-dir",
                                     run_dir.string(), "--report", report_path.string()}));
  const auto ready = group.wait_ready({"launcher"}, 120s);
  ASSERT_TRUE(ready) << ready.message;
  std::this_thread::sleep_for(3s);  // the program runs
  const int control = find_process("cdpr-control", env.partition());
  ASSERT_GT(control, 0);
  ASSERT_EQ(::kill(control, SIGKILL), 0);
  const auto status = group.wait_exit("launcher", 120s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 1) << group.stderr_tail("launcher", 30);
  ASSERT_TRUE(fs::exists(report_path)) << group.stderr_tail("launcher", 30);
  const nlohmann::json report = nlohmann::json::parse(read_text(report_path));
  summary["end_reason"] = report["end_reason"];
  const std::string end_reason = report["end_reason"].get<std::string>();
  EXPECT_NE(end_reason.find("service control ended (killed by signal 9)"), std::string::npos) << end_reason;
  EXPECT_NE(end_reason.find("safety: The control service"), std::string::npos) << end_reason;
  bool named = false;
  for (const auto& event : report["safety_events"]) {
    if (event["text"].get<std::string>().find("The control service") != std::string::npos) named = true;
  }
  EXPECT_TRUE(named) << report["safety_events"].dump(2);
  EXPECT_FALSE(report["completed"].get<bool>());
  EXPECT_TRUE(processes_mentioning(env.partition()).empty());
}

TEST(Launcher, CtrlCStopsAnInteractiveRunWithNothingLeftBehind) {
  TestEnvironment env("romp");
  const fs::path run_dir = env.log_directory() / "run";
  launch::ProcessGroup group(env.group_options());
  group.start(launcher_process(env, {"--headless", "--run-dir", run_dir.string()}));
  // Interactive: the services come up in real time; the launcher publishes ServiceStatus READY
  // then ACTIVE once they all are.
  const auto ready = group.wait_ready({"launcher"}, 90s);
  ASSERT_TRUE(ready) << ready.message;
  EXPECT_GE(processes_mentioning(env.partition()).size(), 5u);
  // The health probe of compose: healthy for a running service, not for an unknown one.
  const auto probe = [&](const std::string& name, const std::string& service) {
    launch::ProcessSpec spec;
    spec.name = name;
    spec.executable = binary_dir() / "services" / "tools" / "cdpr";
    spec.arguments = {"service-status", service, "--domain", std::to_string(env.domain_id()), "--partition",
                      env.partition(), "--timeout", "5"};
    spec.environment = {"CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string()};
    spec.unset_environment = {"CYCLONEDDS_URI", "CDPR_DOMAIN"};
    group.start(spec);
    return exit_code(group.wait_exit(name, 30s));
  };
  EXPECT_EQ(probe("probe-control", "control"), 0) << group.stderr_tail("probe-control");
  EXPECT_EQ(probe("probe-nobody", "no-such-service"), 1);
  EXPECT_NE(read_text(group.info("probe-nobody").stdout_log).find("no ServiceStatus"), std::string::npos);
  group.kill("launcher", SIGINT);
  const auto status = group.wait_exit("launcher", 60s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(exit_code(status), 0) << group.stderr_tail("launcher", 30);
  EXPECT_TRUE(processes_mentioning(env.partition()).empty());
  EXPECT_TRUE(fs::exists(run_dir / "report.json"));
}

}  // namespace
}  // namespace cdpr::integration
