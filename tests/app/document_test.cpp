// The document on its own (no window, no renderer): save and reopen, a crash's journal offered and
// replayed or set aside, and what its observers hear; then the same recovery through a Painter on the null
// renderer, whose first frame uploads the replayed mesh whole.
#include "app/document.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "app/painter.h"
#include "core/errors.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

constexpr Rgba8 kDocRed{255, 0, 0, 255};

std::size_t red_vertices(const std::vector<Rgba8>& colors) {
  std::size_t n = 0;
  for (const Rgba8& c : colors) n += c == kDocRed;
  return n;
}

// A pose above the sphere's north pole, pointing at it.
paint::BrushPose north_pose() { return paint::BrushPose::pointing({0, 0, 1.02f}, {0, 0, -1}); }
paint::BrushPose east_pose() { return paint::BrushPose::pointing({1.02f, 0, 0}, {-1, 0, 0}); }

struct DocumentFixture : ::testing::Test {
  test::TempDir dir_;
  MessageLog messages_;

  // A document on a white sphere with the default (solid red) brush.
  void open_sphere(Document& document) {
    document.session_options.journal.sync = false;
    Mesh sphere = test::icosphere(3);
    sphere.colors.assign(sphere.vertex_count(), Rgba8{255, 255, 255, 255});
    ASSERT_TRUE(document.set_mesh(std::move(sphere), dir_ / "ball.ply"));
  }
};

using DocumentTest = DocumentFixture;

TEST_F(DocumentTest, SavedPaintReopensWithNothingToRecover) {
  std::vector<Rgba8> painted;
  {
    Document document(messages_);
    open_sphere(document);
    ASSERT_TRUE(document.paint(north_pose()));
    document.end_stroke();
    EXPECT_TRUE(document.modified());
    ASSERT_TRUE(document.save());
    EXPECT_FALSE(document.modified());
    painted = document.mesh().colors;
  }
  ASSERT_GT(red_vertices(painted), 0u);
  Document reopened(messages_);
  reopened.session_options.journal.sync = false;
  ASSERT_TRUE(reopened.open(dir_ / "ball.scanpaint"));
  EXPECT_FALSE(reopened.recovery_offer());
  ASSERT_TRUE(reopened.has_mesh());
  EXPECT_FALSE(reopened.modified());
  EXPECT_EQ(reopened.mesh().colors, painted);
  EXPECT_EQ(reopened.undo_depth(), 0u) << "a saved project starts a fresh history";
}

// Dropped without saving (a crash stand-in): the next opening offers the journal and opens nothing until
// recover() decides. Replay gives exactly the colours that were on screen, undoable stroke by stroke.
TEST_F(DocumentTest, ACrashsJournalIsOfferedAndReplayGivesWhatWasOnScreen) {
  std::vector<Rgba8> after_first, on_screen;
  std::vector<Rgba8> unpainted;
  {
    Document crashed(messages_);
    open_sphere(crashed);
    ASSERT_TRUE(crashed.save());  // the project holds the white sphere
    unpainted = crashed.mesh().colors;
    ASSERT_TRUE(crashed.paint(north_pose()));
    crashed.end_stroke();
    after_first = crashed.mesh().colors;
    ASSERT_TRUE(crashed.paint(east_pose()));
    crashed.end_stroke();
    on_screen = crashed.mesh().colors;
  }
  ASSERT_NE(after_first, on_screen);
  Document document(messages_);
  document.session_options.journal.sync = false;
  ASSERT_TRUE(document.open(dir_ / "ball.scanpaint"));
  ASSERT_TRUE(document.recovery_offer());
  EXPECT_FALSE(document.has_mesh()) << "nothing opens before the decision";
  EXPECT_EQ(document.recovery_offer()->project, dir_ / "ball.scanpaint");
  EXPECT_NE(document.recovery_offer()->summary.find("were not saved"), std::string::npos);

  ASSERT_TRUE(document.recover(session::Recovery::replay));
  EXPECT_FALSE(document.recovery_offer());
  ASSERT_TRUE(document.has_mesh());
  EXPECT_TRUE(document.modified()) << "replayed changes are not saved yet";
  EXPECT_EQ(document.mesh().colors, on_screen);
  ASSERT_TRUE(document.undo());
  EXPECT_EQ(document.mesh().colors, after_first);
  ASSERT_TRUE(document.undo());
  EXPECT_EQ(document.mesh().colors, unpainted);
}

// Set aside: the saved project opens as it was and the journal is renamed beside it, not deleted, so the
// next opening offers nothing.
TEST_F(DocumentTest, SettingTheJournalAsideOpensTheSavedProjectAndKeepsTheJournal) {
  std::vector<Rgba8> saved;
  {
    Document crashed(messages_);
    open_sphere(crashed);
    ASSERT_TRUE(crashed.save());
    saved = crashed.mesh().colors;
    ASSERT_TRUE(crashed.paint(north_pose()));
  }
  Document document(messages_);
  document.session_options.journal.sync = false;
  ASSERT_TRUE(document.open(dir_ / "ball.scanpaint"));
  ASSERT_TRUE(document.recovery_offer());
  ASSERT_TRUE(document.recover(session::Recovery::discard));
  ASSERT_TRUE(document.has_mesh());
  EXPECT_EQ(document.mesh().colors, saved);
  EXPECT_FALSE(document.modified());
  bool set_aside = false;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path()))
    set_aside |= entry.path().filename().string().find(".journal") != std::string::npos &&
                 entry.path().filename().string() != "ball.scanpaint.journal";
  EXPECT_TRUE(set_aside) << "the journal is kept beside the project under another name";

  Document again(messages_);
  again.session_options.journal.sync = false;
  ASSERT_TRUE(again.open(dir_ / "ball.scanpaint"));
  EXPECT_FALSE(again.recovery_offer());
}

