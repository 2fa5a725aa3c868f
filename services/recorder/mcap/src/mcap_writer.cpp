#include "cdpr/mcap/mcap_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <lz4frame.h>
#include <zstd.h>

#include "cdpr/mcap/crc32.hpp"

namespace cdpr::mcap {

namespace {
constexpr std::size_t kMessageFieldsSize = 2 + 4 + 8 + 8;  // channel_id, sequence, log_time, publish_time
}

std::string_view compression_name(Compression compression) noexcept {
  switch (compression) {
    case Compression::zstd:
      return "zstd";
    case Compression::lz4:
      return "lz4";
    case Compression::none:
      break;
  }
  return "";
}

Compression parse_compression(std::string_view name) {
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  if (name == "none" || name.empty()) return Compression::none;
  throw std::invalid_argument("MCAP compression '" + std::string(name) + "': expected zstd, lz4 or none");
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

void McapWriter::open(const std::filesystem::path& path, WriterOptions options) {
  if (file_ != nullptr) close();
  options_ = std::move(options);
  path_ = path;
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create MCAP file '" + path.string() + "': " + std::strerror(errno));
  }
  offset_ = 0;
  data_crc_ = 0;
  schemas_.clear();
  channels_.clear();
  statistics_ = {};
  chunk_.clear();
  if (options_.chunk_size > 0) {
    const auto reserve = static_cast<std::size_t>(options_.chunk_size) + (64U << 10);
    chunk_.reserve(reserve);
    if (options_.compression != Compression::none) compressed_.reserve(reserve + reserve / 128 + (64U << 10));
  }
  chunk_has_messages_ = false;
  chunk_index_.clear();
  chunk_indexes_.clear();
  attachment_indexes_.clear();
  metadata_indexes_.clear();
  index_records_bytes_ = 0;
  compressed_.clear();
  summary_records_bytes_ = 0;
  pending_index_entries_ = 0;
  emit(kMagic);
  scratch_.clear();
  scratch_.string(options_.profile);
  scratch_.string(options_.library);
  emit_record(Opcode::header, scratch_);
}

void McapWriter::emit(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    throw std::runtime_error("cannot write MCAP file '" + path_.string() + "': " + std::strerror(errno));
  }
  if (options_.compute_crcs) data_crc_ = crc32_update(data_crc_, bytes);
  offset_ += bytes.size();
}

void McapWriter::emit_record(Opcode opcode, const ByteBuffer& content) {
  record_.clear();
  append_record(record_, opcode, content);
  emit(record_.bytes());
}

void McapWriter::append_record(ByteBuffer& target, Opcode opcode, const ByteBuffer& content) {
  target.u8(static_cast<std::uint8_t>(opcode));
  target.u64(content.size());
  target.raw(content.bytes());
}

void McapWriter::schema_content(const SchemaEntry& schema, ByteBuffer& out) const {
  out.clear();
  out.u16(schema.id);
  out.string(schema.name);
  out.string(schema.encoding);
  out.bytes32(schema.data);
}

void McapWriter::channel_content(const ChannelEntry& channel, ByteBuffer& out) const {
  out.clear();
  out.u16(channel.id);
  out.u16(channel.schema_id);
  out.string(channel.topic);
  out.string(channel.message_encoding);
  out.string_map(channel.metadata);
}

