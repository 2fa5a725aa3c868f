// cdpr-sim (lockstep) + cdpr-control + cdpr-recorder as real processes on ROMP: the recorder gets
// every drive cycle's DriveState (no gap across rotated files), each file is a complete MCAP file
// within the size and drive-time limits, and the disk budget deletes the oldest files.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <optional>
#include <thread>

#include "cdpr/integration/dds_probe.hpp"
#include "cdpr/integration/drive_loop.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/mcap/mcap_reader.hpp"
#include "cdpr/proto/recording.pb.h"
#include "cdpr/test/test_cells.hpp"

namespace cdpr::integration {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(RecorderIntegration, RecordsEveryDriveCycleWithRotationAndBudget) {
  const CellModel& cell = test::cell("romp");
  TestSummary summary;
  TestEnvironment env("romp");
  const fs::path out = env.log_directory() / "recordings";
  fs::remove_all(out);
  launch::ProcessGroup group(env.group_options());
  group.start(sim_process(env, {.mode = "lockstep", .lockstep_timeout_ms = 200}));
  group.start(env.service("recorder", {"--out", out.string(), "--topics", "DriveState,SimTruth,ControlStatus,SafetyState",
                                       "--max-file-s", "0.5", "--max-file-mb", "0.25", "--max-total-mb", "1.0",
                                       "--chunk-kb", "64", "--compression", "none"}));
  auto ready = group.wait_ready({"sim", "recorder"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;
  DdsProbe probe(env);
  {
    // The recorder has matched the sim's DriveState writer before the sim can advance.
    auto drive_reader = probe.reader<cdpr_DriveState>();
    ASSERT_TRUE(drive_reader.wait_for_writers(1, kDiscoveryTimeout));
  }
  group.start(env.service("control", {"--architecture", "PCE", "--known-mass", std::to_string(cell.platform.mass)}));
  ready = group.wait_ready({"control"}, kReadyTimeout);
  ASSERT_TRUE(ready) << ready.message;

  DriveLoop loop(probe);
  ASSERT_TRUE(loop.wait_for_sim(kDiscoveryTimeout, cell.force_sensors.present));
  const LoopResult run = loop.observe(2000, 180s);  // 4 s of drive time
  ASSERT_TRUE(run.reached) << "observed up to cycle " << run.last_cycle;
  const std::uint64_t observed_last = loop.last_state().cycle;
  // Stop control first: the sim stops advancing, the recorder drains and closes its file.
  ASSERT_TRUE(group.stop("control"));
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(group.stop("recorder"));

  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(out)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  std::uint64_t total_bytes = 0;
  std::optional<std::uint64_t> previous;
  std::uint64_t first_cycle = 0;
  std::uint64_t drive_messages = 0;
  std::map<std::string, std::uint64_t> per_topic;
  std::uint64_t gaps = 0;
  for (const auto& path : files) {
    ASSERT_EQ(path.extension(), ".mcap") << path;
    const auto size = fs::file_size(path);
    total_bytes += size;
    EXPECT_LE(size, 256U * 1024U) << path;
    std::uint64_t file_first_stamp = 0;
    std::uint64_t file_last_stamp = 0;
    bool file_first = true;
    const auto result = mcap::McapReader(path).read([&](const mcap::MessageView& m) {
      ++per_topic[m.channel.topic];
      if (m.channel.topic != "/DriveState") return;
      recording::DriveState d;
      ASSERT_TRUE(d.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
      EXPECT_EQ(m.publish_time, static_cast<std::uint64_t>(d.stamp_ns()));
      if (previous) {
        if (d.cycle() != *previous + 1) ++gaps;
      } else {
        first_cycle = d.cycle();
      }
      previous = d.cycle();
      ++drive_messages;
      if (file_first) file_first_stamp = m.publish_time;
      file_first = false;
      file_last_stamp = m.publish_time;
    });
    EXPECT_TRUE(result.complete) << path;
    EXPECT_EQ(result.statistics_message_count, result.message_count) << path;
    EXPECT_EQ(result.channels.size(), 5U);  // the four topics and /log
    EXPECT_EQ(result.channels.begin()->second.metadata.at("cell"), "romp");
    // Every file attaches the cell file and carries the run's parameters.
    ASSERT_EQ(result.attachments.size(), 1U) << path;
    EXPECT_EQ(result.attachments[0].name, "romp.textproto");
    EXPECT_EQ(std::string(result.attachments[0].data.begin(), result.attachments[0].data.end()),
              read_text(cell_file("romp")));
    ASSERT_EQ(result.metadata.size(), 1U) << path;
    EXPECT_EQ(result.metadata[0].name, "cdpr.run");
    EXPECT_EQ(result.metadata[0].metadata.at("compression"), "");
    EXPECT_EQ(result.metadata[0].metadata.at("topics"), "DriveState,SimTruth,ControlStatus,SafetyState");
    EXPECT_LT(file_last_stamp - file_first_stamp, 500'000'000U) << path << ": more than 0.5 s of drive time";
  }
  ASSERT_TRUE(previous.has_value());
  EXPECT_EQ(gaps, 0U) << "DriveState cycles missing in the recording";
  EXPECT_GE(*previous, observed_last) << "recording ends before the last observed cycle";
  EXPECT_LE(total_bytes, 1024U * 1024U) << "disk budget exceeded";
  // The budget deleted the oldest files: the remaining ones do not start at sequence 0001.
  EXPECT_EQ(files.front().filename().string().find("-0001.mcap"), std::string::npos);
  EXPECT_GT(first_cycle, 0U);
  EXPECT_GE(files.size(), 3U);
  EXPECT_GT(per_topic["/SimTruth"], 0U);
  EXPECT_GT(per_topic["/ControlStatus"], 0U);
  summary["files_kept"] = files.size();
  summary["bytes_kept"] = total_bytes;
  summary["first_cycle_kept"] = first_cycle;
  summary["last_cycle"] = *previous;
  summary["drive_state_messages"] = drive_messages;
  summary["gaps"] = gaps;
}

}  // namespace
}  // namespace cdpr::integration
