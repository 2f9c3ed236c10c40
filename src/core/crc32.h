// CRC-32 (IEEE 802.3 / zlib / PNG: reflected polynomial 0xEDB88320, initial value and final xor
// 0xFFFFFFFF), table-driven. crc32("123456789") = 0xCBF43926. Used as the model file's checksum.
#pragma once

#include <cstdint>
#include <span>

namespace landsight {

// `previous` chains calls: crc32(b, crc32(a)) == crc32(a followed by b).
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t previous = 0);

}  // namespace landsight
