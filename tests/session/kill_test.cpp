// SIGKILL the painting process in the middle of a session, reopen, recover, and compare with an
// uninterrupted run of the same samples: bit-identical, and nothing that was on screen lost. Two painting
// processes: the session driver (the scripted session, with brush changes and undos) and the real
// `scanpaint replay --project` painting a POSES.csv.
//
// The kill is sent as soon as the process reports the chosen sample (after a short, varying delay), and
// the processes pause now and then, so that kills land mid-session (asleep, painting, or inside a journal
// write) rather than after the last sample; the tests check that most of them did.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/transform.h"
#include "io/mesh_io.h"
#include "paint/brush_file.h"
#include "scripted_curves.h"
#include "scripted_painting.h"
#include "session/hash.h"
#include "session_test_support.h"
#include "support/run.h"
#include "support/temp_dir.h"
#include "tracking/pose_log.h"

#ifndef SCANPAINT_KILL_DRIVER_PATH
#error "SCANPAINT_KILL_DRIVER_PATH must name the session_kill_driver executable"
#endif

namespace scanpaint::session {
namespace {

using test::identical;

struct Killed {
  int last_reported = -1;  // the last sample the process reported painted and journaled
  bool finished = false;   // it ran to the end before the kill landed
};

// Runs `argv` with stdout on a pipe; `report` turns a line into the sample index it reports (nullopt for
// other lines). Kills the process `delay_us` after it has reported sample `kill_at`.
Killed run_and_kill(const std::vector<std::string>& argv, std::optional<int> (*report)(const std::string&), int kill_at,
                    int delay_us) {
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("pipe failed");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    execv(args[0], args.data());
    _exit(127);
  }
  close(out[1]);
  Killed k;
  std::string pending;
  bool killed = false;
  char buffer[256];
  for (;;) {
    const ssize_t n = read(out[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos; pending.erase(0, nl + 1))
      if (const auto i = report(pending.substr(0, nl))) k.last_reported = std::max(k.last_reported, *i);
    if (!killed && k.last_reported >= kill_at) {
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
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) return k;
  // Not killed: it must have run to the end.
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << argv[0] << " was neither killed nor finished (status " << status << ", last sample " << k.last_reported << ")";
  k.finished = true;
  return k;
}

// A state of the uninterrupted run and the last sample completed in it.
struct State {
  int sample;
  Mesh mesh;
};

// The last sample completed in a state of `states` identical to `mesh`, or -2 when the uninterrupted run
// never had it. Several states can be equal (samples that changed nothing, an undo back to an earlier
// state): the one nearest `reported` from above (no loss) when there is one, else the latest.
int match_state(const Mesh& mesh, const std::vector<State>& states, int reported) {
  int above = -2, below = -2;
  for (const State& state : states) {
    if (!identical(mesh, state.mesh)) continue;
    if (state.sample >= reported && above == -2) above = state.sample;
    if (state.sample < reported) below = state.sample;
  }
  return above != -2 ? above : below;
}

// What the kills of one test measured.
struct Tally {
  int kills = 0, landed = 0, torn = 0, worst_loss = 0, worst_ahead = 0;
  void print(const char* what, double period_ms) const {
    std::printf(
        "%s: %d of %d kills landed mid-session; worst loss %d samples (%.1f ms of painting); recovery "
        "got up to %d samples past the last report; %d torn journal tails dropped\n",
        what, landed, kills, worst_loss, worst_loss * period_ms, worst_ahead, torn);
  }
};

// --- The session driver: the scripted session (brush changes, undos, an attribute array appearing).

constexpr int kSamples = 240;

struct Pace {
  int period_us;
  int burst;  // samples between pauses
};

std::optional<int> driver_report(const std::string& line) {
  if (line.empty() || line == "done") return std::nullopt;
  return std::stoi(line);
}

class KillDriver : public ::testing::TestWithParam<Pace> {};

TEST_P(KillDriver, RecoveryAfterSigkillMatchesTheUninterruptedRun) {
  const Pace pace = GetParam();
  scanpaint::test::TempDir dir;
  io::write_mesh(test::script_mesh(), dir / "ball.ply");
  SessionOptions fast;
  fast.journal.sync = false;
  Session::create(dir / "ball.ply", dir / "reference.scanpaint", fast);
  std::filesystem::copy_file(dir / "reference.scanpaint", dir / "killed.scanpaint");

  // The uninterrupted run, with the state after every sample, and after the undos and brush changes that
  // come between samples (a kill may land after them, before the next sample's paint).
  std::vector<State> states;
  {
    Session reference(dir / "reference.scanpaint", fast);
    for (int i = 0; i < kSamples; ++i) {
      test::script_step(reference, i, [&] { states.push_back({i - 1, reference.mesh()}); });
      states.push_back({i, reference.mesh()});
    }
  }

  Tally tally;
  // Kill points inside strokes, at a stroke start, around an undo (sample 80) and a brush change, each a
  // different time after the report (up to 1.3 periods between pauses).
  const int spread_us = std::max(1, 13 * pace.period_us / 10);
  int delay_us = 0;
  for (int kill_at : {22, 40, 79, 96, 132, 160, 206}) {
    delay_us = (delay_us + 1900) % spread_us;
    std::filesystem::remove(dir / "killed.scanpaint.journal");
    const Killed k =
        run_and_kill({SCANPAINT_KILL_DRIVER_PATH, (dir / "killed.scanpaint").string(), std::to_string(kSamples),
                      std::to_string(pace.period_us), std::to_string(pace.burst)},
                     driver_report, kill_at, delay_us);
    ++tally.kills;
    if (!k.finished) ++tally.landed;
    ASSERT_GE(k.last_reported, kill_at);
    Session recovered(dir / "killed.scanpaint", fast);
    ASSERT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
    if (!recovered.recovery().journal.clean()) ++tally.torn;
    // The recovered state is one of the uninterrupted run's: the last sample written before the kill.
    const int match = match_state(recovered.mesh(), states, k.last_reported);
    ASSERT_GE(match, -1) << "recovered a state the uninterrupted run never had (kill after sample " << kill_at << ")";
    const int loss = std::max(0, k.last_reported - match);
    tally.worst_loss = std::max(tally.worst_loss, loss);
    tally.worst_ahead = std::max(tally.worst_ahead, match - k.last_reported);
    EXPECT_EQ(loss, 0) << "samples on screen but not recovered (kill after sample " << kill_at << ")";
    std::printf(
        "%d us every %d samples, kill %d us after sample %d: %s, reported %d, recovered the state after "
        "sample %d; %s\n",
        pace.period_us, pace.burst, delay_us, kill_at, k.finished ? "finished first" : "killed", k.last_reported, match,
        recovered.recovery().message.c_str());
  }
  // Most kills must land before the end, or the test did not test recovery from a kill.
  EXPECT_GE(tally.landed, 5) << "kills landed mid-session in only " << tally.landed << " of " << tally.kills << " runs";
  tally.print("session driver", pace.period_us / 1000.0 / pace.burst);
  RecordProperty("worst_loss_samples", tally.worst_loss);
  RecordProperty("kills_landed", tally.landed);
}

// 8 ms: 125 Hz, a Fastrak's rate with one station; 1 ms; and full speed in bursts of 8 samples with 300 us
// pauses: kills land in the middle of journal writes.
INSTANTIATE_TEST_SUITE_P(Paces, KillDriver, ::testing::Values(Pace{8000, 1}, Pace{1000, 1}, Pace{300, 8}),
                         [](const ::testing::TestParamInfo<Pace>& p) {
                           return "us" + std::to_string(p.param.period_us) + "every" + std::to_string(p.param.burst);
                         });

// --- The session driver with curves: a change of the curve network after every fifth sample (strokes,
// undos, redos, a replace), killed like the paint alone; the recovered paint and curves must be the state
// after the last sample reported, or a later one, and the curve undo history that state's.

TEST(KillDriverCurves, RecoveryAfterSigkillKeepsEveryCurveOnScreen) {
  scanpaint::test::TempDir dir;
  io::write_mesh(test::script_mesh(), dir / "ball.ply");
  SessionOptions fast;
  fast.journal.sync = false;
  Session::create(dir / "ball.ply", dir / "reference.scanpaint", fast);
  std::filesystem::copy_file(dir / "reference.scanpaint", dir / "killed.scanpaint");
  // `at` orders the states: 2 i once sample i is reported (painted, and its curve change made), 2 i - 1 for
  // the states between reports i - 1 and i (an undo or brush change before sample i's paint, or sample i
  // painted before its curve change).
  struct CurveState {
    int at;
    Mesh mesh;
    CurveHistory curves;
  };
  std::vector<CurveState> states;
  {
    Session reference(dir / "reference.scanpaint", fast);
    CurveHistory model;
    for (int i = 0; i < kSamples; ++i) {
      test::script_step(reference, i, [&] { states.push_back({2 * i - 1, reference.mesh(), model}); });
      states.push_back({i % 5 == 4 ? 2 * i - 1 : 2 * i, reference.mesh(), model});
      if (i % 5 == 4) {
        test::curve_op(reference, model, i / 5);
        states.push_back({2 * i, reference.mesh(), model});
      }
    }
  }
  int landed = 0, curve_records = 0;
  int delay_us = 0;
  for (int kill_at : {24, 57, 99, 141, 188}) {
    delay_us = (delay_us + 700) % 1300;
    std::filesystem::remove(dir / "killed.scanpaint.journal");
    const Killed k = run_and_kill({SCANPAINT_KILL_DRIVER_PATH, (dir / "killed.scanpaint").string(),
                                   std::to_string(kSamples), "1000", "1", "curves"},
                                  driver_report, kill_at, delay_us);
    if (!k.finished) ++landed;
    ASSERT_GE(k.last_reported, kill_at);
    Session recovered(dir / "killed.scanpaint", fast);
    ASSERT_TRUE(recovered.recovery().replayed) << recovered.recovery().message;
    curve_records += static_cast<int>(recovered.recovery().journal.curve_records);
    // The recovered paint and curves (with their undo history) are one state of the uninterrupted run's, at
    // or after the last sample reported: nothing on screen was lost.
    int match = -2;
    for (const CurveState& state : states)
      if (state.at >= 2 * k.last_reported && recovered.curves() == state.curves &&
          identical(recovered.mesh(), state.mesh)) {
        match = state.at / 2;
        break;
      }
    EXPECT_GE(match, k.last_reported) << "kill after sample " << kill_at << ": reported " << k.last_reported
                                      << ", the recovered paint and curves are no state at or after it";
    std::printf("curves: kill %d us after sample %d: %s, reported %d, recovered the state after sample %d; %s\n",
                delay_us, kill_at, k.finished ? "finished first" : "killed", k.last_reported, match,
                recovered.recovery().message.c_str());
  }
  EXPECT_GE(landed, 3) << "kills landed mid-session in only " << landed << " of 5 runs";
  EXPECT_GT(curve_records, 0);
}

// --- The real painting process: `scanpaint replay --project` on a POSES.csv.

#ifdef SCANPAINT_CLI_PATH

constexpr int kStrokes = 8;

// Strokes of 20 pressed samples over the ball, each followed by a released one. Times advance by
// `period_s` per sample, with a pause of `pause_s` after every `burst` samples (--realtime follows them).
std::vector<tracking::PoseSample> replay_log(double period_s, int burst, double pause_s) {
  std::vector<tracking::PoseSample> samples;
  double t = 0;
  int n = 0;
  for (int stroke = 0; stroke < kStrokes; ++stroke) {
    for (int i = 0; i <= test::kSamplesPerStroke; ++i) {
      const paint::BrushPose pose = test::script_pose(stroke * test::kSamplesPerStroke + i);
      tracking::PoseSample s;
      s.t_s = t;
      s.position = pose.tip.cast<double>();
      s.orientation = pose.orientation.cast<double>();
      s.pressed = i < test::kSamplesPerStroke;
      samples.push_back(s);
      t += period_s;
      if (++n % burst == 0) t += pause_s;
    }
  }
  return samples;
}

// What `scanpaint replay --project` does with the log, in this process: the state after every row.
std::vector<State> reference_states(const std::filesystem::path& project, const std::filesystem::path& brush_file,
                                    const std::filesystem::path& poses) {
  SessionOptions options;
  options.journal.sync = false;
  options.canvas.undo_budget_bytes = 0;
  Session s(project, options);
  s.set_brush(paint::read_brush_file(brush_file, bounds(s.mesh()).diagonal()));
  std::vector<State> states;
  bool in_stroke = false;
  const Similarity mesh_from_tracker;  // no --registration: as the command maps poses
  for (const tracking::PoseSample& sample : tracking::read_pose_log(poses)) {
    if (!sample.pressed) {
      s.end_stroke();
      in_stroke = false;
    } else {
      if (!in_stroke) s.end_stroke();
      in_stroke = true;
      paint::BrushPose pose;
      pose.tip = mesh_from_tracker.apply(sample.position).cast<float>();
      pose.orientation = (mesh_from_tracker.rotation * sample.orientation).normalized().cast<float>();
      s.paint(pose);
    }
    states.push_back({static_cast<int>(states.size()), s.mesh()});
  }
  return states;
}

std::optional<int> replay_report(const std::string& line) {
  if (!line.starts_with("sample ")) return std::nullopt;
  return std::stoi(line.substr(7));
}

struct ReplayPace {
  double period_ms;
  int burst;
  double pause_ms;
};

class KillReplay : public ::testing::TestWithParam<ReplayPace> {};

TEST_P(KillReplay, RecoveredProjectMatchesTheUninterruptedReplay) {
  const ReplayPace pace = GetParam();
  scanpaint::test::TempDir dir;
  io::write_mesh(test::script_mesh(), dir / "ball.ply");
  paint::Brush brush = test::script_brush(1);
  test::write_bytes(dir / "brush.json", paint::brush_to_json(brush));
  const auto log = replay_log(pace.period_ms / 1000, pace.burst, pace.pause_ms / 1000);
  tracking::write_pose_log(log, dir / "poses.csv");
  const int rows = static_cast<int>(log.size());
  SessionOptions fast;
  fast.journal.sync = false;
  Session::create(dir / "ball.ply", dir / "base.scanpaint", fast);
  std::filesystem::copy_file(dir / "base.scanpaint", dir / "reference.scanpaint");
  const std::vector<State> states =
      reference_states(dir / "reference.scanpaint", dir / "brush.json", dir / "poses.csv");
  ASSERT_EQ(static_cast<int>(states.size()), rows);
  ASSERT_FALSE(identical(states.front().mesh, states.back().mesh)) << "the log paints nothing";

  const std::string cli = scanpaint::test::cli_path();
  const auto replay_args = [&](const std::filesystem::path& project) {
    return std::vector<std::string>{cli,          "replay",
                                    "--project",  project.string(),
                                    "--poses",    (dir / "poses.csv").string(),
                                    "--brush",    (dir / "brush.json").string(),
                                    "--realtime", "--echo-samples"};
  };

  // The uninterrupted replay (making its project from the mesh) ends saved, with the reference's state.
  {
    auto args = replay_args(dir / "full.scanpaint");
    args.insert(args.end(), {"--mesh", (dir / "ball.ply").string()});
    const auto r = scanpaint::test::run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(identical(load_project(dir / "full.scanpaint").mesh, states.back().mesh));
    const auto journal = inspect_journal(dir / "full.scanpaint");
    ASSERT_TRUE(journal);
    EXPECT_EQ(journal->change_records, 0u) << "the saved project's journal should be empty";
  }

  Tally tally;
  const double period_ms = pace.period_ms + pace.pause_ms / pace.burst;
  const int spread_us = std::max(1, static_cast<int>(1300 * period_ms));
  int delay_us = 0;
  for (int kill_at : {15, 47, 83, 120, 151}) {
    delay_us = (delay_us + 700) % spread_us;
    std::filesystem::copy_file(dir / "base.scanpaint", dir / "killed.scanpaint",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::remove(dir / "killed.scanpaint.journal");
    const Killed k = run_and_kill(replay_args(dir / "killed.scanpaint"), replay_report, kill_at, delay_us);
    ++tally.kills;
    if (!k.finished) ++tally.landed;
    ASSERT_GE(k.last_reported, kill_at);
    if (k.finished) continue;  // it saved; nothing to recover (counted against the landed kills above)
    const auto journal = inspect_journal(dir / "killed.scanpaint");
    ASSERT_TRUE(journal) << "no journal beside the killed replay's project";
    if (!journal->clean()) ++tally.torn;

    // The next run recovers and says what it found.
    const auto r = scanpaint::test::run({cli, "replay", "--project", (dir / "killed.scanpaint").string(), "--recover"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("recovered"), std::string::npos) << r.out;
    const Mesh recovered = load_project(dir / "killed.scanpaint").mesh;
    const int match = match_state(recovered, states, k.last_reported);
    ASSERT_GE(match, -1) << "recovered a state the uninterrupted replay never had (kill after row " << kill_at << ")";
    const int loss = std::max(0, k.last_reported - match);
    tally.worst_loss = std::max(tally.worst_loss, loss);
    tally.worst_ahead = std::max(tally.worst_ahead, match - k.last_reported);
    EXPECT_EQ(loss, 0) << "rows on screen but not recovered (kill after row " << kill_at << ")";
    std::printf("replay at %.1f ms, kill %d us after row %d: reported %d, recovered the state after row %d; %s",
                pace.period_ms, delay_us, kill_at, k.last_reported, match, r.out.c_str());
  }
  EXPECT_GE(tally.landed, 4) << "kills landed mid-replay in only " << tally.landed << " of " << tally.kills << " runs";
  tally.print("scanpaint replay --project", period_ms);
  RecordProperty("worst_loss_samples", tally.worst_loss);
  RecordProperty("kills_landed", tally.landed);
}

// 4 ms per row (250 Hz); and full speed with a 0.3 ms pause every 8 rows.
INSTANTIATE_TEST_SUITE_P(Paces, KillReplay, ::testing::Values(ReplayPace{4, 1, 0}, ReplayPace{0, 8, 0.3}),
                         [](const ::testing::TestParamInfo<ReplayPace>& p) {
                           return p.param.period_ms > 0 ? std::string("ms4") : std::string("bursts");
                         });

#endif

}  // namespace
}  // namespace scanpaint::session
