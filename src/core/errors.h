#pragma once
// The few typed exceptions scanpaint throws. Library code throws these; the CLI and the app catch them at
// the boundary and turn them into a message and a non-zero exit. Threads never let them escape (see
// tracking/).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace scanpaint {

//! Where in a file a problem was found: a 1-based line for text formats, a byte offset for binary ones.
struct FileLocation {
  std::optional<std::uint64_t> line;
  std::optional<std::uint64_t> byte_offset;
};

//! A file could not be opened, read, parsed or written. what() names the file and, when known, the line or
//! byte offset, e.g. "bunny.ply: byte 1234: face index 40000 out of range (35947 vertices)".
class IoError : public std::runtime_error {
 public:
  IoError(const std::filesystem::path& file, const std::string& message, FileLocation where = {});
  const std::filesystem::path& file() const noexcept { return file_; }
  const FileLocation& where() const noexcept { return where_; }
  //! The message without the file and location prefix.
  const std::string& detail() const noexcept { return detail_; }

 private:
  std::filesystem::path file_;
  FileLocation where_;
  std::string detail_;
};

//! An argument or a value is unusable: degenerate correspondences, a NaN pose, a negative radius, an
//! unknown brush key. The message says which value and why.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

//! A size is beyond what this machine can hold; the message gives the estimate.
class ResourceLimit : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! Cheap invariant checks that stay on in release builds; the message carries file and line.
[[noreturn]] void check_failed(const char* expression, const char* file, int line, const std::string& message);

}  // namespace scanpaint

#define SCANPAINT_CHECK(cond, msg)                                                     \
  do {                                                                                 \
    if (!(cond)) ::scanpaint::check_failed(#cond, __FILE__, __LINE__, (msg));          \
  } while (0)
