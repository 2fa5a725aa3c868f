// Byte-level tests of the MCAP writer (cdpr/mcap/mcap_writer.hpp) and its reader.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <iterator>
#include <string>
#include <vector>

#include "cdpr/mcap/crc32.hpp"
#include "cdpr/mcap/mcap_reader.hpp"
#include "cdpr/mcap/mcap_writer.hpp"

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;
using cdpr::mcap::Compression;
using cdpr::mcap::McapWriter;

fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cdpr_mcap_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

Bytes read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The test's own little-endian encoder (independent of ByteBuffer).
void le(Bytes& out, std::uint64_t value, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF));
}
void str(Bytes& out, const std::string& s) {
  le(out, s.size(), 4);
  out.insert(out.end(), s.begin(), s.end());
}
void record(Bytes& out, std::uint8_t opcode, const Bytes& content) {
  out.push_back(opcode);
  le(out, content.size(), 8);
  out.insert(out.end(), content.begin(), content.end());
}
std::uint64_t u64_at(const Bytes& b, std::size_t offset) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b.at(offset + static_cast<std::size_t>(i));
  return v;
}
std::uint32_t u32_at(const Bytes& b, std::size_t offset) {
  return static_cast<std::uint32_t>(u64_at(b, offset) & 0xFFFFFFFFULL);  // reads 8, uses 4
}

const Bytes kSchemaData{0x01, 0x02, 0x03};
const Bytes kPayload{0xAA, 0xBB};

TEST(Crc32, StandardCheckValueAndIncremental) {
  const std::string text = "123456789";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  EXPECT_EQ(cdpr::mcap::crc32(bytes), 0xCBF43926U);
  EXPECT_EQ(cdpr::mcap::crc32_update(cdpr::mcap::crc32(bytes.first(4)), bytes.subspan(4)), 0xCBF43926U);
  EXPECT_EQ(cdpr::mcap::crc32({}), 0U);
}

