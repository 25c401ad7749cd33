#pragma once
// Read-only view of a whole file: mapped when small, read into huge-page memory when large. Readers parse
// straight from it.

#include <cstddef>
#include <filesystem>
#include <span>

namespace scanpaint::io {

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
  bool owned_ = false;  // read into a heap buffer instead of mapped
  static constexpr std::size_t kReadThreshold = std::size_t{32} << 20;
};

}  // namespace scanpaint::io
