// The panels built on a window-less ImGui context over the null renderer: every panel draws, the error
// banner appears, Ctrl+O reaches the file dialog.
#include "app/gui.h"

#include <gtest/gtest.h>

#include <fstream>
#include <imgui.h>
#include <imgui_internal.h>

#include <cstdio>
#include <random>
#include <string>

#include "imgui_context.h"
#include "render/image.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

class GuiTest : public test_support::ImGuiContextTest {
 protected:
  void frame() {
    ImGui::NewFrame();
    gui_.draw(painter_, tracker_);
    ImGui::Render();
  }
  test::TempDir dir_;
  render::NullRenderer renderer_;
  Painter painter_{renderer_};
  TrackerSession tracker_;
  Gui gui_;
};

TEST_F(GuiTest, PanelsDrawWithAndWithoutAMesh) {
  frame();
  ASSERT_NE(ImGui::FindWindowByName("Brush"), nullptr);
  ASSERT_TRUE(painter_.document().set_mesh(test::icosphere(2), dir_ / "ball.ply"));
  frame();
  frame();
  for (const char* name : {"Brush", "Tracker", "Registration", "stats", "Messages"})
    EXPECT_NE(ImGui::FindWindowByName(name), nullptr) << name;
  EXPECT_GT(ImGui::GetDrawData()->TotalVtxCount, 1000);
}

TEST_F(GuiTest, BrushPanelShowsEveryColourSourceWithoutChangingTheBrush) {
  ASSERT_TRUE(painter_.document().set_mesh(test::icosphere(2), dir_ / "ball.ply"));
  render::write_png(render::RgbaImage(4, 4, Rgba8{10, 200, 30, 255}), dir_ / "leaf.png");
  ASSERT_TRUE(painter_.brushes().load_texture(SourceKind::image_texture, dir_ / "leaf.png"));
  for (const SourceKind kind :
       {SourceKind::solid_color, SourceKind::solid_texture, SourceKind::image_texture, SourceKind::volume_texture}) {
    SCOPED_TRACE(to_string(kind));
    BrushSettings s = painter_.brushes().brush_settings();
    s.source = kind;
    set_displacement(s, kind == SourceKind::solid_color);
    set_pressure(s, kind == SourceKind::solid_texture);  // the pressure controls and curves drawn too
    // The volume has no file yet: a draft the panel shows with its error.
    EXPECT_EQ(painter_.brushes().set_brush_settings(s), kind != SourceKind::volume_texture);
    const auto source = painter_.brushes().brush().source;
    const std::size_t depth = painter_.messages().messages().size();
    frame();
    frame();
    EXPECT_EQ(painter_.brushes().brush().source, source) << "drawing the panel alone sets no brush";
    EXPECT_EQ(painter_.brushes().brush_settings().source, kind);
    EXPECT_EQ(painter_.messages().messages().size(), depth);
  }
}

// A dropped or chosen volume goes to the volume dialog (its window appears), an unreadable one to the
// messages, and a mesh to Painter::open.
TEST_F(GuiTest, AVolumeToOpenGoesToTheVolumeDialog) {
  EXPECT_FALSE(gui_.open_if_volume(painter_, dir_ / "scan.ply"));
  std::ofstream(dir_ / "broken.nii") << "not a NIfTI header";
  EXPECT_TRUE(gui_.open_if_volume(painter_, dir_ / "broken.nii"));
  ASSERT_NE(painter_.messages().last_error(), nullptr);
  EXPECT_NE(painter_.messages().last_error()->text.find("broken.nii"), std::string::npos)
      << painter_.messages().last_error()->text;
  {
    std::ofstream out(dir_ / "cube.nrrd", std::ios::binary);
    out << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n";
    for (int i = 0; i < 64; ++i) out.put(static_cast<char>(i));
  }
  EXPECT_TRUE(gui_.open_if_volume(painter_, dir_ / "cube.nrrd"));
  frame();
  frame();
  EXPECT_NE(ImGui::FindWindowByName("Volume to mesh"), nullptr);
}

TEST_F(GuiTest, ErrorsShowAsABanner) {
  frame();
  EXPECT_EQ(ImGui::FindWindowByName("error"), nullptr);
  painter_.document().open("/nonexistent/mesh.ply");
  frame();
  ImGuiWindow* banner = ImGui::FindWindowByName("error");
  ASSERT_NE(banner, nullptr);
  EXPECT_TRUE(banner->Active);
}

