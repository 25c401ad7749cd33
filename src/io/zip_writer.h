#pragma once
// A streaming ZIP writer for the package formats scanpaint writes (3MF). Each entry is deflated through zlib
// straight into the sink as it is written, with its CRC-32 and sizes in a data descriptor after the data and
// in the central directory at the end, so an entry never has to be held in memory whole.
//
// Limits: no ZIP64, so each entry and the whole archive stay below 4 GiB (finish() and end_entry() throw
// IoError beyond that, naming the entry); names are stored as UTF-8 (general purpose flag bit 11).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "io/byte_sink.h"

namespace scanpaint::io {

class ZipWriter {
 public:
  //! `name` is used in error messages only.
  ZipWriter(ByteSink& sink, std::filesystem::path name);
  ~ZipWriter();
  ZipWriter(const ZipWriter&) = delete;
  ZipWriter& operator=(const ZipWriter&) = delete;

  //! Starts an entry; the returned sink takes its uncompressed bytes until end_entry(). Entries are written
  //! one at a time (begin_entry while one is open throws std::logic_error).
  ByteSink& begin_entry(const std::string& entry_name);
  void end_entry();
  //! Writes the central directory. No entry may be open.
  void finish();

 private:
  class EntrySink;
  struct Entry {
    std::string name;
    std::uint32_t crc = 0;
    std::uint64_t compressed = 0, uncompressed = 0, header_offset = 0;
  };
  void put(const void* data, std::size_t size);
  void put_u16(std::uint16_t value);
  void put_u32(std::uint32_t value);

  ByteSink& sink_;
  std::filesystem::path name_;
  std::uint64_t offset_ = 0;
  std::vector<Entry> entries_;
  std::unique_ptr<EntrySink> open_;
};

}  // namespace scanpaint::io
