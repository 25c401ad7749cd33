#include "io/zip_writer.h"

#include <zlib.h>

#include <limits>
#include <stdexcept>

#include "core/errors.h"

namespace scanpaint::io {
namespace {

constexpr std::uint32_t kLocalHeaderSignature = 0x04034b50;
constexpr std::uint32_t kDataDescriptorSignature = 0x08074b50;
constexpr std::uint32_t kCentralHeaderSignature = 0x02014b50;
constexpr std::uint32_t kEndOfCentralDirectorySignature = 0x06054b50;
constexpr std::uint16_t kVersionNeeded = 20;  // deflate
// Bit 3: sizes and CRC follow the data in a descriptor; bit 11: the name is UTF-8.
constexpr std::uint16_t kFlags = (1u << 3) | (1u << 11);
constexpr std::uint16_t kMethodDeflate = 8;
// 1980-01-01 00:00, the earliest DOS time: the archive's bytes depend on its content only.
constexpr std::uint16_t kDosTime = 0;
constexpr std::uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;
constexpr std::uint64_t kLimit = std::numeric_limits<std::uint32_t>::max();

}  // namespace

// Deflates what it is given into the archive, keeping the CRC and both sizes.
class ZipWriter::EntrySink final : public ByteSink {
 public:
  EntrySink(ZipWriter& zip, Entry& entry) : zip_(zip), entry_(entry) {
    // Raw deflate (negative window bits): ZIP stores no zlib header. Level 1: on a 3MF model it is three
    // times as fast as the default level 6 for files a quarter larger (BM_ThreeMfWrite, docs/benchmarks.md).
    if (deflateInit2(&stream_, 1, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw IoError(zip_.name_, "cannot start compressing " + entry_.name + " (zlib)");
  }
  ~EntrySink() override { deflateEnd(&stream_); }
  EntrySink(const EntrySink&) = delete;
  EntrySink& operator=(const EntrySink&) = delete;

  void write(const void* data, std::size_t size) override {
    const auto* bytes = static_cast<const Bytef*>(data);
    entry_.uncompressed += size;
    while (size > 0) {
      // zlib counts in uInt; feed at most 1 GiB at a time.
      const auto chunk = static_cast<uInt>(std::min<std::size_t>(size, std::size_t{1} << 30));
      entry_.crc = static_cast<std::uint32_t>(::crc32(entry_.crc, bytes, chunk));
      stream_.next_in = const_cast<Bytef*>(bytes);
      stream_.avail_in = chunk;
      pump(Z_NO_FLUSH);
      bytes += chunk;
      size -= chunk;
    }
  }
  using ByteSink::write;

  void finish() { pump(Z_FINISH); }

 private:
  void pump(int flush) {
    for (;;) {
      stream_.next_out = out_;
      stream_.avail_out = sizeof out_;
      const int result = deflate(&stream_, flush);
      if (result == Z_STREAM_ERROR) throw IoError(zip_.name_, "compressing " + entry_.name + " failed (zlib)");
      const std::size_t produced = sizeof out_ - stream_.avail_out;
      zip_.put(out_, produced);
      entry_.compressed += produced;
      if (flush == Z_FINISH ? result == Z_STREAM_END : stream_.avail_out != 0) return;
    }
  }

  ZipWriter& zip_;
  Entry& entry_;
  z_stream stream_{};
  Bytef out_[1 << 16];
};

ZipWriter::ZipWriter(ByteSink& sink, std::filesystem::path name) : sink_(sink), name_(std::move(name)) {}
ZipWriter::~ZipWriter() = default;

void ZipWriter::put(const void* data, std::size_t size) {
  sink_.write(data, size);
  offset_ += size;
}

void ZipWriter::put_u16(std::uint16_t value) {
  const unsigned char bytes[2] = {static_cast<unsigned char>(value), static_cast<unsigned char>(value >> 8)};
  put(bytes, 2);
}

void ZipWriter::put_u32(std::uint32_t value) {
  put_u16(static_cast<std::uint16_t>(value));
  put_u16(static_cast<std::uint16_t>(value >> 16));
}

ByteSink& ZipWriter::begin_entry(const std::string& entry_name) {
  if (open_) throw std::logic_error("ZipWriter: an entry is already open");
  if (entry_name.empty() || entry_name.size() > 0xFFFF) throw IoError(name_, "bad ZIP entry name '" + entry_name + "'");
  entries_.push_back(Entry{entry_name, 0, 0, 0, offset_});
  if (offset_ > kLimit) throw IoError(name_, "archive exceeds 4 GiB before " + entry_name + " (no ZIP64)");
  put_u32(kLocalHeaderSignature);
  put_u16(kVersionNeeded);
  put_u16(kFlags);
  put_u16(kMethodDeflate);
  put_u16(kDosTime);
  put_u16(kDosDate);
  put_u32(0);  // CRC, compressed and uncompressed size: in the data descriptor
  put_u32(0);
  put_u32(0);
  put_u16(static_cast<std::uint16_t>(entry_name.size()));
  put_u16(0);  // no extra field
  put(entry_name.data(), entry_name.size());
  open_ = std::make_unique<EntrySink>(*this, entries_.back());
  return *open_;
}

void ZipWriter::end_entry() {
  if (!open_) throw std::logic_error("ZipWriter: no entry is open");
  open_->finish();
  open_.reset();
  const Entry& entry = entries_.back();
  if (entry.compressed > kLimit || entry.uncompressed > kLimit)
    throw IoError(name_, entry.name + " exceeds 4 GiB (no ZIP64)");
  put_u32(kDataDescriptorSignature);
  put_u32(entry.crc);
  put_u32(static_cast<std::uint32_t>(entry.compressed));
  put_u32(static_cast<std::uint32_t>(entry.uncompressed));
}

void ZipWriter::finish() {
  if (open_) throw std::logic_error("ZipWriter: an entry is still open");
  if (entries_.size() > 0xFFFF) throw IoError(name_, "too many ZIP entries");
  const std::uint64_t directory_offset = offset_;
  for (const Entry& entry : entries_) {
    put_u32(kCentralHeaderSignature);
    put_u16(kVersionNeeded);  // made by: MS-DOS attributes, version 2.0
    put_u16(kVersionNeeded);
    put_u16(kFlags);
    put_u16(kMethodDeflate);
    put_u16(kDosTime);
    put_u16(kDosDate);
    put_u32(entry.crc);
    put_u32(static_cast<std::uint32_t>(entry.compressed));
    put_u32(static_cast<std::uint32_t>(entry.uncompressed));
    put_u16(static_cast<std::uint16_t>(entry.name.size()));
    put_u16(0);  // extra field
    put_u16(0);  // comment
    put_u16(0);  // disk number
    put_u16(0);  // internal attributes
    put_u32(0);  // external attributes
    put_u32(static_cast<std::uint32_t>(entry.header_offset));
    put(entry.name.data(), entry.name.size());
  }
  const std::uint64_t directory_size = offset_ - directory_offset;
  if (directory_offset > kLimit || directory_size > kLimit) throw IoError(name_, "archive exceeds 4 GiB (no ZIP64)");
  put_u32(kEndOfCentralDirectorySignature);
  put_u16(0);  // this disk
  put_u16(0);  // the disk where the directory starts
  put_u16(static_cast<std::uint16_t>(entries_.size()));
  put_u16(static_cast<std::uint16_t>(entries_.size()));
  put_u32(static_cast<std::uint32_t>(directory_size));
  put_u32(static_cast<std::uint32_t>(directory_offset));
  put_u16(0);  // comment length
}

}  // namespace scanpaint::io
