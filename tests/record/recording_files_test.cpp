// RecordingFiles (rotation, disk budget), the Protobuf schema data and the DDS -> Protobuf
// conversion of cdpr-recorder.
#include <gtest/gtest.h>

#include <google/protobuf/descriptor.pb.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <set>

#include "cdpr/mcap/mcap_reader.hpp"
#include "cdpr/proto/recording.pb.h"
#include "cdpr/recorder/protobuf_schema.hpp"
#include "cdpr/recorder/recorder_service.hpp"
#include "cdpr/recorder/recording_files.hpp"
#include "cdpr/recorder/topic_conversion.hpp"

namespace {

namespace fs = std::filesystem;
using namespace cdpr::recorder;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cdpr_record_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<fs::path> mcap_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

cdpr::recording::DriveState drive_state(std::uint64_t cycle) {
  cdpr_DriveState s{};
  s.cycle = cycle;
  s.stamp_ns = static_cast<std::int64_t>(cycle) * 2'000'000;
  s.period_ns = 2'000'000;
  for (int i = 0; i < 8; ++i) s.q[i] = 0.001 * static_cast<double>(cycle) + i;
  cdpr::recording::DriveState out;
  to_proto(s, out);
  return out;
}

TEST(ProtobufSchema, FileDescriptorSetHoldsRecordingProto) {
  const std::string data = file_descriptor_set(*cdpr::recording::ControlStatus::descriptor());
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(data));
  ASSERT_EQ(set.file_size(), 1);
  EXPECT_EQ(set.file(0).name(), "recording.proto");
  EXPECT_EQ(set.file(0).package(), "cdpr.recording");
  std::set<std::string> names;
  for (const auto& m : set.file(0).message_type()) names.insert(m.name());
  for (const char* expected : {"DriveState", "CableTension", "PlatformSetpoint", "ControlStatus", "PayloadEstimate",
                               "PoseEstimate", "SafetyState", "MotionStatus", "SimTruth", "AuditRecord"}) {
    EXPECT_TRUE(names.count(expected)) << expected;
  }
}

