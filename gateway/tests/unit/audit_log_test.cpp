#include "cdpr/gateway/audit_log.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

namespace cdpr::gateway {
namespace {

namespace fs = std::filesystem;

class AuditLogTest : public ::testing::Test {
protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("cdpr_audit_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }
  static std::vector<std::string> lines(const fs::path& file) {
    std::vector<std::string> out;
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
      out.push_back(line);
    }
    return out;
  }
  fs::path directory_;
};

TEST_F(AuditLogTest, WritesOneJsonObjectPerLineAppendingToWhatIsThere) {
  const auto file = directory_ / "audit.jsonl";
  std::ofstream(file) << "{\"earlier\":true}\n";
  {
    AuditLog log(AuditOptions{file, 1024 * 1024, 2});
    AuditRecord record;
    record.command = "safety.reset";
    record.answer = "refused";
    record.reason = "safety reset needs the maintainer role";
    record.role = "operator";
    record.name = "olga";
    record.address = "10.0.0.7:50000";
    record.session_id = 4;
    log.record(record);
  }
  const auto text = lines(file);
  ASSERT_EQ(text.size(), 2U);
  EXPECT_EQ(text[0], "{\"earlier\":true}");
  const auto line = nlohmann::json::parse(text[1]);
  EXPECT_EQ(line.at("command"), "safety.reset");
  EXPECT_EQ(line.at("answer"), "refused");
  EXPECT_EQ(line.at("name"), "olga");
  EXPECT_EQ(line.at("role"), "operator");
  EXPECT_EQ(line.at("address"), "10.0.0.7:50000");
  EXPECT_EQ(line.at("session"), 4);
  EXPECT_EQ(line.at("time").get<std::string>().size(), 24U); // 2026-01-31T12:00:00.123Z
}

TEST_F(AuditLogTest, RotationKeepsAtMostMaxFilesOfBoundedSize) {
  const auto file = directory_ / "audit.jsonl";
  constexpr std::size_t max_bytes = 4096;
  AuditLog log(AuditOptions{file, max_bytes, 2});
  AuditRecord record;
  record.command = "magnets";
  record.answer = "accepted";
  record.detail = std::string(100, 'x');
  for (int i = 0; i < 200; ++i) { // ~ 200 * 230 B = 46 kB: many rotations
    record.session_id = static_cast<std::uint64_t>(i);
    log.record(record);
  }
  EXPECT_TRUE(fs::exists(file));
  EXPECT_TRUE(fs::exists(directory_ / "audit.jsonl.1"));
  EXPECT_TRUE(fs::exists(directory_ / "audit.jsonl.2"));
  EXPECT_FALSE(fs::exists(directory_ / "audit.jsonl.3"));
  for (const auto* name : {"audit.jsonl", "audit.jsonl.1", "audit.jsonl.2"}) {
    EXPECT_LE(fs::file_size(directory_ / name), max_bytes) << name;
  }
  // The newest line is the last of the current file, and the lines run on across the rotation.
  const auto current = lines(file);
  ASSERT_FALSE(current.empty());
  EXPECT_EQ(nlohmann::json::parse(current.back()).at("session"), 199);
  const auto previous = lines(directory_ / "audit.jsonl.1");
  ASSERT_FALSE(previous.empty());
  EXPECT_EQ(nlohmann::json::parse(previous.back()).at("session").get<int>() + 1,
            nlohmann::json::parse(current.front()).at("session").get<int>());
  struct stat status {};
  ASSERT_EQ(::stat(file.c_str(), &status), 0);
  EXPECT_EQ(status.st_mode & 0777, 0600U);
}

TEST(AuditCommandName, NamesEveryCommandKind) {
  hmi::ProgramCommand program;
  program.set_action(hmi::PROGRAM_ACTION_MOVE_TO);
  EXPECT_EQ(audit_command_name(program), "program.move_to");
  hmi::SafetyCommand safety;
  safety.set_action(hmi::SAFETY_ACTION_ESTOP);
  EXPECT_EQ(audit_command_name(safety), "safety.estop");
  hmi::IoCommand io;
  io.set_action(hmi::IO_ACTION_TOOL_AXIS);
  EXPECT_EQ(audit_command_name(io), "io.tool_axis");
  hmi::CalibrationCommand calibration;
  calibration.set_action(hmi::CALIBRATION_ACTION_START);
  EXPECT_EQ(audit_command_name(calibration), "calibration.start");
  EXPECT_EQ(audit_command_name(hmi::MagnetCommand{}), "magnets");
}

TEST_F(AuditLogTest, ForwardsEveryRecordStampedWithTheTimeOfItsLineInFileOrder) {
  const auto file = directory_ / "audit.jsonl";
  std::vector<AuditRecord> forwarded;
  {
    AuditLog log(AuditOptions{file, 1024 * 1024, 2}, [&](const AuditRecord& record) { forwarded.push_back(record); });
    for (const char* command : {"login", "websocket.connect", "safety.estop"}) {
      AuditRecord record;
      record.command = command;
      record.answer = "accepted";
      record.name = "olga";
      log.record(record);
    }
  }
  const auto text = lines(file);
  ASSERT_EQ(text.size(), 3U);
  ASSERT_EQ(forwarded.size(), 3U);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto line = nlohmann::json::parse(text[i]);
    EXPECT_EQ(forwarded[i].command, line.at("command")) << i;
    EXPECT_EQ(forwarded[i].time, line.at("time")) << i;
    EXPECT_EQ(forwarded[i].name, "olga");
    // stamp_ns is the instant of `time` (which has milliseconds).
    const std::chrono::nanoseconds stamp(forwarded[i].stamp_ns);
    const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(stamp);
    EXPECT_EQ(utc_timestamp(std::chrono::system_clock::time_point(
                  std::chrono::duration_cast<std::chrono::system_clock::duration>(stamp))),
              forwarded[i].time);
    EXPECT_GT(seconds.count(), 1'700'000'000) << "wall clock since the Unix epoch";
  }
}

} // namespace
} // namespace cdpr::gateway