TEST_F(GuiTest, ControlOOpensTheFileDialog) {
  ASSERT_TRUE(painter_.document().set_mesh(test::icosphere(1), dir_ / "ball.ply"));
  painter_.tools().key(Key::o, modifier::kControl);
  // Ctrl+O asks the window for its dialog; the window drains the queue and opens it, as here.
  ASSERT_EQ(painter_.commands().queued(), std::vector<Command>{ShowOpenDialogCommand{}});
  for (const Command& c : painter_.commands().drain())
    if (std::holds_alternative<ShowOpenDialogCommand>(c)) gui_.open_mesh_dialog(painter_);
  EXPECT_TRUE(painter_.commands().empty());
  frame();
  frame();
  ImGuiWindow* dialog = ImGui::FindWindowByName("Choose a file");
  ASSERT_NE(dialog, nullptr);
  EXPECT_TRUE(dialog->Active);
}

TEST_F(GuiTest, UnsavedChangesFoundOnOpeningAskForADecision) {
  {
    Painter crashed(renderer_);
    ASSERT_TRUE(crashed.document().set_mesh(test::icosphere(2), dir_ / "ball.ply"));
    ASSERT_TRUE(crashed.document().paint(paint::BrushPose::pointing({0, 0, 1.02f}, {0, 0, -1})));
  }  // gone without saving
  ASSERT_TRUE(painter_.document().open(dir_ / "ball.scanpaint"));
  ASSERT_TRUE(painter_.document().recovery_offer());
  frame();
  frame();
  ImGuiWindow* dialog = ImGui::FindWindowByName("Recover unsaved painting?");
  ASSERT_NE(dialog, nullptr);
  EXPECT_TRUE(dialog->Active);
  EXPECT_FALSE(painter_.commands().pending<RecoverCommand>()) << "nothing is decided until a button is pressed";
}

// Auto on a cylinder (every turn about its axis fits) refuses to guess; the Registration panel names the
// ambiguity, says to add pairs, and its Accept button, showing the confidence, applies the guess.
TEST_F(GuiTest, AnAmbiguousAutoAlignmentIsExplainedAndCanBeAcceptedFromThePanel) {
  painter_.document().session_options.journal.sync = false;
  const Mesh mesh = test::closed_cylinder();
  ASSERT_TRUE(painter_.document().set_mesh(mesh, dir_ / "can.ply"));
  Similarity tracker_from_mesh;
  tracker_from_mesh.scale = 2.5;
  tracker_from_mesh.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()));
  tracker_from_mesh.translation = Vec3d(3, -2, 5);
  std::mt19937 rng(8);
  std::uniform_int_distribution<std::size_t> pick(0, mesh.vertex_count() - 1);
  for (int i = 0; i < 600; ++i)
    painter_.document().wizard()->add_sample(tracker_from_mesh.apply(mesh.positions[pick(rng)].cast<double>()));
  EXPECT_FALSE(painter_.document().wizard_auto(1.0 / tracker_from_mesh.scale)) << "refused, as an error message";
  ASSERT_TRUE(painter_.document().wizard()->has_pending_ambiguous());
  EXPECT_FALSE(painter_.document().wizard()->has_alignment());

  // What the panel shows (ImGui keeps no text to read back: the panel draws exactly this notice).
  const std::optional<AmbiguityNotice> notice = ambiguity_notice(*painter_.document().wizard());
  ASSERT_TRUE(notice);
  EXPECT_EQ(notice->headline, "Ambiguous: nothing was applied.");
  EXPECT_NE(notice->message.find("clearly different orientations fit about equally well"), std::string::npos)
      << notice->message;
  EXPECT_EQ(notice->guidance.rfind("Add pairs", 0), 0u) << notice->guidance;
  char shown[48];
  std::snprintf(shown, sizeof shown, "Accept anyway (confidence %.2f)", *painter_.document().wizard()->pending_ambiguous_confidence());
  EXPECT_EQ(notice->accept_label, shown);
  EXPECT_LT(*painter_.document().wizard()->pending_ambiguous_confidence(), 0.5);
  frame();
  ImGui::SetWindowSize("Registration", ImVec2(420, 740));  // the button within the window, not clipped
  frame();
  EXPECT_FALSE(painter_.document().wizard()->has_alignment()) << "drawing the panel accepts nothing";

  // Press the button (ImGui's remote activation of the item, processed in the next frame).
  ImGuiWindow* panel = ImGui::FindWindowByName("Registration");
  ASSERT_NE(panel, nullptr);
  ImGui::ActivateItem(ImHashStr("###accept_ambiguous", 0, panel->ID));
  frame();
  ASSERT_TRUE(painter_.document().wizard()->has_alignment());
  ASSERT_TRUE(painter_.document().wizard()->record());
  EXPECT_TRUE(painter_.document().wizard()->record()->ambiguous);
  EXPECT_LT(painter_.document().wizard()->record()->confidence.value_or(1.0), 0.5);
  EXPECT_LT(painter_.document().wizard()->record()->rms, 1e-3) << "one of the poses that fit";
  ASSERT_TRUE(painter_.document().session()->project().registration);
  EXPECT_TRUE(painter_.document().session()->project().registration->ambiguous) << "the project keeps it, marked";
  EXPECT_FALSE(ambiguity_notice(*painter_.document().wizard())) << "nothing is pending any more";
  // Accepting again has nothing to accept: an error message, not a throw.
  const std::size_t errors = painter_.messages().error_count();
  EXPECT_FALSE(painter_.document().wizard_accept_ambiguous());
  EXPECT_EQ(painter_.messages().error_count(), errors + 1);
}

