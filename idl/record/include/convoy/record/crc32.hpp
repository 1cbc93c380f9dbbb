#pragma once
// CRC-32 (IEEE 802.3, the zlib/PNG/gzip one): reflected polynomial 0xEDB88320, initial value and
// final xor 0xFFFFFFFF. Crc32("123456789") == 0xCBF43926. Table-driven, eight bytes at a time
// (slicing-by-8).
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace convoy::record {

// The CRC of `size_bytes` bytes at `data`. To checksum in pieces, pass the previous result as
// `crc`: Crc32(b, nb, Crc32(a, na)) == Crc32(a + b).
std::uint32_t Crc32(const void* data, std::size_t size_bytes, std::uint32_t crc = 0);
inline std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc = 0) {
  return Crc32(bytes.data(), bytes.size(), crc);
}

}  // namespace convoy::record
