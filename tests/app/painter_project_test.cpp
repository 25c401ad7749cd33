// The painter's document is a project: every change is journaled, a painter dropped without saving (a
// crash stand-in) leaves a journal whose changes the next opening offers to replay (bit-identical) or set
// aside, Ctrl+S saves and clears the journal, and a failed save loses nothing.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "app/painter.h"
#include "support/grid_scene.h"
#include "io/mesh_io.h"
#include "render/null_renderer.h"
#include "session/project.h"
#include "session/session.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

using test::facing_grid;
using test::kRed;
using test::kWhite;

constexpr int kSize = 300;

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

::testing::AssertionResult identical(const Mesh& a, const Mesh& b) {
  if (!same_bytes(a.positions, b.positions)) return ::testing::AssertionFailure() << "positions differ";
  if (!same_bytes(a.triangles, b.triangles)) return ::testing::AssertionFailure() << "triangles differ";
  if (!same_bytes(a.normals, b.normals)) return ::testing::AssertionFailure() << "normals differ";
  if (!same_bytes(a.colors, b.colors)) return ::testing::AssertionFailure() << "colours differ";
  if (!same_bytes(a.materials, b.materials)) return ::testing::AssertionFailure() << "materials differ";
  return ::testing::AssertionSuccess();
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool has_message(const Painter& painter, const std::string& text) {
  for (const Message& m : painter.messages().messages())
    if (m.text.find(text) != std::string::npos) return true;
  return false;
}

// A painter looking straight at the grid, with a red brush; paints strokes with the mouse.
struct Scene {
  render::NullRenderer renderer;
  Painter painter{renderer};
  Scene() {
    painter.document().session_options.journal.sync = false;
    painter.view().set_viewport(kSize, kSize);
  }
  void aim() {
    painter.view().camera.elevation_deg = 0;
    painter.view().camera.azimuth_deg = 0;
    painter.draw_frame();
  }
  void red_brush(float radius) {
    paint::Brush brush = painter.brushes().brush();
    brush.shape.radius = radius;
    brush.source = std::make_shared<paint::SolidColor>(kRed);
    ASSERT_TRUE(painter.brushes().set_brush(brush));
  }
  void drag(float x0, float y0, float x1, float y1, int steps) {
    painter.tools().mouse_move(x0, y0);
    painter.tools().mouse_button(MouseButton::left, true, x0, y0, 0);
    for (int i = 1; i <= steps; ++i) {
      const float s = static_cast<float>(i) / static_cast<float>(steps);
      painter.tools().mouse_move(x0 + s * (x1 - x0), y0 + s * (y1 - y0));
    }
    painter.tools().mouse_button(MouseButton::left, false, x1, y1, 0);
  }
};

std::size_t count(const Mesh& mesh, Rgba8 colour) {
  std::size_t n = 0;
  for (const Rgba8& c : mesh.colors) n += c == colour;
  return n;
}

// Paints two strokes (the second unfinished: the "crash" comes mid-stroke) into a new project made from
// grid.ply and drops the painter without saving; returns the mesh as it was on screen.
Mesh paint_and_crash(const test::TempDir& dir) {
  io::write_mesh(facing_grid(), dir / "grid.ply");
  Scene scene;
  EXPECT_TRUE(scene.painter.document().open(dir / "grid.ply"));
  EXPECT_EQ(scene.painter.document().path(), dir / "grid.scanpaint");
  EXPECT_TRUE(has_message(scene.painter, "new project"));
  scene.aim();
  scene.red_brush(0.1f);
  scene.drag(100, 150, 200, 170, 12);
  scene.painter.tools().mouse_move(150, 100);
  scene.painter.tools().mouse_button(MouseButton::left, true, 150, 100, 0);
  scene.painter.tools().mouse_move(150, 130);
  EXPECT_TRUE(scene.painter.document().modified());
  EXPECT_GT(count(scene.painter.document().mesh(), kRed), 100u);
  return scene.painter.document().mesh();
}  // the painter goes without saving, as in a crash (the journal is all that is left)

TEST(PainterProject, ReopeningAfterACrashOffersRecoveryAndReplayIsBitIdentical) {
  test::TempDir dir;
  const Mesh on_screen = paint_and_crash(dir);
  EXPECT_EQ(count(session::load_project(dir / "grid.scanpaint").mesh, kRed), 0u) << "nothing was saved";

  // Opening the mesh again finds its project and, in it, the unsaved changes.
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
  EXPECT_TRUE(has_message(scene.painter, "already exists"));
  ASSERT_TRUE(scene.painter.document().recovery_offer());
  EXPECT_FALSE(scene.painter.document().has_mesh()) << "the document waits for the decision";
  const RecoveryOffer& offer = *scene.painter.document().recovery_offer();
  EXPECT_EQ(offer.project, dir / "grid.scanpaint");
  EXPECT_GT(offer.journal.change_records, 0u);
  EXPECT_NE(offer.summary.find("not saved"), std::string::npos) << offer.summary;

  ASSERT_TRUE(scene.painter.document().recover(session::Recovery::replay));
  EXPECT_FALSE(scene.painter.document().recovery_offer());
  ASSERT_TRUE(scene.painter.document().has_mesh());
  EXPECT_TRUE(identical(scene.painter.document().mesh(), on_screen));
  EXPECT_TRUE(scene.painter.document().modified()) << "recovered changes are not in the project file yet";
  // The brush comes back with the paint.
  EXPECT_FLOAT_EQ(scene.painter.brushes().brush().shape.radius, 0.1f);
  ASSERT_TRUE(scene.painter.brushes().brush_color());
  EXPECT_EQ(*scene.painter.brushes().brush_color(), kRed);
  // The whole recovered mesh goes to the GPU.
  EXPECT_TRUE(scene.painter.draw_frame().upload.full);
}

TEST(PainterProject, SetAsideKeepsTheSavedProjectAndTheJournalFile) {
  test::TempDir dir;
  paint_and_crash(dir);
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));  // the project itself, this time
  ASSERT_TRUE(scene.painter.document().recovery_offer());
  ASSERT_TRUE(scene.painter.document().recover(session::Recovery::discard));
  EXPECT_EQ(count(scene.painter.document().mesh(), kRed), 0u);
  EXPECT_EQ(count(scene.painter.document().mesh(), kWhite), scene.painter.document().mesh().vertex_count());
  EXPECT_FALSE(scene.painter.document().modified());
  // Moved beside the project, not deleted.
  int set_aside = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    set_aside += e.path().filename().string().starts_with("grid.scanpaint.journal.set-aside-");
  EXPECT_EQ(set_aside, 1);
  // And not offered again.
  Scene again;
  ASSERT_TRUE(again.painter.document().open(dir / "grid.scanpaint"));
  EXPECT_FALSE(again.painter.document().recovery_offer());
  EXPECT_TRUE(again.painter.document().has_mesh());
}

