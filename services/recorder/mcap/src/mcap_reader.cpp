#include "cdpr/mcap/mcap_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <utility>

#include <lz4frame.h>
#include <zstd.h>

#include "cdpr/mcap/crc32.hpp"

namespace cdpr::mcap {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};

// Bounds-checked cursor over one record's content.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> bytes, std::uint64_t base) : bytes_(bytes), base_(base) {}
  [[nodiscard]] std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
  void need(std::size_t n) const {
    if (remaining() < n) {
      throw McapError("MCAP record truncated at offset " + std::to_string(base_ + pos_));
    }
  }
  std::uint8_t u8() {
    need(1);
    return bytes_[pos_++];
  }
  std::uint16_t u16() {
    need(2);
    const auto v = read_u16(bytes_.data() + pos_);
    pos_ += 2;
    return v;
  }
  std::uint32_t u32() {
    need(4);
    const auto v = read_u32(bytes_.data() + pos_);
    pos_ += 4;
    return v;
  }
  std::uint64_t u64() {
    need(8);
    const auto v = read_u64(bytes_.data() + pos_);
    pos_ += 8;
    return v;
  }
  std::span<const std::uint8_t> take(std::size_t n) {
    need(n);
    auto s = bytes_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  std::string string() {
    const auto n = u32();
    const auto s = take(n);
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  Metadata string_map() {
    const auto n = u32();
    Cursor inner(take(n), base_ + pos_ - n);
    Metadata map;
    while (inner.remaining() > 0) {
      auto key = inner.string();
      map[key] = inner.string();
    }
    return map;
  }
  std::span<const std::uint8_t> rest() { return take(remaining()); }

 private:
  std::span<const std::uint8_t> bytes_;
  std::uint64_t base_;
  std::size_t pos_{0};
};

// Decompresses a chunk's records into `out` (uncompressed_size bytes); throws McapError naming the
// chunk's offset and the compression.
void decompress(const std::string& compression, std::span<const std::uint8_t> in, std::uint64_t uncompressed_size,
                std::vector<std::uint8_t>& out, std::uint64_t offset) {
  const std::string where = "MCAP chunk at offset " + std::to_string(offset) + " (" + compression + "): ";
  if (uncompressed_size > (1ULL << 34)) {
    throw McapError(where + "uncompressed_size " + std::to_string(uncompressed_size) + " is implausible");
  }
  out.resize(static_cast<std::size_t>(uncompressed_size));
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n) != 0U) throw McapError(where + ZSTD_getErrorName(n));
    if (n != out.size()) {
      throw McapError(where + "decompressed to " + std::to_string(n) + " bytes, uncompressed_size says " +
                      std::to_string(uncompressed_size));
    }
    return;
  }
  if (compression == "lz4") {
    LZ4F_dctx* context = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION)) != 0U) {
      throw McapError(where + "cannot create an lz4 decompression context");
    }
    std::size_t in_pos = 0;
    std::size_t out_pos = 0;
    std::size_t hint = 1;
    while (hint != 0 && in_pos < in.size()) {
      std::size_t out_size = out.size() - out_pos;
      std::size_t in_size = in.size() - in_pos;
      hint = LZ4F_decompress(context, out.data() + out_pos, &out_size, in.data() + in_pos, &in_size, nullptr);
      if (LZ4F_isError(hint) != 0U) {
        LZ4F_freeDecompressionContext(context);
        throw McapError(where + LZ4F_getErrorName(hint));
      }
      in_pos += in_size;
      out_pos += out_size;
      if (in_size == 0 && out_size == 0) break;  // no progress: output full or input truncated
    }
    LZ4F_freeDecompressionContext(context);
    if (hint != 0 || out_pos != out.size()) {
      throw McapError(where + "decompressed to " + std::to_string(out_pos) + " bytes of " +
                      std::to_string(uncompressed_size) + (hint != 0 ? ", frame incomplete" : ""));
    }
    return;
  }
  throw McapError(where + "unknown compression, expected '', 'zstd' or 'lz4'");
}

class Parser {
 public:
  Parser(ReadResult& result, const std::function<void(const MessageView&)>& on_message)
      : result_(result), on_message_(on_message) {}

