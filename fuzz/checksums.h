#pragma once
// Checksum repair for the journal and project targets. Both containers carry CRC-32s (the journal's header
// and each record; each project chunk), so nearly every mutation of a seed fails its checksum and the fuzzer
// never reaches the decoders behind it. The targets run each input twice: as it is (the checksum checks
// themselves), and after these functions have rewritten every checksum the framing lets them find, so that
// the mutated payload reaches the record and chunk decoders.
//
// The layouts walked here are the ones session/journal.h and session/project.cpp document: a journal is a
// 64-byte header whose last 4 bytes are the CRC of the first 60, then records of u32 length, u8 type,
// payload, u32 CRC of the length, type and payload; a project is an 8-byte magic, u32 version, u32 chunk
// count, then chunks of a 4-byte tag, u64 length, payload, u32 CRC of the tag, length and payload.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "session/crc32.h"
#include "session/journal.h"

namespace scanpaint::fuzz {

inline void store_crc(std::string& bytes, std::size_t from, std::size_t length) {
  const std::uint32_t crc = session::crc32(bytes.data() + from, length);
  std::memcpy(bytes.data() + from + length, &crc, 4);
}

//! Rewrites the header checksum and every record checksum up to the first record that does not fit.
inline std::string with_journal_checksums(std::string bytes) {
  constexpr std::size_t header = session::kJournalHeaderBytes;
  if (bytes.size() < header) return bytes;
  store_crc(bytes, 0, header - 4);
  std::size_t at = header;
  while (bytes.size() - at >= 9) {
    std::uint32_t length;
    std::memcpy(&length, bytes.data() + at, 4);
    if (length > bytes.size() - at - 9) break;
    store_crc(bytes, at, 5 + std::size_t{length});
    at += 9 + std::size_t{length};
  }
  return bytes;
}

//! Rewrites every chunk checksum up to the first chunk that does not fit.
inline std::string with_project_checksums(std::string bytes) {
  std::size_t at = 16;  // magic, version, chunk count
  while (bytes.size() >= at && bytes.size() - at >= 16) {
    std::uint64_t length;
    std::memcpy(&length, bytes.data() + at + 4, 8);
    if (length > bytes.size() - at - 16) break;
    store_crc(bytes, at, 12 + static_cast<std::size_t>(length));
    at += 16 + static_cast<std::size_t>(length);
  }
  return bytes;
}

}  // namespace scanpaint::fuzz
