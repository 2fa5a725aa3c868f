#include "cdpr/mcap/mcap_format.hpp"

#include <limits>
#include <stdexcept>

namespace cdpr::mcap {
namespace {
std::uint32_t length32(std::size_t size, const char* what) {
  if (size > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error(std::string("MCAP ") + what + " longer than 4 GiB: " + std::to_string(size) + " bytes");
  }
  return static_cast<std::uint32_t>(size);
}
}  // namespace

void ByteBuffer::string(std::string_view text) {
  u32(length32(text.size(), "string"));
  raw({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

void ByteBuffer::bytes32(std::span<const std::uint8_t> bytes) {
  u32(length32(bytes.size(), "byte field"));
  raw(bytes);
}

void ByteBuffer::string_map(const Metadata& map) {
  std::size_t size = 0;
  for (const auto& [key, value] : map) size += 8 + key.size() + value.size();
  u32(length32(size, "map"));
  for (const auto& [key, value] : map) {
    string(key);
    string(value);
  }
}

void ByteBuffer::patch_u64(std::size_t offset, std::uint64_t value) {
  if (offset + 8 > data_.size()) throw std::out_of_range("ByteBuffer::patch_u64 past the end");
  for (int i = 0; i < 8; ++i) data_[offset + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(value >> (8 * i));
}

}  // namespace cdpr::mcap
