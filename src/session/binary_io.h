#pragma once
// Little-endian binary encoding for the project container and the journal: a writer that appends to a
// byte string, and a bounds-checked reader that names the file and byte offset in every error and checks a
// count against the bytes left before allocating anything for it. Internal to session/.

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/errors.h"

namespace scanpaint::session {

static_assert(std::endian::native == std::endian::little, "the session formats are written in host order");

class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  template <class T>
  void put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void put_bytes(const void* data, std::size_t size) { out_.append(static_cast<const char*>(data), size); }
  //! Elements of `count` * `element_bytes` raw bytes (Eigen vectors and byte structs alike).
  template <class T>
  void put_array(const std::vector<T>& v) {
    put_bytes(v.data(), v.size() * sizeof(T));
  }
  std::size_t size() const { return out_.size(); }

 private:
  std::string& out_;
};

class ByteReader {
 public:
  ByteReader(std::span<const char> bytes, std::filesystem::path name, std::uint64_t base_offset = 0)
      : bytes_(bytes), name_(std::move(name)), base_(base_offset) {}

  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  bool at_end() const { return pos_ == bytes_.size(); }
  std::uint64_t file_offset() const { return base_ + pos_; }
  const std::filesystem::path& name() const { return name_; }

  [[noreturn]] void fail(const std::string& message) const {
    throw IoError(name_, message, FileLocation{std::nullopt, file_offset()});
  }

  template <class T>
  T get(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (remaining() < sizeof(T)) fail(std::string("truncated: ") + what + " missing");
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof value);
    pos_ += sizeof value;
    return value;
  }

  std::span<const char> get_bytes(std::size_t size, const char* what) {
    if (remaining() < size) fail(std::string("truncated: ") + what + " needs " + std::to_string(size) + " bytes, " +
                                 std::to_string(remaining()) + " left");
    const auto out = bytes_.subspan(pos_, size);
    pos_ += size;
    return out;
  }

  //! Reads `count` elements of T, refusing a count the remaining bytes cannot hold before allocating.
  template <class T>
  void get_array(std::uint64_t count, std::vector<T>& out, const char* what) {
    if (count > remaining() / sizeof(T))
      fail(std::string(what) + ": " + std::to_string(count) + " entries do not fit in the " +
           std::to_string(remaining()) + " bytes left");
    out.resize(static_cast<std::size_t>(count));
    if (out.empty()) return;  // memcpy must not see the null data() of an empty vector
    std::memcpy(static_cast<void*>(out.data()), bytes_.data() + pos_, out.size() * sizeof(T));
    pos_ += out.size() * sizeof(T);
  }

 private:
  std::span<const char> bytes_;
  std::filesystem::path name_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

}  // namespace scanpaint::session