void McapWriter::data_record(Opcode opcode, const ByteBuffer& content) {
  if (options_.chunk_size > 0) {
    append_record(chunk_, opcode, content);
  } else {
    emit_record(opcode, content);
  }
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::span<const std::uint8_t> data) {
  if (file_ == nullptr) throw std::logic_error("McapWriter::add_schema: no open file");
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max() - 1U) {
    throw std::length_error("McapWriter::add_schema: too many schemas");
  }
  SchemaEntry entry{static_cast<std::uint16_t>(schemas_.size() + 1), std::string(name), std::string(encoding),
                    std::vector<std::uint8_t>(data.begin(), data.end())};
  schema_content(entry, scratch_);
  data_record(Opcode::schema, scratch_);
  summary_records_bytes_ += kRecordPrefixSize + scratch_.size();
  schemas_.push_back(std::move(entry));
  statistics_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                      std::string_view message_encoding, const Metadata& metadata) {
  if (file_ == nullptr) throw std::logic_error("McapWriter::add_channel: no open file");
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter::add_channel: unknown schema id " + std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("McapWriter::add_channel: too many channels");
  }
  ChannelEntry entry{static_cast<std::uint16_t>(channels_.size()), schema_id, std::string(topic),
                     std::string(message_encoding), metadata};
  channel_content(entry, scratch_);
  data_record(Opcode::channel, scratch_);
  summary_records_bytes_ += kRecordPrefixSize + scratch_.size();
  channels_.push_back(std::move(entry));
  chunk_index_.emplace_back().reserve(4096);
  statistics_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::write(const MessageRecord& message) {
  if (file_ == nullptr) throw std::logic_error("McapWriter::write: no open file");
  if (message.channel_id >= channels_.size()) {
    throw std::invalid_argument("McapWriter::write: unknown channel id " + std::to_string(message.channel_id));
  }
  if (statistics_.message_count == 0) {
    statistics_.message_start_time = message.log_time;
    statistics_.message_end_time = message.log_time;
  } else {
    statistics_.message_start_time = std::min(statistics_.message_start_time, message.log_time);
    statistics_.message_end_time = std::max(statistics_.message_end_time, message.log_time);
  }
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[message.channel_id];

  ByteBuffer& target = options_.chunk_size > 0 ? chunk_ : scratch_;
  if (options_.chunk_size > 0) {
    if (!chunk_has_messages_) {
      chunk_start_time_ = message.log_time;
      chunk_end_time_ = message.log_time;
      chunk_has_messages_ = true;
    } else {
      chunk_start_time_ = std::min(chunk_start_time_, message.log_time);
      chunk_end_time_ = std::max(chunk_end_time_, message.log_time);
    }
    chunk_index_[message.channel_id].push_back({message.log_time, chunk_.size()});
    ++pending_index_entries_;
  } else {
    scratch_.clear();
  }
  target.u8(static_cast<std::uint8_t>(Opcode::message));
  target.u64(kMessageFieldsSize + message.data.size());
  target.u16(message.channel_id);
  target.u32(message.sequence);
  target.u64(message.log_time);
  target.u64(message.publish_time);
  if (options_.chunk_size > 0) {
    target.raw(message.data);
    if (chunk_.size() >= options_.chunk_size) flush_chunk();
  } else {
    emit(scratch_.bytes());
    emit(message.data);
  }
}

bool McapWriter::compress_chunk() {
  const std::span<const std::uint8_t> records = chunk_.bytes();
  switch (options_.compression) {
    case Compression::none:
      return false;
    case Compression::zstd: {
      compressed_.resize(ZSTD_compressBound(records.size()));
      const int level = options_.compression_level != 0 ? options_.compression_level : ZSTD_CLEVEL_DEFAULT;
      const std::size_t n = ZSTD_compress(compressed_.data(), compressed_.size(), records.data(), records.size(), level);
      if (ZSTD_isError(n) != 0U) {
        throw std::runtime_error("MCAP file '" + path_.string() + "': zstd compression failed: " + ZSTD_getErrorName(n));
      }
      compressed_.resize(n);
      break;
    }
    case Compression::lz4: {
      LZ4F_preferences_t preferences{};
      preferences.frameInfo.blockMode = LZ4F_blockIndependent;
      preferences.frameInfo.contentSize = records.size();
      preferences.compressionLevel = options_.compression_level;
      compressed_.resize(LZ4F_compressFrameBound(records.size(), &preferences));
      const std::size_t n =
          LZ4F_compressFrame(compressed_.data(), compressed_.size(), records.data(), records.size(), &preferences);
      if (LZ4F_isError(n) != 0U) {
        throw std::runtime_error("MCAP file '" + path_.string() + "': lz4 compression failed: " + LZ4F_getErrorName(n));
      }
      compressed_.resize(n);
      break;
    }
  }
  return compressed_.size() < records.size();
}