TEST(PainterProject, ControlSSavesTheProjectAndClearsTheJournal) {
  test::TempDir dir;
  io::write_mesh(facing_grid(), dir / "grid.ply");
  Mesh painted;
  {
    Scene scene;
    ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
    scene.aim();
    scene.red_brush(0.1f);
    scene.drag(100, 150, 200, 170, 12);
    ASSERT_TRUE(scene.painter.document().modified());
    scene.painter.tools().key(Key::s, modifier::kControl);
    EXPECT_FALSE(scene.painter.document().modified());
    EXPECT_TRUE(has_message(scene.painter, "saved"));
    const auto journal = session::inspect_journal(dir / "grid.scanpaint");
    ASSERT_TRUE(journal);
    EXPECT_EQ(journal->change_records, 0u);
    EXPECT_EQ(journal->settings_records, 0u);
    painted = scene.painter.document().mesh();
    EXPECT_TRUE(identical(session::load_project(dir / "grid.scanpaint").mesh, painted));
  }
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
  EXPECT_FALSE(scene.painter.document().recovery_offer());
  ASSERT_TRUE(scene.painter.document().has_mesh());
  EXPECT_TRUE(identical(scene.painter.document().mesh(), painted));
  EXPECT_FALSE(scene.painter.document().modified());
}

TEST(PainterProject, OpeningTheOpenProjectAgainKeepsItsSession) {
  test::TempDir dir;
  io::write_mesh(facing_grid(), dir / "grid.ply");
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
  scene.aim();
  scene.red_brush(0.1f);
  scene.drag(100, 150, 200, 170, 12);
  const Mesh painted = scene.painter.document().mesh();
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));
  EXPECT_TRUE(has_message(scene.painter, "open already"));
  EXPECT_FALSE(scene.painter.document().recovery_offer()) << "its own journal is not a crashed session's";
  EXPECT_TRUE(identical(scene.painter.document().mesh(), painted));
  EXPECT_TRUE(scene.painter.document().modified());
}

