#pragma once
// Read-only view of a whole file (mmap where possible). Readers parse straight from it.

#include <cstddef>
#include <filesystem>
#include <span>

namespace scanpaint {

class MappedFile {
 public:
  //! Throws IoError naming the file if it cannot be opened or mapped.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const char> bytes() const { return {data_, size_}; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
};

}  // namespace scanpaint
