#include "core/errors.h"

#include <sstream>

namespace scanpaint {
namespace {

std::string format_io_message(const std::filesystem::path& file, const std::string& message,
                              const FileLocation& where) {
  std::ostringstream out;
  out << file.string();
  if (where.line) out << ": line " << *where.line;
  if (where.byte_offset) out << ": byte " << *where.byte_offset;
  out << ": " << message;
  return out.str();
}

}  // namespace

IoError::IoError(const std::filesystem::path& file, const std::string& message, FileLocation where)
    : std::runtime_error(format_io_message(file, message, where)),
      file_(file),
      where_(where),
      detail_(message) {}

void check_failed(const char* expression, const char* file, int line, const std::string& message) {
  std::ostringstream out;
  out << "internal check failed at " << file << ":" << line << ": " << expression << ": " << message;
  throw std::logic_error(out.str());
}

}  // namespace scanpaint
