#pragma once
// Where writers put their bytes. AtomicFile writes to a temporary file beside the target, and only commit()
// makes it appear under the target name (fsync, then rename), so a failed or interrupted write never leaves
// a partial file and never harms an existing one. A target that is a symbolic link is written through: the
// link is resolved, the temporary made beside the file it points to, and renamed onto that file, so the
// link stays a link (as writing through it with `>` would leave it).

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace scanpaint::io {

class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual void write(const void* data, std::size_t size) = 0;
  void write(std::string_view text) { write(text.data(), text.size()); }
};

class MemorySink final : public ByteSink {
 public:
  void write(const void* data, std::size_t size) override;
  using ByteSink::write;
  std::vector<char>& bytes() { return bytes_; }
  const std::vector<char>& bytes() const { return bytes_; }

 private:
  std::vector<char> bytes_;
};

class AtomicFile final : public ByteSink {
 public:
  //! Creates the temporary file (target + ".tmp-XXXXXX" in the same directory; for a symbolic link, beside
  //! the link's final target). Throws IoError naming the target if that fails (missing directory, no
  //! permission, a loop of links).
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile() override;  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  //! Buffered; throws IoError on a short write (disk full, file size limit).
  void write(const void* data, std::size_t size) override;
  using ByteSink::write;
  //! Flushes, fsyncs, renames over the target and fsyncs the directory. Throws IoError on failure, in which
  //! case the target is untouched and the temporary is removed.
  void commit();
  const std::filesystem::path& target() const { return target_; }

 private:
  void flush_buffer();
  std::filesystem::path target_;
  std::filesystem::path resolved_;  // target_ with symbolic links followed: the file actually replaced
  std::filesystem::path temp_;
  int fd_ = -1;
  bool committed_ = false;
  std::vector<char> buffer_;
};

//! Writes bytes to path atomically (AtomicFile in one call).
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

}  // namespace scanpaint::io
