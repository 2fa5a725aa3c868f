#pragma once
// RecordingFiles: the MCAP files of one recording session in a folder, with rotation and a disk
// budget. DDS-free: it receives Protobuf messages with their two time stamps.
//
// Files are named <prefix>-<UTC start yyyymmddTHHMMSSZ>-<sequence 0001...>.mcap, so the lexical
// order is the age order (also across sessions with the same prefix). Each file is a complete
// MCAP file (McapWriter) with one Schema + Channel per recorded topic, the attachments (the cell
// file) and the metadata records (the run's parameters) of FileExtras, all written when the file
// opens, so every file stands on its own.
//
// Rotation: a new file starts before a message that would push the current file past
// max_file_bytes, or whose publish time (drive clock) is max_file_ns or more after the file's
// first message. Budget: after each rotation, the oldest closed files of the folder with the same
// prefix are deleted while their total plus max_file_bytes (the room of the open file) exceeds
// max_total_bytes. So the folder holds at most max_total_bytes (+ the summary of the open file,
// a few kB) at any time.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "cdpr/mcap/mcap_writer.hpp"

namespace cdpr::recorder {

struct RotationOptions {
  std::filesystem::path directory{"recordings"};  // created if missing
  std::string prefix{"cdpr"};                     // file name prefix (the service uses cdpr-<partition>)
  std::uint64_t max_file_bytes{256ULL << 20};     // [bytes] rotate before exceeding; 0 = no limit
  std::int64_t max_file_ns{0};                    // [ns] of drive time per file; 0 = no limit
  std::uint64_t max_total_bytes{0};               // [bytes] folder budget; 0 = no limit
  mcap::WriterOptions writer{};
};

struct ChannelSpec {
  std::string topic;                                  // MCAP channel topic ("/DriveState")
  const google::protobuf::Descriptor* descriptor{};  // its Protobuf message type
  mcap::Metadata metadata{};                          // channel metadata (cell, limits...)
};

// A file attached to every recording file.
struct FileAttachment {
  std::string name;        // e.g. "romp.textproto"
  std::string media_type;  // e.g. "text/plain"
  std::string data;
  std::uint64_t create_time{0};  // [ns] since the Unix epoch (the file's modification time)
};

struct NamedMetadata {
  std::string name;  // e.g. "cdpr.run"
  mcap::Metadata metadata;
};

// What every recording file carries besides its channels.
struct FileExtras {
  std::vector<FileAttachment> attachments;
  std::vector<NamedMetadata> metadata;
};

// Throws std::invalid_argument naming the field: max_total_bytes needs max_file_bytes > 0 and
// max_total_bytes >= 2 * max_file_bytes (one closed file and the open one).
void validate(const RotationOptions& options);

class RecordingFiles {
 public:
  RecordingFiles(RotationOptions options, std::vector<ChannelSpec> channels, FileExtras extras = {});
  ~RecordingFiles();
  RecordingFiles(const RecordingFiles&) = delete;
  RecordingFiles& operator=(const RecordingFiles&) = delete;

  // Serializes `message` (of channels[channel].descriptor) and writes it; opens / rotates files
  // as needed. log_time and publish_time in [ns]. Throws std::runtime_error on I/O errors.
  void write(std::size_t channel, const google::protobuf::Message& message, std::uint64_t log_time,
             std::uint64_t publish_time);
  // Closes the open file (a later write opens a new one).
  void close();

  [[nodiscard]] const std::vector<std::filesystem::path>& files_written() const noexcept { return files_; }
  [[nodiscard]] const std::vector<std::filesystem::path>& files_deleted() const noexcept { return deleted_; }
  [[nodiscard]] std::uint64_t messages_written() const noexcept { return messages_; }
  // Bytes of the closed files plus the open one so far.
  [[nodiscard]] std::uint64_t bytes_written() const noexcept { return closed_bytes_ + writer_.bytes_written(); }

 private:
  void open_next();
  void enforce_budget();

  RotationOptions options_;
  std::vector<ChannelSpec> channels_;
  FileExtras extras_;
  std::vector<std::string> schema_data_;  // FileDescriptorSet per channel
  std::vector<std::uint16_t> channel_ids_;
  std::vector<std::uint32_t> sequences_;
  mcap::McapWriter writer_;
  std::string session_stamp_;
  std::uint32_t file_sequence_{0};
  bool file_has_messages_{false};
  std::uint64_t file_first_publish_time_{0};
  std::string buffer_;
  std::vector<std::filesystem::path> files_;
  std::vector<std::filesystem::path> deleted_;
  std::uint64_t messages_{0};
  std::uint64_t closed_bytes_{0};
};

}  // namespace cdpr::recorder
