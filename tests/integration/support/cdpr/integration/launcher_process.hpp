#pragma once
// The launcher behind deploy/run (services/launcher: cdpr-launch) as a child of a test, in the
// test's DDS domain and partition, and the process helpers the launcher and fault tests share.
//
//   TestEnvironment env("romp");
//   ProcessGroup group(env.group_options());
//   group.start(launcher_process(env, {"--lockstep", "--headless", "--restart-services"}));
//   ASSERT_TRUE(group.wait_ready({"launcher"}, 120s));   // READY once every service is

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cdpr/integration/test_environment.hpp"

namespace cdpr::integration {

[[nodiscard]] std::filesystem::path launcher_executable();  // <binary dir>/services/launcher/cdpr-launch

// cdpr-launch <cell file> --domain N --partition P `arguments`, named "launcher" (its ServiceStatus).
[[nodiscard]] launch::ProcessSpec launcher_process(const TestEnvironment& env, const std::vector<std::string>& arguments);

// The exit code of a wait status (128 + signal when killed), -1 when none.
[[nodiscard]] int exit_code(const std::optional<int>& wait_status);

// The whole text of a file ("" when missing).
[[nodiscard]] std::string read_text(const std::filesystem::path& path);

// pids of the processes whose command line contains `needle` (e.g. the test's unique partition),
// this process excepted.
[[nodiscard]] std::vector<int> processes_mentioning(const std::string& needle);

// pid of the process whose command line contains both `executable` and `needle`, -1 if none.
[[nodiscard]] int find_process(const std::string& executable, const std::string& needle);

}  // namespace cdpr::integration
