#pragma once
// McapWriter: a small MCAP writer (MCAP specification, major version 0) with zstd or lz4 chunk
// compression.
//
// File layout written:
//   Magic Header  [Schema|Channel|Message|Attachment|Metadata]* or
//                 [Chunk MessageIndex* | Attachment | Metadata]*  DataEnd
//   Summary: Schema* Channel* Statistics ChunkIndex* AttachmentIndex* MetadataIndex*
//   SummaryOffset (one per group of the summary)  Footer  Magic
// With chunking (Options::chunk_size > 0) Schema, Channel and Message records go into Chunk
// records of about chunk_size uncompressed bytes, compressed with Options::compression (zstd by
// default, "lz4" = the LZ4 frame format, as the MCAP specification names them), each followed by
// one MessageIndex per channel; the summary holds a ChunkIndex per chunk, so indexed readers
// (@mcap/core McapIndexedReader, Foxglove) can seek. A chunk that does not shrink is stored
// uncompressed (compression ""), so a chunk never takes more room than its records. Without
// chunking the records are written directly into the data section (streaming readers only need
// that). Attachments (a file with its media type) and Metadata records (a named string map) are
// written between chunks, indexed in the summary. CRCs (data section, chunks over the
// uncompressed records, attachments, summary) are computed unless Options::compute_crcs is false,
// then written as 0 ("not computed", allowed by the spec).
//
//   McapWriter writer;
//   writer.open("run.mcap", {});
//   const auto schema = writer.add_schema("cdpr.recording.DriveState", "protobuf", fds_bytes);
//   const auto channel = writer.add_channel(schema, "DriveState", "protobuf");
//   writer.write({.channel_id = channel, .sequence = 0, .log_time = t, .publish_time = s, .data = bytes});
//   writer.close();
//
// Errors (open, write failures, unknown ids) throw std::runtime_error / std::invalid_argument with
// the path or the id. Not thread-safe. Memory: one chunk buffer and its compressed copy (reserved
// at open) plus the
// message index of the open chunk; nothing grows with the file length except the chunk index list.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/mcap/mcap_format.hpp"

namespace cdpr::mcap {

enum class Compression : std::uint8_t { none, zstd, lz4 };

// The MCAP name of a compression ("", "zstd", "lz4").
[[nodiscard]] std::string_view compression_name(Compression compression) noexcept;
// The compression of a name ("none" or "" , "zstd", "lz4"); throws std::invalid_argument naming
// the value and the allowed names.
[[nodiscard]] Compression parse_compression(std::string_view name);

struct WriterOptions {
  std::string profile{};                       // Header.profile ("" = no profile)
  std::string library{"cdpr-mcap"};            // Header.library
  std::uint64_t chunk_size{1U << 20};          // [bytes] chunk target size (uncompressed); 0 = no chunks
  bool compute_crcs{true};                     // false: every CRC field is written as 0
  Compression compression{Compression::zstd};  // chunk compression (only with chunks)
  int compression_level{0};                    // 0 = the library's default (zstd 3, lz4 fast)
};

struct AttachmentRecord {
  std::string name;                      // e.g. "romp.textproto"
  std::string media_type;                // e.g. "text/plain"
  std::uint64_t log_time{0};             // [ns]
  std::uint64_t create_time{0};          // [ns]
  std::span<const std::uint8_t> data{};
};

struct MessageRecord {
  std::uint16_t channel_id{0};
  std::uint32_t sequence{0};
  std::uint64_t log_time{0};      // [ns] when the message was published / received
  std::uint64_t publish_time{0};  // [ns] the message's own time stamp
  std::span<const std::uint8_t> data{};
};

// Counts of a file (Statistics record).
struct WriterStatistics {
  std::uint64_t message_count{0};
  std::uint16_t schema_count{0};
  std::uint32_t channel_count{0};
  std::uint32_t chunk_count{0};
  std::uint32_t attachment_count{0};
  std::uint32_t metadata_count{0};
  std::uint64_t message_start_time{0};  // [ns] smallest log_time (0 without messages)
  std::uint64_t message_end_time{0};    // [ns] largest log_time
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

class McapWriter {
 public:
  McapWriter() = default;
  ~McapWriter();  // close()s, swallowing errors
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Creates (truncates) `path` and writes the magic and the Header. Throws std::runtime_error.
  void open(const std::filesystem::path& path, WriterOptions options = {});
  [[nodiscard]] bool is_open() const noexcept { return file_ != nullptr; }

  // Registers a schema (ids from 1); the record is written at once. encoding e.g. "protobuf".
  [[nodiscard]] std::uint16_t add_schema(std::string_view name, std::string_view encoding,
                                         std::span<const std::uint8_t> data);
  // Registers a channel (ids from 0) on schema `schema_id` (0 = no schema).
  [[nodiscard]] std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                                          std::string_view message_encoding, const Metadata& metadata = {});