void McapWriter::flush_chunk() {
  if (file_ == nullptr || options_.chunk_size == 0 || chunk_.size() == 0) return;
  ChunkIndexEntry index{};
  index.message_start_time = chunk_has_messages_ ? chunk_start_time_ : 0;
  index.message_end_time = chunk_has_messages_ ? chunk_end_time_ : 0;
  index.chunk_start_offset = offset_;
  const bool compressed = compress_chunk();
  const std::span<const std::uint8_t> stored = compressed ? std::span<const std::uint8_t>(compressed_) : chunk_.bytes();
  index.compression = compressed ? std::string(compression_name(options_.compression)) : std::string();
  index.compressed_size = stored.size();
  index.uncompressed_size = chunk_.size();
  const std::uint32_t crc = options_.compute_crcs ? crc32(chunk_.bytes()) : 0;
  // Chunk: message_start_time, message_end_time, uncompressed_size, uncompressed_crc,
  // compression ("" = none), records (uint64 length + bytes, compressed).
  scratch_.clear();
  scratch_.u64(index.message_start_time);
  scratch_.u64(index.message_end_time);
  scratch_.u64(chunk_.size());
  scratch_.u32(crc);
  scratch_.string(index.compression);
  scratch_.u64(stored.size());
  record_.clear();
  record_.u8(static_cast<std::uint8_t>(Opcode::chunk));
  record_.u64(scratch_.size() + stored.size());
  record_.raw(scratch_.bytes());
  emit(record_.bytes());
  emit(stored);
  index.chunk_length = offset_ - index.chunk_start_offset;

  // One MessageIndex per channel with messages in this chunk, sorted by log time.
  const std::uint64_t index_start = offset_;
  for (std::size_t id = 0; id < chunk_index_.size(); ++id) {
    auto& entries = chunk_index_[id];
    if (entries.empty()) continue;
    std::stable_sort(entries.begin(), entries.end(),
                     [](const IndexEntry& a, const IndexEntry& b) { return a.log_time < b.log_time; });
    index.message_index_offsets[static_cast<std::uint16_t>(id)] = offset_;
    scratch_.clear();
    scratch_.u16(static_cast<std::uint16_t>(id));
    scratch_.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const IndexEntry& e : entries) {
      scratch_.u64(e.log_time);
      scratch_.u64(e.offset);
    }
    emit_record(Opcode::message_index, scratch_);
    entries.clear();
  }
  index.message_index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(index));
  statistics_.chunk_count = static_cast<std::uint32_t>(chunk_indexes_.size());
  chunk_.clear();
  chunk_has_messages_ = false;
  pending_index_entries_ = 0;
}

void McapWriter::add_attachment(const AttachmentRecord& attachment) {
  if (file_ == nullptr) throw std::logic_error("McapWriter::add_attachment: no open file");
  // Attachment: log_time, create_time, name, media_type, data (uint64 length + bytes), crc over
  // every field before it.
  scratch_.clear();
  scratch_.u64(attachment.log_time);
  scratch_.u64(attachment.create_time);
  scratch_.string(attachment.name);
  scratch_.string(attachment.media_type);
  scratch_.u64(attachment.data.size());
  scratch_.raw(attachment.data);
  const std::uint32_t crc = options_.compute_crcs ? crc32(scratch_.bytes()) : 0;
  scratch_.u32(crc);
  const std::uint64_t start = offset_;
  emit_record(Opcode::attachment, scratch_);
  attachment_indexes_.push_back({start, offset_ - start, attachment.log_time, attachment.create_time,
                                 attachment.data.size(), attachment.name, attachment.media_type});
  index_records_bytes_ += kRecordPrefixSize + 8 * 5 + 8 + attachment.name.size() + attachment.media_type.size();
  statistics_.attachment_count = static_cast<std::uint32_t>(attachment_indexes_.size());
}

void McapWriter::add_metadata(std::string_view name, const Metadata& metadata) {
  if (file_ == nullptr) throw std::logic_error("McapWriter::add_metadata: no open file");
  scratch_.clear();
  scratch_.string(name);
  scratch_.string_map(metadata);
  const std::uint64_t start = offset_;
  emit_record(Opcode::metadata, scratch_);
  metadata_indexes_.push_back({start, offset_ - start, std::string(name)});
  index_records_bytes_ += kRecordPrefixSize + 8 * 2 + 4 + name.size();
  statistics_.metadata_count = static_cast<std::uint32_t>(metadata_indexes_.size());
}

std::uint64_t McapWriter::projected_size() const noexcept {
  const std::uint64_t channels = channels_.size();
  std::uint64_t size = bytes_written();
  std::uint64_t chunks = chunk_indexes_.size();
  if (options_.chunk_size > 0) {  // the open chunk, also when still empty
    size += 9 + 8 + 8 + 8 + 4 + 4 + 8;                                        // chunk record fields
    size += pending_index_entries_ * 16 + channels * (kRecordPrefixSize + 6);  // message indexes
    ++chunks;
  }
  size += kRecordPrefixSize + 4;                                    // DataEnd
  size += summary_records_bytes_;                                   // Schema + Channel copies
  size += kRecordPrefixSize + 46 + channels * 10;                   // Statistics
  size += chunks * (kRecordPrefixSize + 8 * 4 + 4 + channels * 10 + 8 + 4 + 4 + 16);  // ChunkIndex
  size += index_records_bytes_;                                     // AttachmentIndex + MetadataIndex
  size += 6 * (kRecordPrefixSize + 17);                             // SummaryOffsets
  size += kRecordPrefixSize + 20 + kMagic.size();                   // Footer + magic
  return size;
}

