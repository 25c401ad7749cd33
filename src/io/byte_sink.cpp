#include "io/byte_sink.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "core/errors.h"

namespace scanpaint::io {
namespace {

constexpr std::size_t kBufferBytes = 1 << 20;

std::string errno_text(int error) { return std::strerror(error); }

// Follows symbolic links at path itself (not in its directories, which rename goes through anyway) to the
// file they finally name, which need not exist yet (a dangling link is written through, as by a shell).
std::filesystem::path follow_links(const std::filesystem::path& target) {
  constexpr int kMaxLinks = 40;  // the kernel's own limit (ELOOP)
  std::filesystem::path path = target;
  for (int hops = 0; hops < kMaxLinks; ++hops) {
    std::error_code error;
    if (!std::filesystem::is_symlink(std::filesystem::symlink_status(path, error))) return path;
    const std::filesystem::path link = std::filesystem::read_symlink(path, error);
    if (error) throw IoError(target, "cannot read the symbolic link " + path.string() + ": " + error.message());
    path = link.is_absolute() ? link : path.parent_path() / link;
  }
  throw IoError(target, "too many levels of symbolic links");
}

}  // namespace

void MemorySink::write(const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}

AtomicFile::AtomicFile(std::filesystem::path target)
    : target_(std::move(target)), resolved_(follow_links(target_)) {
  std::string pattern = resolved_.string() + ".tmp-XXXXXX";
  fd_ = mkstemp(pattern.data());
  if (fd_ < 0) throw IoError(target_, "cannot create a temporary file beside it: " + errno_text(errno));
  temp_ = pattern;
  // mkstemp makes the file 0600; give it the usual permissions of a new file.
  const mode_t mask = umask(0);
  umask(mask);
  fchmod(fd_, 0666 & ~mask);
  buffer_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) close(fd_);
  if (!committed_ && !temp_.empty()) unlink(temp_.c_str());
}

void AtomicFile::flush_buffer() {
  const char* p = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      buffer_.clear();
      throw IoError(target_, "write failed: " + errno_text(error));
    }
    if (n == 0) throw IoError(target_, "write failed: no progress");
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (committed_) throw IoError(target_, "write after commit");
  const char* p = static_cast<const char*>(data);
  if (buffer_.size() + size > kBufferBytes) flush_buffer();
  if (size >= kBufferBytes) {
    buffer_.assign(p, p + size);
    flush_buffer();
    return;
  }
  buffer_.insert(buffer_.end(), p, p + size);
}

void AtomicFile::commit() {
  if (committed_) return;
  flush_buffer();
  if (fsync(fd_) != 0) throw IoError(target_, "fsync failed: " + errno_text(errno));
  if (close(fd_) != 0) {
    fd_ = -1;
    throw IoError(target_, "close failed: " + errno_text(errno));
  }
  fd_ = -1;
  if (std::rename(temp_.c_str(), resolved_.c_str()) != 0)
    throw IoError(target_, "cannot rename the temporary file into place: " + errno_text(errno));
  committed_ = true;
  // Make the rename itself durable.
  const std::filesystem::path dir =
      resolved_.has_parent_path() ? resolved_.parent_path() : std::filesystem::path(".");
  const int dir_fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    fsync(dir_fd);
    close(dir_fd);
  }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

}  // namespace scanpaint::io