  // Writes one message. Throws std::invalid_argument for an unknown channel.
  void write(const MessageRecord& message);

  // Writes an Attachment record (outside chunks) and indexes it in the summary.
  void add_attachment(const AttachmentRecord& attachment);
  // Writes a Metadata record (outside chunks) and indexes it in the summary.
  void add_metadata(std::string_view name, const Metadata& metadata);

  // Compresses and writes the open chunk now (no-op without chunking or when it is empty), so
  // bytes_written() is exact. For callers that keep files under a size limit.
  void flush_chunk();
  // Uncompressed bytes of the open chunk.
  [[nodiscard]] std::uint64_t open_chunk_bytes() const noexcept { return chunk_.size(); }

  // Writes the open chunk, DataEnd, the summary, the summary offsets and the footer; closes the
  // file. No-op when not open.
  void close();

  // Bytes written to the file so far plus the open chunk uncompressed (an upper bound of the
  // final size without the summary: a chunk never grows by compression).
  [[nodiscard]] std::uint64_t bytes_written() const noexcept { return offset_ + chunk_.size(); }
  // Upper bound of the file size if close() were called now: bytes_written() plus the message
  // indexes of the open chunk, DataEnd, the summary, the summary offsets, the footer and the magic.
  [[nodiscard]] std::uint64_t projected_size() const noexcept;
  [[nodiscard]] const WriterStatistics& statistics() const noexcept { return statistics_; }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  struct SchemaEntry {
    std::uint16_t id;
    std::string name;
    std::string encoding;
    std::vector<std::uint8_t> data;
  };
  struct ChannelEntry {
    std::uint16_t id;
    std::uint16_t schema_id;
    std::string topic;
    std::string message_encoding;
    Metadata metadata;
  };
  struct ChunkIndexEntry {
    std::uint64_t message_start_time;
    std::uint64_t message_end_time;
    std::uint64_t chunk_start_offset;
    std::uint64_t chunk_length;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length;
    std::string compression;  // "" when stored uncompressed
    std::uint64_t compressed_size;
    std::uint64_t uncompressed_size;
  };
  struct AttachmentIndexEntry {
    std::uint64_t offset;
    std::uint64_t length;
    std::uint64_t log_time;
    std::uint64_t create_time;
    std::uint64_t data_size;
    std::string name;
    std::string media_type;
  };
  struct MetadataIndexEntry {
    std::uint64_t offset;
    std::uint64_t length;
    std::string name;
  };
  struct IndexEntry {
    std::uint64_t log_time;
    std::uint64_t offset;  // in the chunk's records
  };

  void emit(std::span<const std::uint8_t> bytes);  // to the file, tracking offset and data CRC
  void emit_record(Opcode opcode, const ByteBuffer& content);
  void append_record(ByteBuffer& target, Opcode opcode, const ByteBuffer& content);
  void schema_content(const SchemaEntry& schema, ByteBuffer& out) const;
  void channel_content(const ChannelEntry& channel, ByteBuffer& out) const;
  // Writes a data-section record: into the open chunk when chunking, else to the file.
  void data_record(Opcode opcode, const ByteBuffer& content);
  // Compresses chunk_ into compressed_; false when the result is not smaller (store it as is).
  bool compress_chunk();

  WriterOptions options_{};
  std::filesystem::path path_;
  std::FILE* file_{nullptr};
  std::uint64_t offset_{0};
  std::uint32_t data_crc_{0};
  std::vector<SchemaEntry> schemas_;
  std::vector<ChannelEntry> channels_;
  WriterStatistics statistics_;
  // Open chunk.
  ByteBuffer chunk_;
  std::uint64_t chunk_start_time_{0};
  std::uint64_t chunk_end_time_{0};
  bool chunk_has_messages_{false};
  std::vector<std::vector<IndexEntry>> chunk_index_;  // per channel id
  std::vector<ChunkIndexEntry> chunk_indexes_;
  std::vector<AttachmentIndexEntry> attachment_indexes_;
  std::vector<MetadataIndexEntry> metadata_indexes_;
  std::uint64_t index_records_bytes_{0};  // AttachmentIndex + MetadataIndex records of the summary
  std::vector<std::uint8_t> compressed_;  // the open chunk compressed
  std::uint64_t summary_records_bytes_{0};  // Schema + Channel records (copied into the summary)
  std::uint64_t pending_index_entries_{0};  // message index entries of the open chunk
  ByteBuffer scratch_;  // record content
  ByteBuffer record_;   // message index records
};

}  // namespace cdpr::mcap