  // One data-section record (also those inside chunks).
  void record(Opcode opcode, std::span<const std::uint8_t> content, std::uint64_t offset) {
    Cursor c(content, offset);
    switch (opcode) {
      case Opcode::header:
        result_.profile = c.string();
        result_.library = c.string();
        break;
      case Opcode::schema: {
        SchemaInfo s;
        s.id = c.u16();
        s.name = c.string();
        s.encoding = c.string();
        const auto n = c.u32();
        const auto data = c.take(n);
        s.data.assign(data.begin(), data.end());
        if (s.id != 0) result_.schemas[s.id] = std::move(s);
        break;
      }
      case Opcode::channel: {
        ChannelInfo ch;
        ch.id = c.u16();
        ch.schema_id = c.u16();
        ch.topic = c.string();
        ch.message_encoding = c.string();
        ch.metadata = c.string_map();
        result_.channels[ch.id] = std::move(ch);
        break;
      }
      case Opcode::message: {
        const auto channel_id = c.u16();
        const auto sequence = c.u32();
        const auto log_time = c.u64();
        const auto publish_time = c.u64();
        const auto data = c.rest();
        const auto channel = result_.channels.find(channel_id);
        if (channel == result_.channels.end()) {
          throw McapError("MCAP message at offset " + std::to_string(offset) + " on unknown channel " +
                          std::to_string(channel_id));
        }
        const SchemaInfo* schema = nullptr;
        if (channel->second.schema_id != 0) {
          const auto s = result_.schemas.find(channel->second.schema_id);
          if (s == result_.schemas.end()) {
            throw McapError("MCAP channel " + std::to_string(channel_id) + " refers to unknown schema " +
                            std::to_string(channel->second.schema_id));
          }
          schema = &s->second;
        }
        ++result_.message_count;
        if (on_message_) on_message_(MessageView{channel->second, schema, sequence, log_time, publish_time, data});
        break;
      }
      case Opcode::chunk: {
        c.u64();  // message_start_time
        c.u64();  // message_end_time
        const auto uncompressed_size = c.u64();
        const auto crc = c.u32();
        const auto compression = c.string();
        const auto size = c.u64();
        const auto stored = c.take(size);
        std::span<const std::uint8_t> records = stored;
        if (!compression.empty()) {
          decompress(compression, stored, uncompressed_size, decompressed_, offset);
          records = decompressed_;
        } else if (size != uncompressed_size) {
          throw McapError("MCAP chunk at offset " + std::to_string(offset) + ": records size " + std::to_string(size) +
                          " != uncompressed_size " + std::to_string(uncompressed_size));
        }
        if (crc != 0 && crc32(records) != crc) {
          throw McapError("MCAP chunk at offset " + std::to_string(offset) + ": CRC mismatch");
        }
        ++result_.chunk_compressions[compression];
        ++result_.chunk_count;
        // Offsets inside a chunk count in its uncompressed records.
        const std::uint64_t base = offset + content.size() - size;
        std::size_t pos = 0;
        while (pos < records.size()) {
          if (records.size() - pos < kRecordPrefixSize) throw McapError("MCAP chunk record prefix truncated");
          const auto op = static_cast<Opcode>(records[pos]);
          if (op == Opcode::chunk) throw McapError("MCAP chunk at offset " + std::to_string(offset) + " holds a chunk");
          const auto length = read_u64(records.data() + pos + 1);
          if (length > records.size() - pos - kRecordPrefixSize) throw McapError("MCAP chunk record truncated");
          record(op, records.subspan(pos + kRecordPrefixSize, length), base + pos);
          pos += kRecordPrefixSize + length;
        }
        break;
      }
      case Opcode::message_index:
        ++result_.message_index_count;
        break;
      case Opcode::attachment: {
        AttachmentInfo a;
        a.log_time = c.u64();
        a.create_time = c.u64();
        a.name = c.string();
        a.media_type = c.string();
        const auto n = c.u64();
        const auto data = c.take(static_cast<std::size_t>(n));
        const std::size_t covered = content.size() - c.remaining();
        const auto crc = c.u32();
        if (crc != 0 && crc32(content.first(covered)) != crc) {
          throw McapError("MCAP attachment '" + a.name + "' at offset " + std::to_string(offset) + ": CRC mismatch");
        }
        a.data.assign(data.begin(), data.end());
        result_.attachments.push_back(std::move(a));
        break;
      }
      case Opcode::metadata: {
        MetadataInfo m;
        m.name = c.string();
        m.metadata = c.string_map();
        result_.metadata.push_back(std::move(m));
        break;
      }
      default:
        break;  // other records: skipped
    }
  }

