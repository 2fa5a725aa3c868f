#pragma once
// McapReader: a small streaming MCAP reader: reads the records in file order, enters Chunk records
// (uncompressed, zstd or lz4 frame compressed, as other MCAP writers write them), verifies the
// CRCs that are not 0 (chunks, attachments, data section, summary), collects Attachment and
// Metadata records and hands every Message with its Channel and Schema to a callback. Used by
// `cdpr report` and by the tests.
//
//   McapReader reader("run.mcap");                      // throws McapError on I/O / format errors
//   const ReadResult result = reader.read([&](const MessageView& m) { ... });
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdpr/mcap/mcap_format.hpp"

namespace cdpr::mcap {

class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SchemaInfo {
  std::uint16_t id{0};
  std::string name;
  std::string encoding;
  std::vector<std::uint8_t> data;
};

struct ChannelInfo {
  std::uint16_t id{0};
  std::uint16_t schema_id{0};
  std::string topic;
  std::string message_encoding;
  Metadata metadata;
};

struct MessageView {
  const ChannelInfo& channel;
  const SchemaInfo* schema;  // nullptr for schema id 0
  std::uint32_t sequence;
  std::uint64_t log_time;      // [ns]
  std::uint64_t publish_time;  // [ns]
  std::span<const std::uint8_t> data;
};

struct AttachmentInfo {
  std::string name;
  std::string media_type;
  std::uint64_t log_time{0};     // [ns]
  std::uint64_t create_time{0};  // [ns]
  std::vector<std::uint8_t> data;
};

struct MetadataInfo {
  std::string name;
  Metadata metadata;
};

// What a complete read found.
struct ReadResult {
  std::string profile;
  std::string library;
  std::uint64_t message_count{0};
  std::uint64_t chunk_count{0};
  std::map<std::string, std::uint64_t> chunk_compressions;  // chunks per compression ("" = none)
  std::uint64_t message_index_count{0};
  bool has_data_end{false};
  bool has_summary{false};          // footer with a summary section
  bool has_statistics{false};
  std::uint64_t statistics_message_count{0};  // Statistics.message_count of the summary
  std::map<std::uint16_t, std::uint64_t> statistics_channel_counts;
  std::uint64_t summary_chunk_indexes{0};
  std::map<std::uint16_t, SchemaInfo> schemas;
  std::map<std::uint16_t, ChannelInfo> channels;
  std::vector<AttachmentInfo> attachments;  // in file order
  std::vector<MetadataInfo> metadata;       // in file order
  std::uint64_t summary_attachment_indexes{0};
  std::uint64_t summary_metadata_indexes{0};
  bool complete{false};             // ended with Footer + Magic (false: truncated file, e.g. crash)
};

class McapReader {
 public:
  explicit McapReader(std::filesystem::path path);

  // Reads the whole file. `on_message` may be empty. A file truncated after whole records (a
  // recorder killed mid-file) is read up to the last whole record with complete = false; a CRC
  // mismatch or a malformed record throws McapError naming the offset.
  ReadResult read(const std::function<void(const MessageView&)>& on_message);

 private:
  std::filesystem::path path_;
};

}  // namespace cdpr::mcap
