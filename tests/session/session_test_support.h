#pragma once
// Helpers shared by the session tests: bit-exact mesh comparison, whole-file reads, and running a piece of
// code in a child process (for resource limits, another user, or a private mount that must not leak into
// the test runner).

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "session/journal.h"
#include "session/session.h"

namespace scanpaint::session::test {

//! A journal that is not fsynced after each record: the tests check what is written, not that it survives a
//! power cut, and fsync would dominate their time.
inline JournalOptions unsynced_journal_options() {
  JournalOptions o;
  o.sync = false;
  return o;
}

//! Session options with an unsynced journal (see unsynced_journal_options).
inline SessionOptions fast_session_options() {
  SessionOptions o;
  o.journal.sync = false;
  return o;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

//! Every attribute bit for bit (positions, triangles, normals, colours, materials, units).
inline ::testing::AssertionResult identical(const Mesh& a, const Mesh& b) {
  if (!same_bytes(a.positions, b.positions)) return ::testing::AssertionFailure() << "positions differ";
  if (!same_bytes(a.triangles, b.triangles)) return ::testing::AssertionFailure() << "triangles differ";
  if (!same_bytes(a.normals, b.normals)) return ::testing::AssertionFailure() << "normals differ";
  if (!same_bytes(a.colors, b.colors)) return ::testing::AssertionFailure() << "colours differ";
  if (!same_bytes(a.materials, b.materials)) return ::testing::AssertionFailure() << "materials differ";
  if (a.units != b.units) return ::testing::AssertionFailure() << "units differ";
  if (!same_bytes(a.uvs, b.uvs)) return ::testing::AssertionFailure() << "texture coordinates differ";
  if (!same_bytes(a.uv_triangles, b.uv_triangles)) return ::testing::AssertionFailure() << "uv_triangles differ";
  if (!same_bytes(a.face_textures, b.face_textures)) return ::testing::AssertionFailure() << "face textures differ";
  if (a.textures.size() != b.textures.size()) return ::testing::AssertionFailure() << "texture counts differ";
  for (std::size_t t = 0; t < a.textures.size(); ++t)
    if (a.textures[t].name != b.textures[t].name || a.textures[t].width != b.textures[t].width ||
        a.textures[t].height != b.textures[t].height || !same_bytes(a.textures[t].texels, b.textures[t].texels))
      return ::testing::AssertionFailure() << "texture " << t << " differs";
  return ::testing::AssertionSuccess();
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

//! Runs `body` in a forked child and returns its exit status (the body returns it); 128 + signal if it died.
inline int in_child(const std::function<int()>& body) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    int code = 1;
    try {
      code = body();
    } catch (...) {
      code = 99;
    }
    std::fflush(nullptr);
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

//! Lowers the soft file-size limit (the hard one is left alone) with SIGXFSZ ignored, so that a write past
//! it fails with EFBIG as on a full disk; restored on destruction.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit lowered = saved_;
    lowered.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &lowered);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  void (*previous_handler_)(int) = nullptr;
};

//! Files in dir whose name starts with prefix (to check that no temporary was left behind).
inline std::vector<std::string> files_starting_with(const std::filesystem::path& dir, const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().starts_with(prefix)) out.push_back(e.path().filename().string());
  return out;
}

}  // namespace scanpaint::session::test
