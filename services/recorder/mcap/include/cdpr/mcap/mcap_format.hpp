#pragma once
// MCAP format constants and the little-endian byte encoding of record fields (MCAP specification,
// major version 0): magic, opcodes, and ByteBuffer, an append-only buffer with the field encoders
// (uint8/16/32/64 little endian, String = uint32 length + UTF-8, bytes with a uint32 length prefix,
// Map<string,string> = uint32 byte length + key/value pairs).
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cdpr::mcap {

inline constexpr std::array<std::uint8_t, 8> kMagic{0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum class Opcode : std::uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};

// Size of a record's opcode + content length prefix.
inline constexpr std::size_t kRecordPrefixSize = 9;

using Metadata = std::map<std::string, std::string>;

class ByteBuffer {
 public:
  void reserve(std::size_t bytes) { data_.reserve(bytes); }
  void clear() noexcept { data_.clear(); }
  [[nodiscard]] std::size_t size() const noexcept { return data_.size(); }
  [[nodiscard]] std::span<const std::uint8_t> bytes() const noexcept { return data_; }
  [[nodiscard]] std::vector<std::uint8_t>& vector() noexcept { return data_; }

  void u8(std::uint8_t value) { data_.push_back(value); }
  void u16(std::uint16_t value) { little_endian(value, 2); }
  void u32(std::uint32_t value) { little_endian(value, 4); }
  void u64(std::uint64_t value) { little_endian(value, 8); }
  void raw(std::span<const std::uint8_t> bytes) { data_.insert(data_.end(), bytes.begin(), bytes.end()); }
  void string(std::string_view text);
  void bytes32(std::span<const std::uint8_t> bytes);  // uint32 length prefix + bytes
  void string_map(const Metadata& map);
  // Overwrites 8 bytes at `offset` (for length fields known only afterwards).
  void patch_u64(std::size_t offset, std::uint64_t value);

 private:
  void little_endian(std::uint64_t value, int bytes) {
    for (int i = 0; i < bytes; ++i) data_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  std::vector<std::uint8_t> data_;
};

// Little-endian readers over a span (bounds checked by the caller).
[[nodiscard]] inline std::uint16_t read_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
[[nodiscard]] inline std::uint32_t read_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
[[nodiscard]] inline std::uint64_t read_u64(const std::uint8_t* p) noexcept {
  return static_cast<std::uint64_t>(read_u32(p)) | (static_cast<std::uint64_t>(read_u32(p + 4)) << 32);
}

}  // namespace cdpr::mcap
