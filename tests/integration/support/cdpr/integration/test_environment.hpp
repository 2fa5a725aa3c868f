#pragma once
// The environment of one integration test: its own DDS domain and partition, the log folder of its
// child processes, the paths of the services and cells, and ProcessSpecs for the services.
//
// Tests run in parallel (ctest -j): every test process picks a domain id from a hash of the test
// name and its pid (1..232; CDPR_TEST_DOMAIN overrides) and a partition "<cell>-<Suite>-<Test>-<pid>",
// so two tests never see each other's samples even when their domain ids collide.
//
//   TestEnvironment env("romp");
//   ProcessGroup group(env.group_options());
//   group.start(sim_process(env, {.mode = "lockstep"}));
//   group.start(env.service("control", {"--mode", "pc3"}));      // any services/<name>/cdpr-<name>
//   ASSERT_TRUE(group.wait_ready({"sim", "control"}, kReadyTimeout));

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/runtime/dds/domain_config.hpp"
#include "cdpr/runtime/launch/process_group.hpp"

namespace cdpr::integration {

namespace launch = runtime::launch;
namespace dds = runtime::dds;

// Upper bounds of the waits of the harness (a loaded 2-core machine builds while tests run).
inline constexpr std::chrono::seconds kReadyTimeout{30};      // process start to READY
inline constexpr std::chrono::seconds kDiscoveryTimeout{15};  // DDS matching on loopback

[[nodiscard]] std::filesystem::path source_dir();
[[nodiscard]] std::filesystem::path binary_dir();
[[nodiscard]] std::filesystem::path cyclonedds_config();  // deploy/cyclonedds/local.xml
[[nodiscard]] std::filesystem::path cell_file(const std::string& cell);  // deploy/cells/<cell>.textproto
// The executable of service `service` ("sim", "control", ...): $CDPR_<SERVICE>_EXECUTABLE if set,
// else <binary dir>/services/<service>/cdpr-<service>.
[[nodiscard]] std::filesystem::path service_executable(const std::string& service);
[[nodiscard]] std::filesystem::path results_dir();
// Runs `command` in a shell (stderr into stdout); returns its output and sets its exit code (-1
// when it did not exit normally).
[[nodiscard]] std::string run_command(const std::string& command, int& exit_code);  // JSON summaries: <binary>/tests/integration/results

// Domain id in 1..232 from the test name and the pid (FNV-1a).
[[nodiscard]] std::uint32_t domain_id_for(std::string_view test_name, pid_t pid);

class TestEnvironment {
 public:
  // For the running Google Test test (outside a test: "NoTest").
  explicit TestEnvironment(std::string cell = "romp");

  [[nodiscard]] const std::string& cell() const noexcept { return cell_; }
  [[nodiscard]] const std::string& test_name() const noexcept { return test_name_; }  // Suite.Test
  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_.domain_id; }
  [[nodiscard]] const std::string& partition() const noexcept { return partition_; }
  [[nodiscard]] const dds::DomainConfig& domain() const noexcept { return domain_; }
  [[nodiscard]] const std::filesystem::path& log_directory() const noexcept { return log_directory_; }

  // ProcessGroup options: logs in log_directory(), ServiceStatus watched in our domain/partition.
  [[nodiscard]] launch::ProcessGroupOptions group_options() const;

  // The ProcessSpec of a cdpr service: --cell <cell file> --domain N --partition P --log-level info,
  // then `arguments`; environment CDPR_CYCLONEDDS_CONFIG=<local.xml>, CYCLONEDDS_URI unset.
  // The process name (and ServiceStatus name) is `service`.
  [[nodiscard]] launch::ProcessSpec service(const std::string& service, std::vector<std::string> arguments = {}) const;

 private:
  std::string cell_;
  std::string test_name_;
  std::string partition_;
  dds::DomainConfig domain_;
  std::filesystem::path log_directory_;
};

// Command line of cdpr-sim for tests (see services/sim/include/cdpr/sim/sim_options.hpp).
struct SimArguments {
  std::string mode = "lockstep";
  int lockstep_timeout_ms = 100;
  int lockstep_start_timeout_ms = 20000;
  std::string load{};             // --load, empty = none
  std::string start_pose{};       // --start-pose "x,y,z,r,p,y" [m, deg], empty = home
  std::string start_motors{};     // --start-motors elastic|rigid, empty = the sim's default (elastic)
  std::optional<unsigned> seed{};
  bool require_safety = false;
  std::vector<std::string> extra{};  // appended as is
};

[[nodiscard]] launch::ProcessSpec sim_process(const TestEnvironment& environment, const SimArguments& arguments = {});

}  // namespace cdpr::integration
