// SIGKILL the painting process in the middle of a session, reopen, recover, and compare with an
// uninterrupted run of the same samples: bit-identical, and nothing that was on screen lost.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "scripted_painting.h"
#include "session/hash.h"
#include "session_test_support.h"
#include "support/temp_dir.h"

#ifndef SCANPAINT_KILL_DRIVER_PATH
#error "SCANPAINT_KILL_DRIVER_PATH must name the session_kill_driver executable"
#endif

namespace scanpaint::session {
namespace {

using test::identical;

constexpr int kSamples = 240;

struct Killed {
  int last_reported = -1;  // the last sample the driver reported painted and journaled
  bool finished = false;
};

// Runs the driver on `project` (one sample every period_ms) and kills it `delay_us` after it has reported
// `kill_after` samples, so that the kill lands anywhere: asleep, painting, or inside a journal write.
Killed run_and_kill(const std::filesystem::path& project, int kill_after, int period_ms, int delay_us) {
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    execl(SCANPAINT_KILL_DRIVER_PATH, SCANPAINT_KILL_DRIVER_PATH, project.c_str(), std::to_string(kSamples).c_str(),
          std::to_string(period_ms).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  Killed k;
  std::string pending;
  bool killed = false;
  char buffer[256];
  for (;;) {
    const ssize_t n = read(out[0], buffer, sizeof buffer);
    if (n <= 0) break;
    pending.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos; pending.erase(0, nl + 1)) {
      const std::string line = pending.substr(0, nl);
      if (line == "done") k.finished = true;
      else k.last_reported = std::stoi(line);
    }
    if (!killed && k.last_reported + 1 >= kill_after) {
      if (delay_us > 0) usleep(static_cast<useconds_t>(delay_us));
      kill(pid, SIGKILL);
      killed = true;  // keep reading: lines already in the pipe were reported before the kill
    }
  }
  close(out[0]);
  int status = 0;
  pid_t waited;
  while ((waited = waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  EXPECT_EQ(waited, pid) << std::strerror(errno);
  // At full speed the driver may finish before the kill lands; then it must have said so.
  if (!(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)) {
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0 && k.finished)
        << "the driver was neither killed nor finished (status " << status << ", last sample " << k.last_reported << ")";
  }
  return k;
}

class KillTest : public ::testing::TestWithParam<int> {};

TEST_P(KillTest, RecoveryAfterSigkillMatchesTheUninterruptedRun) {
  const int period_ms = GetParam();
  scanpaint::test::TempDir dir;
  write_mesh(test::script_mesh(), dir / "ball.ply");
  SessionOptions fast;
  fast.journal.sync = false;
  Session::create(dir / "ball.ply", dir / "reference.scanpaint", fast);
  std::filesystem::copy_file(dir / "reference.scanpaint", dir / "killed.scanpaint");

  // The uninterrupted run, with the state after every sample.
  std::vector<Mesh> states;
  {
    Session reference(dir / "reference.scanpaint", fast);
    for (int i = 0; i < kSamples; ++i) {
      test::script_step(reference, i);
      states.push_back(reference.mesh());
    }
  }

  int worst_loss = 0, torn = 0;
  // Kill points inside strokes, at a stroke start, around an undo (sample 80) and a brush change, each a
  // different time after the report (up to 1.3 periods).
  int delay_us = 0;
  for (int kill_after : {23, 41, 80, 97, 133, 161, 207}) {
    delay_us = (delay_us + 1900) % (1300 * std::max(1, period_ms));
    std::filesystem::remove(dir / "killed.scanpaint.journal");
    const Killed k = run_and_kill(dir / "killed.scanpaint", kill_after, period_ms, delay_us);
    if (k.finished) continue;  // the driver outran the kill (possible at full speed); nothing to check
    ASSERT_GE(k.last_reported, kill_after - 1);
    Session recovered(dir / "killed.scanpaint", fast);
    ASSERT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
    if (!recovered.recovery().journal.clean()) ++torn;
    // The recovered state is one of the uninterrupted run's: the last sample written before the kill.
    int match = -1;
    for (int i = kSamples - 1; i >= 0; --i)
      if (identical(recovered.mesh(), states[static_cast<std::size_t>(i)])) {
        match = i;
        break;
      }
    ASSERT_GE(match, 0) << "recovered a state the uninterrupted run never had (kill after " << kill_after << ")";
    // A run of samples that changed nothing gives equal states: count the latest match.
    const int loss = std::max(0, k.last_reported - match);
    worst_loss = std::max(worst_loss, loss);
    EXPECT_EQ(loss, 0) << "samples on screen but not recovered (kill after " << kill_after << ")";
    std::printf("period %d ms, kill %d us after sample %d: reported %d, recovered the state after sample %d; %s\n",
                period_ms, delay_us, kill_after - 1, k.last_reported, match, recovered.recovery().message.c_str());
  }
  std::printf("period %d ms: worst loss %d samples (%d ms of painting), %d torn journal tails dropped\n", period_ms,
              worst_loss, worst_loss * period_ms, torn);
  RecordProperty("worst_loss_samples", worst_loss);
  RecordProperty("worst_loss_ms", worst_loss * period_ms);
}

// 8 ms: 125 Hz, a Fastrak's rate with one station; 1 and 0 (as fast as the painter goes): kills land in
// the middle of journal writes.
INSTANTIATE_TEST_SUITE_P(Periods, KillTest, ::testing::Values(8, 1, 0));

}  // namespace
}  // namespace scanpaint::session
