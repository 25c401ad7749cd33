#pragma once
// CRC-32 (IEEE 802.3: reflected polynomial 0xEDB88320, initial value and final xor 0xFFFFFFFF), the
// checksum of zlib and PNG, so journal and project checksums can be checked with any common tool.
// Slicing-by-8 tables: about 1 byte per cycle, so checksumming never dominates a journal append.

#include <cstddef>
#include <cstdint>

namespace scanpaint::session {

//! Continues a CRC over more bytes: crc32(b, crc32(a)) == crc32(a ++ b). Start with crc = 0.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0) noexcept;

}  // namespace scanpaint::session
