// cdpr-launch --record runs a program on ROMP with every service and cdpr-recorder (lockstep,
// headless). The recording it leaves:
//  - holds /log, foxglove.Log: the log lines of the services with their name (the service), level,
//    message and the time of the log call within the run, lines with their file:line among them;
//  - holds every topic the recording layout (deploy/foxglove/cdpr-recording.json) names, with a
//    schema that has every field path of the layout's panels, and the frames of its 3D panel on /tf.

#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/integration/launcher_process.hpp"
#include "cdpr/integration/test_environment.hpp"
#include "cdpr/integration/test_summary.hpp"
#include "cdpr/mcap/mcap_reader.hpp"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"

namespace cdpr::integration {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::uint64_t wall_now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

std::uint64_t stamp_of(const google::protobuf::Timestamp& t) {
  return static_cast<std::uint64_t>(t.seconds()) * 1'000'000'000ULL + static_cast<std::uint64_t>(t.nanos());
}

// A recorded channel: its schema (built from the FileDescriptorSet in the file) and its messages.
struct RecordedTopic {
  std::string schema_name;
  std::unique_ptr<google::protobuf::DescriptorPool> pool;
  const google::protobuf::Descriptor* type = nullptr;
  std::uint64_t messages = 0;
};

// The message paths of a Foxglove layout: plot and state paths, raw-message and log topics, the
// 3D panel's topics ("/CableTension.t[0]", "/SafetyState", "/cell/scene", ...).
std::vector<std::string> layout_paths(const nlohmann::json& layout) {
  std::vector<std::string> paths;
  for (const auto& [id, config] : layout.at("configById").items()) {
    if (config.contains("paths")) {
      for (const auto& p : config.at("paths")) paths.push_back(p.at("value").get<std::string>());
    }
    for (const char* key : {"topicPath", "topicToRender"}) {
      if (config.contains(key)) paths.push_back(config.at(key).get<std::string>());
    }
    if (config.contains("topics")) {
      for (const auto& [topic, settings] : config.at("topics").items()) paths.push_back(topic);
    }
  }
  return paths;
}

// The frames the layout's 3D panel configures ("frame:platform" -> "platform").
std::set<std::string> layout_frames(const nlohmann::json& layout) {
  std::set<std::string> frames;
  for (const auto& [id, config] : layout.at("configById").items()) {
    if (!config.contains("transforms")) continue;
    for (const auto& [key, settings] : config.at("transforms").items()) {
      if (key.starts_with("frame:")) frames.insert(key.substr(6));
    }
  }
  return frames;
}

TEST(RecordedRun, HoldsEveryServicesLogLinesAndEveryTopicOfTheRecordingLayout) {
  TestEnvironment env("romp");
  TestSummary summary;
  const fs::path run_dir = env.log_directory() / "run";
  const fs::path program = source_dir() / "tests" / "data" / "gcode" / "golden" / "square_g61.ngc";
  const std::uint64_t started_ns = wall_now_ns();
  launch::ProcessGroup group(env.group_options());
  group.start(launcher_process(env, {"--lockstep", "--headless", "--record", "--program", program.string(), "--run-dir",
                                     run_dir.string()}));
  const auto status = group.wait_exit("launcher", 400s);
  ASSERT_TRUE(status.has_value()) << "the launcher did not finish within 400 s";
  ASSERT_EQ(exit_code(status), 0) << group.stderr_tail("launcher", 40);
  const std::uint64_t ended_ns = wall_now_ns();

  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(run_dir / "recordings")) {
    if (entry.path().extension() == ".mcap") files.push_back(entry.path());
  }
  ASSERT_FALSE(files.empty()) << "no MCAP file in " << (run_dir / "recordings");

