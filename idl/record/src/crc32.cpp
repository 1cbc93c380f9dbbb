#include "convoy/record/crc32.hpp"

#include <array>

namespace convoy::record {
namespace {

// Slicing-by-8: kTables[0] is the byte-at-a-time table; kTables[k][n] is the CRC of byte n
// followed by k zero bytes, so eight bytes are folded in with eight lookups and no carried
// dependency between them (about 6x faster than byte at a time; the recorder checksums every
// byte it writes three times: run.record's entries, MCAP's chunks and its data section).
using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr Tables MakeTables() {
  Tables tables{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    tables[0][n] = c;
  }
  for (std::size_t k = 1; k < tables.size(); ++k) {
    for (std::uint32_t n = 0; n < 256; ++n) {
      const std::uint32_t previous = tables[k - 1][n];
      tables[k][n] = (previous >> 8) ^ tables[0][previous & 0xFFu];
    }
  }
  return tables;
}

constexpr Tables kTables = MakeTables();

// Four bytes as a little-endian word, whatever the host's byte order.
inline std::uint32_t LittleEndian32(const unsigned char* bytes) {
  return static_cast<std::uint32_t>(bytes[0]) | static_cast<std::uint32_t>(bytes[1]) << 8 |
         static_cast<std::uint32_t>(bytes[2]) << 16 | static_cast<std::uint32_t>(bytes[3]) << 24;
}

}  // namespace

std::uint32_t Crc32(const void* data, std::size_t size_bytes, std::uint32_t crc) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const auto& t = kTables;
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (; size_bytes >= 8; bytes += 8, size_bytes -= 8) {
    const std::uint32_t low = c ^ LittleEndian32(bytes);
    const std::uint32_t high = LittleEndian32(bytes + 4);
    c = t[7][low & 0xFFu] ^ t[6][(low >> 8) & 0xFFu] ^ t[5][(low >> 16) & 0xFFu] ^ t[4][low >> 24] ^
        t[3][high & 0xFFu] ^ t[2][(high >> 8) & 0xFFu] ^ t[1][(high >> 16) & 0xFFu] ^
        t[0][high >> 24];
  }
  for (; size_bytes > 0; ++bytes, --size_bytes) c = t[0][(c ^ *bytes) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace convoy::record