TEST(PainterProject, RegistrationAndTrackerSettingsAreJournaledAndRecovered) {
  test::TempDir dir;
  io::write_mesh(facing_grid(), dir / "grid.ply");
  Similarity placed;
  placed.scale = 0.05;
  placed.translation = Vec3d(0.25, -0.5, 0.125);
  {
    Scene scene;
    ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
    registration::RegistrationRecord record;
    record.mesh_from_tracker = placed;
    record.method = "horn";
    record.tracker_units = LengthUnit::cm;
    registration::write_registration(record, dir / "reg.json");
    ASSERT_TRUE(scene.painter.document().wizard_load(dir / "reg.json"));
    session::TrackerSettings tracker = *scene.painter.document().project_tracker();
    tracker.source = "opentrack";
    tracker.device = "192.168.1.7:4243";
    ASSERT_TRUE(scene.painter.document().set_project_tracker(tracker));
    EXPECT_TRUE(scene.painter.document().modified()) << "settings changes are unsaved changes too";
  }  // no paint, no save
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));
  ASSERT_TRUE(scene.painter.document().recovery_offer()) << "settings alone are worth recovering";
  ASSERT_TRUE(scene.painter.document().recover(session::Recovery::replay));
  ASSERT_TRUE(scene.painter.document().wizard()->has_alignment());
  EXPECT_TRUE(scene.painter.document().wizard()->mesh_from_tracker().matrix().isApprox(placed.matrix(), 1e-12));
  EXPECT_EQ(scene.painter.document().tracker_units, LengthUnit::cm);
  EXPECT_EQ(scene.painter.document().project_tracker()->device, "192.168.1.7:4243");
  // Refused settings leave the project as it was (so that it still saves).
  session::TrackerSettings bad = *scene.painter.document().project_tracker();
  bad.replay_speed = std::nan("");
  EXPECT_FALSE(scene.painter.document().set_project_tracker(bad));
  EXPECT_EQ(scene.painter.document().project_tracker()->replay_speed, 1.0);
  EXPECT_TRUE(scene.painter.document().save());
}

TEST(PainterProject, TheUpAxisIsKeptInTheProjectAndRecoveredFromTheJournal) {
  test::TempDir dir;
  io::write_mesh(facing_grid(), dir / "grid.ply");
  {
    Scene scene;
    ASSERT_TRUE(scene.painter.document().open(dir / "grid.ply"));
    EXPECT_EQ(scene.painter.up_axis(), render::UpAxis::pos_y) << "a new project is +Y up, as glTF";
    scene.painter.set_up_axis(render::UpAxis::pos_z);
    EXPECT_EQ(scene.painter.view().camera.up, render::UpAxis::pos_z);
    EXPECT_TRUE(scene.painter.document().modified());
    ASSERT_TRUE(scene.painter.document().save());
  }
  {
    Scene scene;
    ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));
    EXPECT_FALSE(scene.painter.document().recovery_offer());
    EXPECT_EQ(scene.painter.up_axis(), render::UpAxis::pos_z) << "saved and reopened";
    EXPECT_EQ(session::load_project(dir / "grid.scanpaint").view.up_axis, "z");
    scene.painter.set_up_axis(render::UpAxis::neg_x);
  }  // no save: the change is only in the journal
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));
  ASSERT_TRUE(scene.painter.document().recovery_offer());
  ASSERT_TRUE(scene.painter.document().recover(session::Recovery::replay));
  EXPECT_EQ(scene.painter.up_axis(), render::UpAxis::neg_x) << "recovered from the journal";
}

// A project written before the up axis was kept (the version-1 seed) opens with +Y up.
TEST(PainterProject, AnOldProjectOpensWithYUp) {
  test::TempDir dir;
  const auto seed = std::filesystem::path(SCANPAINT_SOURCE_DIR) / "fuzz" / "corpus" / "project" / "full-v1.scanpaint";
  ASSERT_TRUE(std::filesystem::exists(seed)) << seed;
  EXPECT_EQ(read_bytes(seed).find("\"view\""), std::string::npos) << "the seed predates the view key";
  std::filesystem::copy_file(seed, dir / "old.scanpaint");
  EXPECT_EQ(session::load_project(dir / "old.scanpaint").view.up_axis, "y");
  Scene scene;
  scene.painter.view().camera.up = render::UpAxis::neg_z;  // left from some earlier document
  ASSERT_TRUE(scene.painter.document().open(dir / "old.scanpaint"));
  EXPECT_EQ(scene.painter.up_axis(), render::UpAxis::pos_y);
}