 private:
  ReadResult& result_;
  const std::function<void(const MessageView&)>& on_message_;
  std::vector<std::uint8_t> decompressed_;
};

}  // namespace

McapReader::McapReader(std::filesystem::path path) : path_(std::move(path)) {}

ReadResult McapReader::read(const std::function<void(const MessageView&)>& on_message) {
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path_.c_str(), "rb"));
  if (!file) throw McapError("cannot open MCAP file '" + path_.string() + "'");
  ReadResult result;
  Parser parser(result, on_message);
  std::uint8_t magic[8];
  if (std::fread(magic, 1, 8, file.get()) != 8 || std::memcmp(magic, kMagic.data(), 8) != 0) {
    throw McapError("'" + path_.string() + "' is not an MCAP file (bad magic)");
  }
  std::uint32_t data_crc = crc32_update(0, magic);
  std::uint32_t summary_crc = 0;
  std::uint64_t offset = 8;
  bool in_summary = false;
  std::vector<std::uint8_t> content;
  for (;;) {
    std::uint8_t prefix[kRecordPrefixSize];
    const std::size_t got = std::fread(prefix, 1, kRecordPrefixSize, file.get());
    if (got == 0) return result;  // truncated after a whole record
    if (got != kRecordPrefixSize) return result;
    const auto opcode = static_cast<Opcode>(prefix[0]);
    const std::uint64_t length = read_u64(prefix + 1);
    if (length > (1ULL << 34)) {
      throw McapError("MCAP record at offset " + std::to_string(offset) + " claims " + std::to_string(length) + " bytes");
    }
    content.resize(static_cast<std::size_t>(length));
    if (std::fread(content.data(), 1, content.size(), file.get()) != content.size()) return result;
    if (opcode == Opcode::data_end) {
      Cursor c(content, offset);
      const auto expected = c.u32();
      if (expected != 0 && expected != data_crc) {
        throw McapError("MCAP data section CRC mismatch in '" + path_.string() + "'");
      }
      result.has_data_end = true;
      in_summary = true;
    } else if (opcode == Opcode::footer) {
      Cursor c(content, offset);
      const auto summary_start = c.u64();
      const auto summary_offset_start = c.u64();
      const auto expected = c.u32();
      summary_crc = crc32_update(summary_crc, prefix);
      summary_crc = crc32_update(summary_crc, std::span<const std::uint8_t>(content).first(16));
      if (summary_start != 0 && expected != 0 && expected != summary_crc) {
        throw McapError("MCAP summary CRC mismatch in '" + path_.string() + "'");
      }
      (void)summary_offset_start;
      result.has_summary = summary_start != 0;
      std::uint8_t end[8];
      result.complete = std::fread(end, 1, 8, file.get()) == 8 && std::memcmp(end, kMagic.data(), 8) == 0;
      return result;
    } else if (in_summary) {
      summary_crc = crc32_update(summary_crc, prefix);
      summary_crc = crc32_update(summary_crc, content);
      Cursor c(content, offset);
      if (opcode == Opcode::statistics) {
        result.has_statistics = true;
        result.statistics_message_count = c.u64();
        c.u16();
        c.u32();
        c.u32();
        c.u32();
        c.u32();
        c.u64();
        c.u64();
        const auto n = c.u32();
        Cursor map(c.take(n), offset);
        while (map.remaining() > 0) {
          const auto id = map.u16();
          result.statistics_channel_counts[id] = map.u64();
        }
      } else if (opcode == Opcode::chunk_index) {
        ++result.summary_chunk_indexes;
      } else if (opcode == Opcode::attachment_index) {
        ++result.summary_attachment_indexes;
      } else if (opcode == Opcode::metadata_index) {
        ++result.summary_metadata_indexes;
      }
    } else {
      data_crc = crc32_update(data_crc, prefix);
      data_crc = crc32_update(data_crc, content);
      parser.record(opcode, content, offset);
    }
    offset += kRecordPrefixSize + length;
  }
}

}  // namespace cdpr::mcap