  std::map<std::string, RecordedTopic> topics;
  std::map<std::string, std::uint64_t> lines_per_service;
  std::uint64_t lines_with_location = 0;
  std::uint64_t lines_outside_the_run = 0;
  std::uint64_t lines_log_time_not_stamp = 0;
  std::set<std::string> frames;
  bool program_loaded_line = false;
  for (const auto& path : files) {
    const auto result = mcap::McapReader(path).read([&](const mcap::MessageView& m) {
      RecordedTopic& topic = topics[m.channel.topic];
      ++topic.messages;
      if (!topic.pool && m.schema != nullptr) {
        topic.schema_name = m.schema->name;
        google::protobuf::FileDescriptorSet set;
        ASSERT_TRUE(set.ParseFromArray(m.schema->data.data(), static_cast<int>(m.schema->data.size())))
            << m.channel.topic;
        topic.pool = std::make_unique<google::protobuf::DescriptorPool>();
        for (const auto& file : set.file()) ASSERT_NE(topic.pool->BuildFile(file), nullptr) << file.name();
        topic.type = topic.pool->FindMessageTypeByName(m.schema->name);
      }
      if (m.channel.topic == "/log") {
        ::foxglove::Log line;
        ASSERT_TRUE(line.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
        EXPECT_FALSE(line.name().empty());
        EXPECT_FALSE(line.message().empty()) << line.name();
        EXPECT_NE(line.level(), ::foxglove::Log::UNKNOWN) << line.message();
        ++lines_per_service[line.name()];
        if (!line.file().empty() && line.line() > 0) ++lines_with_location;
        const std::uint64_t stamp = stamp_of(line.timestamp());
        if (stamp + 1'000'000'000ULL < started_ns || stamp > ended_ns) ++lines_outside_the_run;
        if (m.log_time != stamp) ++lines_log_time_not_stamp;
        if (line.name() == "trajectory" && line.level() == ::foxglove::Log::INFO &&
            line.message().find("trajectory: loaded '") == 0) {
          program_loaded_line = true;
        }
      } else if (m.channel.topic == "/tf") {
        ::foxglove::FrameTransforms transforms;
        ASSERT_TRUE(transforms.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
        for (const auto& t : transforms.transforms()) frames.insert(t.child_frame_id());
      }
    });
    EXPECT_TRUE(result.complete) << path;
  }

  // /log: every service's lines as foxglove.Log.
  ASSERT_TRUE(topics.contains("/log")) << "no /log channel in the recording";
  EXPECT_EQ(topics.at("/log").schema_name, "foxglove.Log");
  std::string services;
  for (const auto& [name, count] : lines_per_service) services += " " + name + ":" + std::to_string(count);
  summary["log_lines_per_service"] = lines_per_service;
  EXPECT_TRUE(lines_per_service.contains("trajectory")) << services;
  EXPECT_TRUE(lines_per_service.contains("recorder")) << services;
  EXPECT_GE(lines_per_service.size(), 3U) << services;
  EXPECT_TRUE(program_loaded_line) << "no line \"trajectory: loaded '...'\" of the program run";
  EXPECT_GT(lines_with_location, 0U) << "no line with its file:line (the SPDLOG_* calls of the service runtime)";
  EXPECT_EQ(lines_outside_the_run, 0U);
  EXPECT_EQ(lines_log_time_not_stamp, 0U) << "the message log time is the time of the log call";

  // The recording layout names only what the recording holds.
  const nlohmann::json layout =
      nlohmann::json::parse(read_text(source_dir() / "deploy" / "foxglove" / "cdpr-recording.json"));
  const auto paths = layout_paths(layout);
  EXPECT_GE(paths.size(), 20U);
  const std::regex split(R"(^(/[^.]+)(.*)$)");
  const std::regex indexed(R"(^([A-Za-z_0-9]+)\[[0-9]+\]$)");
  for (const auto& path : paths) {
    std::smatch match;
    ASSERT_TRUE(std::regex_match(path, match, split)) << path;
    const std::string topic_name = match[1];
    const auto found = topics.find(topic_name);
    ASSERT_NE(found, topics.end()) << path << ": " << topic_name << " is not in the recording";
    const RecordedTopic& topic = found->second;
    EXPECT_GT(topic.messages, 0U) << topic_name;
    ASSERT_NE(topic.type, nullptr) << topic_name << ": schema " << topic.schema_name << " not in its own schema data";
    const google::protobuf::Descriptor* type = topic.type;
    std::stringstream rest(match[2].str());
    std::string part;
    while (std::getline(rest, part, '.')) {
      if (part.empty()) continue;
      ASSERT_NE(type, nullptr) << path << ": " << part << " below a scalar";
      std::smatch index;
      const bool has_index = std::regex_match(part, index, indexed);
      const std::string name = has_index ? index[1].str() : part;
      const google::protobuf::FieldDescriptor* field = type->FindFieldByName(name);
      ASSERT_NE(field, nullptr) << path << ": no field " << name << " in " << type->full_name();
      EXPECT_EQ(field->is_repeated(), has_index) << path << ": " << name << " repetition";
      type = field->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE ? field->message_type() : nullptr;
    }
  }
  for (const auto& frame : layout_frames(layout)) {
    EXPECT_TRUE(frames.contains(frame)) << "the layout's frame " << frame << " is not on /tf";
  }
  summary["topics"] = [&] {
    std::map<std::string, std::string> schema_of;
    for (const auto& [name, topic] : topics) schema_of[name] = topic.schema_name;
    return schema_of;
  }();
}

}  // namespace
}  // namespace cdpr::integration