struct RecordingObserver final : DocumentObserver {
  std::vector<std::string> heard;
  std::size_t changed_vertices = 0;
  void document_opened(Document&) override { heard.push_back("opened"); }
  void document_closing(Document&) override { heard.push_back("closing"); }
  void mesh_changed(Document&, const paint::ChangeSet* changes) override {
    heard.push_back(changes ? "changed" : "changed all");
    if (changes) changed_vertices += changes->vertices.size();
  }
  void strokes_closed(Document&) override { heard.push_back("strokes closed"); }
};

TEST_F(DocumentTest, ObserversHearOpeningChangesAndStrokeEndsInOrder) {
  Document document(messages_);
  RecordingObserver observer;
  document.add_observer(&observer);
  document.add_observer(&observer);  // once only
  open_sphere(document);
  ASSERT_TRUE(document.paint(north_pose()));
  document.end_stroke();
  ASSERT_TRUE(document.undo());
  ASSERT_TRUE(document.save());
  EXPECT_EQ(observer.heard, (std::vector<std::string>{"opened", "changed", "strokes closed", "strokes closed",
                                                      "changed", "strokes closed"}));
  EXPECT_GT(observer.changed_vertices, 0u);
  // A paint that changes nothing (far from the mesh) tells nobody.
  observer.heard.clear();
  ASSERT_TRUE(document.paint(paint::BrushPose::pointing({0, 0, 50}, {0, 0, -1})));
  EXPECT_TRUE(observer.heard.empty());
  // Discarding closes the document first.
  ASSERT_TRUE(document.discard_changes());
  EXPECT_EQ(observer.heard, std::vector<std::string>{"closing"});
  EXPECT_FALSE(document.has_mesh());
  document.remove_observer(&observer);
  observer.heard.clear();
  open_sphere(document);
  EXPECT_TRUE(observer.heard.empty());
}

// With no document the brush is kept for the next project, and a refused brush changes nothing.
TEST_F(DocumentTest, TheBrushOutlivesTheDocumentAndARefusedOneChangesNothing) {
  Document document(messages_);
  paint::Brush blue;
  blue.source = std::make_shared<paint::SolidColor>(Rgba8{0, 0, 255, 255});
  document.set_brush(blue);
  paint::Brush broken = blue;
  broken.shape.radius = -1;
  EXPECT_THROW(document.set_brush(broken), InvalidInput);
  open_sphere(document);
  const auto* source = dynamic_cast<const paint::SolidColor*>(document.brush().source.get());
  ASSERT_NE(source, nullptr);
  EXPECT_EQ(source->color(), (Rgba8{0, 0, 255, 255})) << "a new project starts with the current brush";
  EXPECT_NEAR(document.brush().shape.radius, bounds(document.mesh()).diagonal() / 50, 1e-6f)
      << "sized for its mesh";
  EXPECT_THROW(document.set_brush(broken), InvalidInput);
  EXPECT_GT(document.brush().shape.radius, 0);
}

// Through the painter on the null renderer: the recovered document's first frame uploads the whole mesh,
// and what is uploaded is the replayed paint.
TEST_F(DocumentTest, ARecoveredDocumentIsUploadedWholeOnTheNextFrame) {
  std::vector<Rgba8> on_screen;
  {
    render::NullRenderer renderer;
    Painter crashed(renderer);
    open_sphere(crashed.document());
    ASSERT_TRUE(crashed.document().paint(north_pose()));
    crashed.draw_frame();
    on_screen = crashed.document().mesh().colors;
  }
  render::NullRenderer renderer;
  Painter painter(renderer);
  painter.document().session_options.journal.sync = false;
  ASSERT_TRUE(painter.document().open(dir_ / "ball.scanpaint"));
  ASSERT_TRUE(painter.document().recovery_offer());
  painter.draw_frame();
  EXPECT_EQ(renderer.uploaded_vertex_count(), 0u) << "nothing to draw before the decision";
  ASSERT_TRUE(painter.document().recover(session::Recovery::replay));
  const FrameStats& frame = painter.draw_frame();
  EXPECT_TRUE(frame.upload.full);
  EXPECT_EQ(renderer.uploaded_vertex_count(), painter.document().mesh().vertex_count());
  EXPECT_EQ(painter.document().mesh().colors, on_screen);
  // A later paint uploads only the vertices it changed.
  ASSERT_TRUE(painter.document().paint(east_pose()));
  const FrameStats& next = painter.draw_frame();
  EXPECT_FALSE(next.upload.full);
  EXPECT_GT(next.upload.bytes, 0u);
  EXPECT_EQ(next.samples_painted, 1u);
}

}  // namespace
}  // namespace scanpaint::app