TEST(PainterProject, ASaveIntoADirectoryThatBecameReadOnlyShowsAnErrorAndLosesNothing) {
  test::TempDir dir;
  io::write_mesh(facing_grid(), dir / "grid.ply");
  const std::filesystem::path expected = dir / "expected.colours";
  // The child paints, loses the right to write the directory (root ignores permissions, so it becomes
  // nobody; the journal is open already) and tries to save.
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    int code = 0;
    try {
      Scene scene;
      if (!scene.painter.document().open(dir / "grid.ply")) _exit(3);
      scene.aim();
      scene.red_brush(0.1f);
      scene.drag(100, 150, 200, 170, 12);
      const std::string saved_before = read_bytes(dir / "grid.scanpaint");
      std::ofstream(expected, std::ios::binary).close();
      chmod(expected.c_str(), 0666);
      chmod(dir.path().c_str(), 0555);
      if (geteuid() == 0 && setuid(65534) != 0) _exit(77);
      if (scene.painter.document().save()) _exit(4);
      const Message* error = scene.painter.messages().last_error();
      if (!error || error->text.find("nothing is lost") == std::string::npos) _exit(5);
      if (!scene.painter.document().modified()) _exit(6);
      if (read_bytes(dir / "grid.scanpaint") != saved_before) _exit(7);
      scene.drag(100, 100, 200, 110, 8);  // painting goes on, journaled
      const auto& colours = scene.painter.document().mesh().colors;
      std::ofstream(expected, std::ios::binary)
          .write(reinterpret_cast<const char*>(colours.data()), static_cast<std::streamsize>(colours.size() * 4));
    } catch (...) {
      code = 9;
    }
    std::fflush(nullptr);
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  chmod(dir.path().c_str(), 0700);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "cannot drop privileges";
  ASSERT_EQ(WEXITSTATUS(status), 0) << "3: open, 4: the save did not fail, 5: no error shown, 6: marked saved, "
                                       "7: the project file changed, 9: threw";
  Scene scene;
  ASSERT_TRUE(scene.painter.document().open(dir / "grid.scanpaint"));
  ASSERT_TRUE(scene.painter.document().recover(session::Recovery::replay));
  const auto& colours = scene.painter.document().mesh().colors;
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(colours.data()), colours.size() * 4), read_bytes(expected));
  EXPECT_GT(count(scene.painter.document().mesh(), kRed), 100u);
}

TEST(PainterProject, AMeshInAnUnwritableDirectoryGetsItsProjectInTheStateDirectory) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "scans");
  io::write_mesh(facing_grid(), dir / "scans" / "grid.ply");
  std::filesystem::create_directories(dir / "state");
  chmod((dir / "state").c_str(), 0777);
  chmod(dir.path().c_str(), 0755);
  chmod((dir / "scans").c_str(), 0555);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    if (geteuid() == 0 && setuid(65534) != 0) _exit(77);
    setenv("XDG_STATE_HOME", (dir / "state").c_str(), 1);
    const std::filesystem::path project = Document::project_path_for(dir / "scans" / "grid.ply");
    if (project.parent_path() != dir / "state" / "scanpaint" / "projects") _exit(3);
    if (!project.filename().string().starts_with("grid-")) _exit(4);
    Scene scene;
    if (!scene.painter.document().open(dir / "scans" / "grid.ply")) _exit(5);
    if (scene.painter.document().path() != project || !std::filesystem::exists(project)) _exit(6);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  chmod((dir / "scans").c_str(), 0755);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "cannot drop privileges";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: not in the state directory, 4: badly named, 5: open failed, 6: no project";
  // A writable directory keeps the project beside the mesh.
  EXPECT_EQ(Document::project_path_for(dir / "scans" / "grid.ply"), dir / "scans" / "grid.scanpaint");
}

}  // namespace
}  // namespace scanpaint::app