TEST(TopicConversion, ControlStatusAndSafetyStateFieldByField) {
  cdpr_ControlStatus c{};
  c.cycle = 42;
  for (int i = 0; i < 8; ++i) {
    c.e_q[i] = 0.01 * i;
    c.alpha[i] = 0.1 * i;
    c.t_desired[i] = 100.0 + i;
  }
  c.tda_feasible = true;
  c.tda_polygon_area = 1234.5;
  c.lambda[0] = -3.0;
  c.lambda[1] = 4.0;
  c.compute_time_ns = 55'000;
  cdpr::recording::ControlStatus p;
  to_proto(c, p);
  EXPECT_EQ(p.cycle(), 42U);
  ASSERT_EQ(p.e_q_size(), 8);
  EXPECT_DOUBLE_EQ(p.e_q(7), 0.07);
  EXPECT_DOUBLE_EQ(p.alpha(3), 0.30000000000000004);
  EXPECT_DOUBLE_EQ(p.t_desired(5), 105.0);
  ASSERT_EQ(p.lambda_size(), 2);
  EXPECT_DOUBLE_EQ(p.lambda(1), 4.0);
  EXPECT_TRUE(p.tda_feasible());
  EXPECT_EQ(p.compute_time_ns(), 55'000);
  to_proto(c, p);  // reused message: same sizes, not appended
  EXPECT_EQ(p.e_q_size(), 8);

  char text[] = "tension 12.0 N below 20.0 N";
  cdpr_SafetyCause cause{};
  cause.code = cdpr_SAFETY_CAUSE_TENSION_LOW;
  cause.category = cdpr_STOP_CATEGORY_SS1;
  cause.text = text;
  cause.cycle = 40;
  cause.active = true;
  cdpr_SafetyState s{};
  s.seq = 3;
  s.cycle = 41;
  s.state = cdpr_SAFETY_STOPPING;
  s.stop_category = cdpr_STOP_CATEGORY_SS1;
  s.causes._buffer = &cause;
  s.causes._length = 1;
  s.latched = true;
  cdpr::recording::SafetyState q;
  to_proto(s, q);
  EXPECT_EQ(q.state(), cdpr::recording::SAFETY_STOPPING);
  EXPECT_EQ(q.stop_category(), cdpr::recording::STOP_CATEGORY_SS1);
  ASSERT_EQ(q.causes_size(), 1);
  EXPECT_EQ(q.causes(0).code(), cdpr::recording::SAFETY_CAUSE_TENSION_LOW);
  EXPECT_EQ(q.causes(0).text(), text);
  EXPECT_TRUE(q.latched());
  EXPECT_FALSE(q.reset_allowed());
}

TEST(TopicConversion, AuditRecordFieldByField) {
  cdpr_AuditRecord in{};
  in.stamp_ns = 1'798'000'000'123'000'000;
  char time[] = "2026-12-22T12:00:00.123Z";
  char command[] = "safety.reset";
  char answer[] = "refused";
  char reason[] = "safety reset needs the maintainer role";
  char role[] = "operator";
  char name[] = "olga";
  char address[] = "10.0.0.7:53122";
  in.time = time;
  in.command = command;
  in.answer = answer;
  in.reason = reason;
  in.detail = nullptr;  // an empty string may arrive as null
  in.role = role;
  in.name = name;
  in.address = address;
  in.session = 4;
  cdpr::recording::AuditRecord out;
  to_proto(in, out);
  EXPECT_EQ(out.stamp_ns(), in.stamp_ns);
  EXPECT_EQ(out.time(), "2026-12-22T12:00:00.123Z");
  EXPECT_EQ(out.command(), "safety.reset");
  EXPECT_EQ(out.answer(), "refused");
  EXPECT_EQ(out.reason(), "safety reset needs the maintainer role");
  EXPECT_EQ(out.detail(), "");
  EXPECT_EQ(out.role(), "operator");
  EXPECT_EQ(out.name(), "olga");
  EXPECT_EQ(out.address(), "10.0.0.7:53122");
  EXPECT_EQ(out.session(), 4U);
}

TEST(RecordingFiles, RotatesBySizeAndEveryFileIsComplete) {
  const fs::path dir = fresh_dir("size");
  RotationOptions options;
  options.directory = dir;
  options.prefix = "t";
  options.max_file_bytes = 64 * 1024;
  options.writer.chunk_size = 16 * 1024;
  options.writer.compression = cdpr::mcap::Compression::none;  // the byte counts below are uncompressed
  std::uint64_t written = 0;
  {
    RecordingFiles files(options, {{"DriveState", cdpr::recording::DriveState::descriptor(), {}}});
    for (std::uint64_t k = 0; k < 2000; ++k) {
      files.write(0, drive_state(k), 1'000'000'000 + k, k * 2'000'000);
    }
    written = files.messages_written();
    files.close();
    EXPECT_GE(files.files_written().size(), 5U);
  }
  std::uint64_t next_cycle = 0;
  const auto paths = mcap_files(dir);
  for (const auto& path : paths) {
    EXPECT_LE(fs::file_size(path), options.max_file_bytes) << path;
    if (path != paths.back()) {
      EXPECT_GE(fs::file_size(path), options.max_file_bytes * 9 / 10) << path;
    }
    const auto result = cdpr::mcap::McapReader(path).read([&](const cdpr::mcap::MessageView& m) {
      cdpr::recording::DriveState d;
      ASSERT_TRUE(d.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
      EXPECT_EQ(d.cycle(), next_cycle);  // no gap across files
      EXPECT_EQ(m.publish_time, next_cycle * 2'000'000);
      ++next_cycle;
    });
    EXPECT_TRUE(result.complete);
    EXPECT_EQ(result.schemas.begin()->second.name, "cdpr.recording.DriveState");
  }
  EXPECT_EQ(next_cycle, written);
  EXPECT_EQ(written, 2000U);
}

// zstd chunks (the default): files still fill up to the size limit (the open chunk is compressed
// early when the file nears it) and never pass it.
TEST(RecordingFiles, CompressedFilesFillUpToTheSizeLimit) {
  const fs::path dir = fresh_dir("size-zstd");
  RotationOptions options;
  options.directory = dir;
  options.prefix = "t";
  options.max_file_bytes = 64 * 1024;
  options.writer.chunk_size = 16 * 1024;
  std::uint64_t written = 0;
  {
    RecordingFiles files(options, {{"DriveState", cdpr::recording::DriveState::descriptor(), {}}});
    for (std::uint64_t k = 0; k < 8000; ++k) {
      files.write(0, drive_state(k), 1'000'000'000 + k, k * 2'000'000);
    }
    written = files.messages_written();
    files.close();
    EXPECT_GE(files.files_written().size(), 4U);
  }
  std::uint64_t next_cycle = 0;
  const auto paths = mcap_files(dir);
  for (const auto& path : paths) {
    EXPECT_LE(fs::file_size(path), options.max_file_bytes) << path;
    if (path != paths.back()) {
      EXPECT_GE(fs::file_size(path), options.max_file_bytes * 9 / 10) << path;
    }
    const auto result = cdpr::mcap::McapReader(path).read([&](const cdpr::mcap::MessageView& m) {
      cdpr::recording::DriveState d;
      ASSERT_TRUE(d.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
      EXPECT_EQ(d.cycle(), next_cycle);  // no gap across files
      EXPECT_EQ(m.publish_time, next_cycle * 2'000'000);
      ++next_cycle;
    });
    EXPECT_TRUE(result.complete);
    EXPECT_GE(result.chunk_compressions.count("zstd"), 1U) << path;
    EXPECT_EQ(result.schemas.begin()->second.name, "cdpr.recording.DriveState");
  }
  EXPECT_EQ(next_cycle, written);
  EXPECT_EQ(written, 8000U);
}

TEST(RecordingFiles, RotatesByDriveTimeAndKeepsTheBudget) {
  const fs::path dir = fresh_dir("time");
  // An older session's file with the same prefix is the first to go.
  const fs::path old_file = dir / "t-20000101T000000Z-0001.mcap";
  std::ofstream(old_file) << std::string(30 * 1024, 'x');
  const fs::path other = dir / "other-20000101T000000Z-0001.mcap";
  std::ofstream(other) << std::string(10, 'x');
  RotationOptions options;
  options.directory = dir;
  options.prefix = "t";
  options.max_file_ns = 1'000'000'000;  // 1 s of drive time = 500 cycles
  options.max_file_bytes = 400 * 1024;
  options.max_total_bytes = 1000 * 1024;
  options.writer.compression = cdpr::mcap::Compression::none;  // the budget below counts uncompressed files
  RecordingFiles files(options, {{"DriveState", cdpr::recording::DriveState::descriptor(), {}}});
  for (std::uint64_t k = 0; k < 5000; ++k) files.write(0, drive_state(k), k, k * 2'000'000);
  files.close();
  EXPECT_EQ(files.files_written().size(), 10U);  // 10 s of drive time
  ASSERT_FALSE(files.files_deleted().empty());
  EXPECT_EQ(files.files_deleted().front(), old_file);
  EXPECT_TRUE(fs::exists(other));  // another prefix is not ours
  std::uint64_t total = 0;
  for (const auto& path : mcap_files(dir)) {
    if (path.filename().string().rfind("t-", 0) == 0) total += fs::file_size(path);
  }
  EXPECT_LE(total, options.max_total_bytes);
  // The newest files are kept: the last one ends with the last cycle.
  const auto last = files.files_written().back();
  ASSERT_TRUE(fs::exists(last));
  std::uint64_t last_cycle = 0;
  (void)cdpr::mcap::McapReader(last).read([&](const cdpr::mcap::MessageView& m) {
    cdpr::recording::DriveState d;
    ASSERT_TRUE(d.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
    last_cycle = d.cycle();
  });
  EXPECT_EQ(last_cycle, 4999U);
}

TEST(RecorderOptions, BadFlagsNameTheOptionAndValue) {
  RecorderOptions options;
  options.topics = "DriveState,Nope";
  try {
    validate_options(options);
    FAIL() << "accepted an unknown topic";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--topics: unknown topic 'Nope'"), std::string::npos) << e.what();
  }
  options = {};
  options.max_total_mb = 100;
  options.max_file_mb = 80;
  EXPECT_THROW(validate_options(options), std::invalid_argument);
  options.max_file_mb = -1;
  EXPECT_THROW(validate_options(options), std::invalid_argument);
  options = {};
  EXPECT_NO_THROW(validate_options(options));
  EXPECT_EQ(parse_topics(kDefaultTopics).size(), 10U);
  const auto rotation = rotation_options(options, "romp");
  EXPECT_EQ(rotation.prefix, "cdpr-romp");
  EXPECT_EQ(rotation.max_file_bytes, 256ULL << 20);
  EXPECT_EQ(rotation.writer.compression, cdpr::mcap::Compression::zstd);  // the default
  options.compression = "lz4";
  EXPECT_EQ(rotation_options(options, "romp").writer.compression, cdpr::mcap::Compression::lz4);
  options.compression = "gzip";
  try {
    validate_options(options);
    FAIL() << "accepted --compression gzip";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--compression: 'gzip'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(channel_topic("DriveState"), "/DriveState");
}

// Every rotated file carries the attachment and the metadata records, and its chunks are zstd
// compressed (the default).
TEST(RecordingFiles, EveryFileCarriesTheAttachmentAndTheMetadata) {
  const fs::path dir = fresh_dir("extras");
  RotationOptions options;
  options.directory = dir;
  options.prefix = "t";
  options.max_file_ns = 1'000'000'000;
  options.writer.chunk_size = 16 * 1024;
  FileExtras extras;
  extras.attachments.push_back({"romp.textproto", "text/plain", "name: \"romp\"\n", 7});
  extras.metadata.push_back({"cdpr.run", {{"cell", "romp"}, {"partition", "p"}}});
  {
    RecordingFiles files(options, {{"/DriveState", cdpr::recording::DriveState::descriptor(), {}}}, extras);
    for (std::uint64_t k = 0; k < 1500; ++k) files.write(0, drive_state(k), k, k * 2'000'000);
    files.close();
    EXPECT_EQ(files.files_written().size(), 3U);
  }
  for (const auto& path : mcap_files(dir)) {
    const auto result = cdpr::mcap::McapReader(path).read({});
    EXPECT_TRUE(result.complete);
    EXPECT_EQ(result.channels.begin()->second.topic, "/DriveState");
    ASSERT_EQ(result.attachments.size(), 1U) << path;
    EXPECT_EQ(result.attachments[0].name, "romp.textproto");
    EXPECT_EQ(std::string(result.attachments[0].data.begin(), result.attachments[0].data.end()), "name: \"romp\"\n");
    ASSERT_EQ(result.metadata.size(), 1U) << path;
    EXPECT_EQ(result.metadata[0].metadata.at("partition"), "p");
    ASSERT_TRUE(result.chunk_compressions.contains("zstd")) << path;
    EXPECT_GE(result.chunk_compressions.at("zstd"), 1U) << path;
  }
}

}  // namespace