// The Tracker panel's station choice, pressed through ImGui: it reaches the painter's live path and the
// project's tracker settings, the other role's station cannot be pressed, and reopening the saved project
// brings the choice back to the painter and to a fresh panel.
TEST_F(GuiTest, TheTrackerPanelPicksTheStationsAndTheProjectKeepsThem) {
  painter_.document().session_options.journal.sync = false;
  ASSERT_TRUE(painter_.document().set_mesh(test::icosphere(2), dir_ / "ball.ply"));
  frame();
  ImGui::SetWindowPos("Tracker", ImVec2(10, 30));
  ImGui::SetWindowSize("Tracker", ImVec2(420, 600));  // every button within the window
  frame();
  ImGuiWindow* panel = ImGui::FindWindowByName("Tracker");
  ASSERT_NE(panel, nullptr);
  const auto press = [&](const char* id) {
    ImGui::ActivateItem(ImHashStr(id, 0, panel->ID));
    frame();
    frame();
  };
  const auto stations = [](const Painter& p) {
    return std::pair(p.stylus().live_path().config().stylus_station, p.stylus().live_path().config().reference_station);
  };
  using Stations = std::pair<int, std::optional<int>>;
  EXPECT_EQ(stations(painter_), Stations(1, std::nullopt));
  frame();
  EXPECT_EQ(stations(painter_), Stations(1, std::nullopt)) << "drawing the panel chooses nothing";

  press("###reference_2");
  EXPECT_EQ(stations(painter_), Stations(1, 2));
  ASSERT_NE(painter_.document().project_tracker(), nullptr);
  EXPECT_EQ(painter_.document().project_tracker()->reference_station, std::optional<int>(2));
  EXPECT_EQ(gui_.tracker_settings.reference_station, std::optional<int>(2));
  EXPECT_TRUE(painter_.document().modified()) << "journaled as a settings change";

  // Station 2 is the object's now: the stylus cannot take it (no change, no error).
  const std::size_t errors = painter_.messages().error_count();
  press("###stylus_2");
  EXPECT_EQ(stations(painter_), Stations(1, 2));
  EXPECT_EQ(painter_.messages().error_count(), errors);
  press("###stylus_3");
  EXPECT_EQ(stations(painter_), Stations(3, 2));
  EXPECT_EQ(painter_.document().project_tracker()->stylus_station, 3);
  ASSERT_TRUE(painter_.document().save());
  const std::filesystem::path project = painter_.document().path();

  {
    Painter reopened(renderer_);
    ASSERT_TRUE(reopened.document().open(project));
    EXPECT_EQ(stations(reopened), Stations(3, 2));
    Gui fresh;
    ImGui::NewFrame();
    fresh.draw(reopened, tracker_);
    ImGui::Render();
    EXPECT_EQ(fresh.tracker_settings.stylus_station, 3);
    EXPECT_EQ(fresh.tracker_settings.reference_station, std::optional<int>(2));
  }

  press("###reference_none");
  EXPECT_EQ(stations(painter_), Stations(3, std::nullopt));
  EXPECT_FALSE(painter_.document().project_tracker()->reference_station);
  EXPECT_EQ(painter_.messages().error_count(), errors);
}

}  // namespace
}  // namespace scanpaint::app
