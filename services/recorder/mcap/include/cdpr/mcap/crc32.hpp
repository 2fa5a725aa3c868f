#pragma once
// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), the checksum
// of the MCAP format (data section, chunks, summary). Incremental:
//   std::uint32_t crc = 0;  crc = crc32_update(crc, a);  crc = crc32_update(crc, b);
// gives crc32(a + b). crc32("123456789") == 0xCBF43926.
#include <cstddef>
#include <cstdint>
#include <span>

namespace cdpr::mcap {

[[nodiscard]] std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::uint8_t> bytes) noexcept;
[[nodiscard]] inline std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  return crc32_update(0, bytes);
}

}  // namespace cdpr::mcap