void McapWriter::close() {
  if (file_ == nullptr) return;
  if (options_.chunk_size > 0) flush_chunk();

  // DataEnd: CRC of everything before it.
  scratch_.clear();
  scratch_.u32(options_.compute_crcs ? data_crc_ : 0);
  emit_record(Opcode::data_end, scratch_);

  // Summary section, built in memory: its CRC runs up to the footer's summary_offset_start.
  const std::uint64_t summary_start = offset_;
  ByteBuffer summary;
  struct Group {
    Opcode opcode;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode opcode, auto&& body) {
    const std::size_t begin = summary.size();
    body();
    if (summary.size() > begin) groups.push_back({opcode, summary_start + begin, summary.size() - begin});
  };
  group(Opcode::schema, [&] {
    for (const auto& s : schemas_) {
      schema_content(s, scratch_);
      append_record(summary, Opcode::schema, scratch_);
    }
  });
  group(Opcode::channel, [&] {
    for (const auto& c : channels_) {
      channel_content(c, scratch_);
      append_record(summary, Opcode::channel, scratch_);
    }
  });
  group(Opcode::statistics, [&] {
    scratch_.clear();
    scratch_.u64(statistics_.message_count);
    scratch_.u16(statistics_.schema_count);
    scratch_.u32(statistics_.channel_count);
    scratch_.u32(statistics_.attachment_count);
    scratch_.u32(statistics_.metadata_count);
    scratch_.u32(statistics_.chunk_count);
    scratch_.u64(statistics_.message_start_time);
    scratch_.u64(statistics_.message_end_time);
    scratch_.u32(static_cast<std::uint32_t>(statistics_.channel_message_counts.size() * 10));
    for (const auto& [id, count] : statistics_.channel_message_counts) {
      scratch_.u16(id);
      scratch_.u64(count);
    }
    append_record(summary, Opcode::statistics, scratch_);
  });
  group(Opcode::chunk_index, [&] {
    for (const auto& c : chunk_indexes_) {
      scratch_.clear();
      scratch_.u64(c.message_start_time);
      scratch_.u64(c.message_end_time);
      scratch_.u64(c.chunk_start_offset);
      scratch_.u64(c.chunk_length);
      scratch_.u32(static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
      for (const auto& [id, offset] : c.message_index_offsets) {
        scratch_.u16(id);
        scratch_.u64(offset);
      }
      scratch_.u64(c.message_index_length);
      scratch_.string(c.compression);
      scratch_.u64(c.compressed_size);
      scratch_.u64(c.uncompressed_size);
      append_record(summary, Opcode::chunk_index, scratch_);
    }
  });
  group(Opcode::attachment_index, [&] {
    for (const auto& a : attachment_indexes_) {
      scratch_.clear();
      scratch_.u64(a.offset);
      scratch_.u64(a.length);
      scratch_.u64(a.log_time);
      scratch_.u64(a.create_time);
      scratch_.u64(a.data_size);
      scratch_.string(a.name);
      scratch_.string(a.media_type);
      append_record(summary, Opcode::attachment_index, scratch_);
    }
  });
  group(Opcode::metadata_index, [&] {
    for (const auto& m : metadata_indexes_) {
      scratch_.clear();
      scratch_.u64(m.offset);
      scratch_.u64(m.length);
      scratch_.string(m.name);
      append_record(summary, Opcode::metadata_index, scratch_);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const Group& g : groups) {
    scratch_.clear();
    scratch_.u8(static_cast<std::uint8_t>(g.opcode));
    scratch_.u64(g.start);
    scratch_.u64(g.length);
    append_record(summary, Opcode::summary_offset, scratch_);
  }
  // Footer: summary_start, summary_offset_start, summary_crc (over the summary, the summary
  // offsets and the footer up to and including summary_offset_start).
  summary.u8(static_cast<std::uint8_t>(Opcode::footer));
  summary.u64(8 + 8 + 4);
  summary.u64(summary_start);
  summary.u64(summary_offset_start);
  const std::uint32_t summary_crc = options_.compute_crcs ? crc32(summary.bytes()) : 0;
  summary.u32(summary_crc);
  summary.raw(kMagic);
  emit(summary.bytes());

  const int flushed = std::fflush(file_);
  const int closed = std::fclose(file_);
  file_ = nullptr;
  if (flushed != 0 || closed != 0) {
    throw std::runtime_error("cannot finish MCAP file '" + path_.string() + "': " + std::strerror(errno));
  }
}

}  // namespace cdpr::mcap