// One schema, one channel, one message, no chunks, CRCs off: every byte of the file is known.
TEST(McapWriter, UnchunkedFileWithoutCrcsIsByteExact) {
  const fs::path path = temp_file("exact.mcap");
  {
    McapWriter writer;
    writer.open(path, {.profile = "", .library = "t", .chunk_size = 0, .compute_crcs = false});
    const auto schema = writer.add_schema("S", "protobuf", kSchemaData);
    EXPECT_EQ(schema, 1);
    const auto channel = writer.add_channel(schema, "T", "protobuf");
    EXPECT_EQ(channel, 0);
    writer.write({.channel_id = channel, .sequence = 7, .log_time = 100, .publish_time = 50, .data = kPayload});
    writer.close();
  }
  const Bytes file = read_file(path);

  Bytes expected{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  // Header: profile "", library "t".
  const Bytes header_literal{0x01, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 't'};
  expected.insert(expected.end(), header_literal.begin(), header_literal.end());
  Bytes schema;
  le(schema, 1, 2);
  str(schema, "S");
  str(schema, "protobuf");
  le(schema, 3, 4);
  schema.insert(schema.end(), kSchemaData.begin(), kSchemaData.end());
  record(expected, 0x03, schema);
  Bytes channel;
  le(channel, 0, 2);
  le(channel, 1, 2);
  str(channel, "T");
  str(channel, "protobuf");
  le(channel, 0, 4);  // empty metadata map
  record(expected, 0x04, channel);
  Bytes message;
  le(message, 0, 2);
  le(message, 7, 4);
  le(message, 100, 8);
  le(message, 50, 8);
  message.insert(message.end(), kPayload.begin(), kPayload.end());
  record(expected, 0x05, message);
  record(expected, 0x0F, Bytes{0, 0, 0, 0});  // DataEnd, CRC not computed
  const std::uint64_t summary_start = expected.size();
  const std::uint64_t schema_group_start = expected.size();
  record(expected, 0x03, schema);
  const std::uint64_t schema_group_length = expected.size() - schema_group_start;
  const std::uint64_t channel_group_start = expected.size();
  record(expected, 0x04, channel);
  const std::uint64_t channel_group_length = expected.size() - channel_group_start;
  const std::uint64_t statistics_start = expected.size();
  Bytes statistics;
  le(statistics, 1, 8);    // message_count
  le(statistics, 1, 2);    // schema_count
  le(statistics, 1, 4);    // channel_count
  le(statistics, 0, 4);    // attachment_count
  le(statistics, 0, 4);    // metadata_count
  le(statistics, 0, 4);    // chunk_count
  le(statistics, 100, 8);  // message_start_time
  le(statistics, 100, 8);  // message_end_time
  le(statistics, 10, 4);   // channel_message_counts: one entry of 2 + 8 bytes
  le(statistics, 0, 2);
  le(statistics, 1, 8);
  record(expected, 0x0B, statistics);
  const std::uint64_t statistics_length = expected.size() - statistics_start;
  const std::uint64_t summary_offset_start = expected.size();
  for (const auto& [opcode, start, length] :
       std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>>{
           {0x03, schema_group_start, schema_group_length},
           {0x04, channel_group_start, channel_group_length},
           {0x0B, statistics_start, statistics_length}}) {
    Bytes offset;
    offset.push_back(opcode);
    le(offset, start, 8);
    le(offset, length, 8);
    record(expected, 0x0E, offset);
  }
  Bytes footer;
  le(footer, summary_start, 8);
  le(footer, summary_offset_start, 8);
  le(footer, 0, 4);
  record(expected, 0x02, footer);
  expected.insert(expected.end(), {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});

  ASSERT_EQ(file.size(), expected.size());
  for (std::size_t i = 0; i < file.size(); ++i) ASSERT_EQ(file[i], expected[i]) << "byte " << i;
  // A few absolute values, independent of the test's encoder.
  EXPECT_EQ(summary_start, 8U + 18 + (9 + 26) + (9 + 25) + (9 + 24) + (9 + 4));
  EXPECT_EQ(file.size(), 390U);
}

// With CRCs on, DataEnd holds the CRC of every byte before it and the footer the CRC of the
// summary through summary_offset_start.
TEST(McapWriter, CrcsCoverTheDataSectionAndTheSummary) {
  const fs::path path = temp_file("crc.mcap");
  McapWriter writer;
  writer.open(path, {.library = "t", .chunk_size = 0, .compute_crcs = true});
  const auto channel = writer.add_channel(writer.add_schema("S", "protobuf", kSchemaData), "T", "protobuf");
  for (std::uint32_t i = 0; i < 5; ++i) {
    writer.write({.channel_id = channel, .sequence = i, .log_time = 10 * i, .publish_time = i, .data = kPayload});
  }
  writer.close();
  const Bytes file = read_file(path);
  const std::size_t footer = file.size() - 8 - 29;
  ASSERT_EQ(file[footer], 0x02);
  const std::uint64_t summary_start = u64_at(file, footer + 9);
  const std::size_t data_end = summary_start - 13;
  ASSERT_EQ(file[data_end], 0x0F);
  EXPECT_EQ(u32_at(file, data_end + 9), cdpr::mcap::crc32(std::span(file).first(data_end)));
  EXPECT_EQ(u32_at(file, footer + 25),
            cdpr::mcap::crc32(std::span(file).subspan(summary_start, footer + 25 - summary_start)));

  // The reader accepts it and finds everything; a flipped payload byte is a CRC error.
  const auto result = cdpr::mcap::McapReader(path).read({});
  EXPECT_TRUE(result.complete);
  EXPECT_EQ(result.message_count, 5U);
  EXPECT_EQ(result.statistics_message_count, 5U);
  Bytes corrupt = file;
  corrupt[data_end - 1] ^= 0xFF;
  const fs::path bad = temp_file("crc_bad.mcap");
  std::ofstream(bad, std::ios::binary).write(reinterpret_cast<const char*>(corrupt.data()),
                                             static_cast<std::streamsize>(corrupt.size()));
  EXPECT_THROW((void)cdpr::mcap::McapReader(bad).read({}), cdpr::mcap::McapError);
}

// Chunked: the ChunkIndex records of the summary point at Chunk records, their message index
// offsets at MessageIndex records of the right channel, and each index entry at a Message.
TEST(McapWriter, ChunkIndexesPointAtChunksAndMessageIndexes) {
  const fs::path path = temp_file("chunked.mcap");
  McapWriter writer;
  writer.open(path, {.library = "t", .chunk_size = 256, .compute_crcs = true, .compression = Compression::none});
  const auto schema = writer.add_schema("S", "protobuf", kSchemaData);
  const auto a = writer.add_channel(schema, "A", "protobuf", {{"cell", "romp"}});
  const auto b = writer.add_channel(schema, "B", "protobuf");
  const Bytes payload(40, 0x5A);
  for (std::uint32_t i = 0; i < 20; ++i) {
    writer.write({.channel_id = (i % 2 == 0) ? a : b, .sequence = i, .log_time = 1000 + i, .publish_time = i,
                  .data = payload});
  }
  writer.close();
  EXPECT_GE(writer.statistics().chunk_count, 4U);
  const Bytes file = read_file(path);

  std::uint64_t messages = 0;
  std::vector<std::string> topics;
  const auto result = cdpr::mcap::McapReader(path).read([&](const cdpr::mcap::MessageView& m) {
    EXPECT_EQ(m.log_time, 1000 + m.sequence);
    EXPECT_EQ(m.channel.topic, m.sequence % 2 == 0 ? "A" : "B");
    ASSERT_NE(m.schema, nullptr);
    EXPECT_EQ(m.schema->name, "S");
    ++messages;
  });
  EXPECT_EQ(messages, 20U);
  EXPECT_EQ(result.chunk_count, writer.statistics().chunk_count);
  EXPECT_EQ(result.summary_chunk_indexes, writer.statistics().chunk_count);
  EXPECT_EQ(result.message_index_count, 2 * result.chunk_count);
  EXPECT_EQ(result.channels.at(a).metadata.at("cell"), "romp");
  EXPECT_EQ(result.statistics_channel_counts.at(a), 10U);
  EXPECT_EQ(result.statistics_channel_counts.at(b), 10U);

  // Walk the summary's ChunkIndex records by hand.
  const std::size_t footer = file.size() - 8 - 29;
  std::size_t pos = u64_at(file, footer + 9);
  std::size_t chunk_indexes = 0;
  while (pos < footer) {
    const std::uint8_t opcode = file[pos];
    const std::uint64_t length = u64_at(file, pos + 1);
    if (opcode == 0x08) {
      ++chunk_indexes;
      std::size_t p = pos + 9;
      const std::uint64_t start_time = u64_at(file, p);
      const std::uint64_t end_time = u64_at(file, p + 8);
      const std::uint64_t chunk_start = u64_at(file, p + 16);
      const std::uint64_t chunk_length = u64_at(file, p + 24);
      EXPECT_LE(start_time, end_time);
      EXPECT_EQ(file.at(chunk_start), 0x06);
      EXPECT_EQ(u64_at(file, chunk_start + 1) + 9, chunk_length);
      EXPECT_EQ(u64_at(file, chunk_start + 9), start_time);  // chunk's own message_start_time
      const std::uint32_t map_bytes = u32_at(file, p + 32);
      EXPECT_EQ(map_bytes, 20U);  // both channels in every chunk
      std::uint64_t index_total = 0;
      for (std::size_t e = 0; e < map_bytes; e += 10) {
        const std::uint16_t channel = static_cast<std::uint16_t>(file[p + 36 + e] | (file[p + 37 + e] << 8));
        const std::uint64_t index_offset = u64_at(file, p + 38 + e);
        ASSERT_EQ(file.at(index_offset), 0x07);
        EXPECT_EQ(file[index_offset + 9] | (file[index_offset + 10] << 8), channel);
        index_total += 9 + u64_at(file, index_offset + 1);
        // Each entry's offset (into the chunk's records) points at a Message of this channel.
        const std::size_t records_start = chunk_start + 9 + 8 + 8 + 8 + 4 + 4 + 8;
        const std::uint32_t entries = u32_at(file, index_offset + 11);
        for (std::size_t k = 0; k < entries; k += 16) {
          const std::uint64_t log_time = u64_at(file, index_offset + 15 + k);
          const std::uint64_t offset = u64_at(file, index_offset + 15 + k + 8);
          const std::size_t message = records_start + offset;
          ASSERT_EQ(file.at(message), 0x05);
          EXPECT_EQ(file[message + 9] | (file[message + 10] << 8), channel);
          EXPECT_EQ(u64_at(file, message + 15), log_time);
        }
      }
      EXPECT_EQ(u64_at(file, p + 36 + map_bytes), index_total);  // message_index_length
    }
    pos += 9 + length;
  }
  EXPECT_EQ(chunk_indexes, writer.statistics().chunk_count);
}

TEST(McapReader, TruncatedFileIsReadUpToTheLastWholeRecord) {
  const fs::path path = temp_file("truncated.mcap");
  {
    McapWriter writer;
    writer.open(path, {.library = "t", .chunk_size = 0});
    const auto channel = writer.add_channel(writer.add_schema("S", "protobuf", kSchemaData), "T", "protobuf");
    for (std::uint32_t i = 0; i < 3; ++i) writer.write({.channel_id = channel, .sequence = i, .data = kPayload});
    writer.close();
  }
  Bytes file = read_file(path);
  // Cut in the middle of the third message record.
  const std::size_t first_message = 8 + 18 + (9 + 26) + (9 + 25);
  file.resize(first_message + 2 * (9 + 24) + 5);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
  const auto result = cdpr::mcap::McapReader(path).read({});
  EXPECT_FALSE(result.complete);
  EXPECT_FALSE(result.has_data_end);
  EXPECT_EQ(result.message_count, 2U);
}

// Messages of a repeating pattern with a varying counter: compressible like recorded telemetry.
Bytes telemetry_payload(std::uint32_t k) {
  Bytes payload(96);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>((i * 7 + k % 13) & 0xFF);
  le(payload, k, 4);
  return payload;
}

// Writes 3000 messages on two channels with 8 KiB chunks; returns the file size.
std::uint64_t write_telemetry(const fs::path& path, Compression compression) {
  McapWriter writer;
  writer.open(path, {.library = "t", .chunk_size = 8 * 1024, .compute_crcs = true, .compression = compression});
  const auto schema = writer.add_schema("S", "protobuf", kSchemaData);
  const auto a = writer.add_channel(schema, "/A", "protobuf");
  const auto b = writer.add_channel(schema, "/B", "protobuf");
  for (std::uint32_t k = 0; k < 3000; ++k) {
    const Bytes payload = telemetry_payload(k);
    writer.write({.channel_id = k % 3 == 0 ? b : a, .sequence = k, .log_time = 1000 + k, .publish_time = k,
                  .data = payload});
  }
  writer.close();
  return fs::file_size(path);
}

// zstd and lz4 chunks: our reader decompresses them, verifies the CRC of the uncompressed
// records and hands back every message byte for byte; the file is several times smaller.
TEST(McapWriter, ZstdAndLz4ChunksReadBackByteForByte) {
  const std::uint64_t plain = write_telemetry(temp_file("plain.mcap"), Compression::none);
  for (const Compression compression : {Compression::zstd, Compression::lz4}) {
    const std::string name(cdpr::mcap::compression_name(compression));
    const fs::path path = temp_file(name + ".mcap");
    const std::uint64_t size = write_telemetry(path, compression);
    EXPECT_LT(size * 3, plain) << name << ": " << size << " bytes vs " << plain << " uncompressed";
    std::uint32_t next = 0;
    const auto result = cdpr::mcap::McapReader(path).read([&](const cdpr::mcap::MessageView& m) {
      EXPECT_EQ(m.sequence, next);
      EXPECT_EQ(m.channel.topic, next % 3 == 0 ? "/B" : "/A");
      const Bytes expected = telemetry_payload(next);
      EXPECT_TRUE(std::equal(m.data.begin(), m.data.end(), expected.begin(), expected.end())) << name << " " << next;
      ++next;
    });
    EXPECT_EQ(next, 3000U) << name;
    EXPECT_TRUE(result.complete);
    EXPECT_GE(result.chunk_count, 10U);
    ASSERT_EQ(result.chunk_compressions.size(), 1U) << name;
    EXPECT_EQ(result.chunk_compressions.begin()->first, name);
    EXPECT_EQ(result.summary_chunk_indexes, result.chunk_count);
  }
}

// A chunk that does not shrink (random bytes) is stored uncompressed, so a chunk never takes more
// room than its records.
TEST(McapWriter, IncompressibleChunkIsStoredUncompressed) {
  const fs::path path = temp_file("random.mcap");
  McapWriter writer;
  writer.open(path, {.library = "t", .chunk_size = 4096, .compression = Compression::zstd});
  const auto channel = writer.add_channel(0, "/R", "");
  std::mt19937 random(20);
  Bytes payload(4096);
  for (auto& byte : payload) byte = static_cast<std::uint8_t>(random());
  writer.write({.channel_id = channel, .sequence = 0, .data = payload});
  const std::uint64_t upper_bound = writer.bytes_written();
  writer.flush_chunk();
  EXPECT_LE(writer.bytes_written(), upper_bound);
  writer.close();
  std::size_t messages = 0;
  const auto result = cdpr::mcap::McapReader(path).read([&](const cdpr::mcap::MessageView& m) {
    EXPECT_TRUE(std::equal(m.data.begin(), m.data.end(), payload.begin(), payload.end()));
    ++messages;
  });
  EXPECT_EQ(messages, 1U);
  EXPECT_EQ(result.chunk_compressions.at(""), 1U);
}

// A damaged compressed chunk is an error naming the chunk's offset and its compression.
TEST(McapReader, DamagedCompressedChunkIsAnErrorNamingTheOffset) {
  for (const Compression compression : {Compression::zstd, Compression::lz4}) {
    const std::string name(cdpr::mcap::compression_name(compression));
    const fs::path path = temp_file("damaged-" + name + ".mcap");
    write_telemetry(path, compression);
    Bytes file = read_file(path);
    // The first chunk follows the magic and the header (9 + 4 + 0 + 4 + 1 bytes).
    const std::size_t chunk = 8 + 9 + 4 + 4 + 1;
    ASSERT_EQ(file.at(chunk), 0x06);
    const std::size_t records = chunk + 9 + 8 + 8 + 8 + 4 + 4 + name.size() + 8;
    for (std::size_t i = 0; i < 64; ++i) file.at(records + 20 + i) ^= 0x5A;
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
    try {
      (void)cdpr::mcap::McapReader(path).read({});
      FAIL() << name << ": a damaged chunk was read";
    } catch (const cdpr::mcap::McapError& error) {
      EXPECT_NE(std::string(error.what()).find("offset " + std::to_string(chunk)), std::string::npos) << error.what();
    }
  }
}

// Attachments and metadata: written between chunks, read back by our reader, indexed in the
// summary, counted in the statistics; a flipped attachment byte fails its CRC.
TEST(McapWriter, AttachmentAndMetadataReadBackAndAreIndexed) {
  const fs::path path = temp_file("attachment.mcap");
  const std::string cell_text = "name: \"romp\"\ncontrol { rate: 500 }\n";
  McapWriter writer;
  writer.open(path, {.library = "t", .chunk_size = 1024});
  const auto channel = writer.add_channel(writer.add_schema("S", "protobuf", kSchemaData), "/T", "protobuf");
  writer.add_attachment({.name = "romp.textproto",
                         .media_type = "text/plain",
                         .log_time = 5,
                         .create_time = 6,
                         .data = {reinterpret_cast<const std::uint8_t*>(cell_text.data()), cell_text.size()}});
  writer.add_metadata("cdpr.run", {{"cell", "romp"}, {"rate_hz", "500"}});
  for (std::uint32_t k = 0; k < 100; ++k) {
    const Bytes payload = telemetry_payload(k);
    writer.write({.channel_id = channel, .sequence = k, .log_time = k, .data = payload});
  }
  EXPECT_EQ(writer.statistics().attachment_count, 1U);
  EXPECT_EQ(writer.statistics().metadata_count, 1U);
  const std::uint64_t projected = writer.projected_size();
  writer.close();
  EXPECT_LE(fs::file_size(path), projected);
  const auto result = cdpr::mcap::McapReader(path).read({});
  EXPECT_TRUE(result.complete);
  EXPECT_EQ(result.message_count, 100U);
  ASSERT_EQ(result.attachments.size(), 1U);
  EXPECT_EQ(result.attachments[0].name, "romp.textproto");
  EXPECT_EQ(result.attachments[0].media_type, "text/plain");
  EXPECT_EQ(result.attachments[0].log_time, 5U);
  EXPECT_EQ(result.attachments[0].create_time, 6U);
  EXPECT_EQ(std::string(result.attachments[0].data.begin(), result.attachments[0].data.end()), cell_text);
  ASSERT_EQ(result.metadata.size(), 1U);
  EXPECT_EQ(result.metadata[0].name, "cdpr.run");
  EXPECT_EQ(result.metadata[0].metadata.at("rate_hz"), "500");
  EXPECT_EQ(result.summary_attachment_indexes, 1U);
  EXPECT_EQ(result.summary_metadata_indexes, 1U);

  Bytes file = read_file(path);
  const auto at = std::search(file.begin(), file.end(), cell_text.begin(), cell_text.end());
  ASSERT_NE(at, file.end());
  *at ^= 0x01;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
  EXPECT_THROW((void)cdpr::mcap::McapReader(path).read({}), cdpr::mcap::McapError);
}

TEST(McapWriter, CompressionNamesParseAndBadOnesAreRejected) {
  EXPECT_EQ(cdpr::mcap::parse_compression("zstd"), Compression::zstd);
  EXPECT_EQ(cdpr::mcap::parse_compression("lz4"), Compression::lz4);
  EXPECT_EQ(cdpr::mcap::parse_compression("none"), Compression::none);
  try {
    (void)cdpr::mcap::parse_compression("gzip");
    FAIL() << "accepted gzip";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("'gzip'"), std::string::npos);
  }
}

TEST(McapWriter, UnknownChannelIsRejected) {
  McapWriter writer;
  writer.open(temp_file("unknown.mcap"), {});
  EXPECT_THROW(writer.write({.channel_id = 3}), std::invalid_argument);
  EXPECT_THROW((void)writer.add_channel(5, "T", "protobuf"), std::invalid_argument);
}

}  // namespace
