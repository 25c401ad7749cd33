// The painter's volume dialog on a window-less ImGui context: a NRRD ball becomes a PLY beside it, handed
// back to be opened like a mesh.
#include "app/volume_dialog.h"

#include <gtest/gtest.h>
#include <imgui.h>
#include <imgui_internal.h>

#include <cmath>
#include <fstream>

#include "imgui_context.h"
#include "core/errors.h"
#include "io/mesh_io.h"
#include "support/temp_dir.h"
#include "volume/mesh_from_volume.h"
#include "volume/smoothing.h"
#include "volume/volume_io.h"

namespace scanpaint::app {
namespace {

class VolumeDialogTest : public test_support::ImGuiContextTest {
 protected:
  void volume_frame() {
    ImGui::NewFrame();
    if (auto path = dialog_.draw(messages_)) opened_ = *path;
    ImGui::Render();
  }
  test::TempDir dir_;
  VolumeDialog dialog_;
  MessageLog messages_;
  std::optional<std::filesystem::path> opened_;
};

TEST_F(VolumeDialogTest, MakesTheMeshBesideTheVolumeAndHandsItBack) {
  const std::filesystem::path nrrd = dir_ / "ball.nrrd";
  {
    std::ofstream out(nrrd, std::ios::binary);
    out << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 16 16 16\nencoding: raw\nspace: LPS\n"
           "space directions: (0.5,0,0) (0,0.5,0) (0,0,0.5)\n\n";
    for (int z = 0; z < 16; ++z)
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) out.put(std::hypot(x - 7.5, y - 7.5, z - 7.5) < 5 ? char(200) : char(10));
  }
  dialog_.begin(nrrd);
  ASSERT_TRUE(dialog_.is_open());
  volume_frame();
  volume_frame();
  ImGuiWindow* window = ImGui::FindWindowByName("Volume to mesh");
  ASSERT_NE(window, nullptr);
  EXPECT_FALSE(opened_) << "drawing the dialog makes nothing";
  ImGui::ActivateItem(ImHashStr("Make mesh and open", 0, window->ID));
  volume_frame();
  volume_frame();
  ASSERT_TRUE(opened_) << (messages_.messages().empty() ? "" : messages_.messages().back().text);
  const float iso = volume::suggested_iso(volume::read_volume(nrrd));
  EXPECT_GT(iso, 10);
  EXPECT_LT(iso, 200);
  EXPECT_EQ(*opened_, volume::mesh_path_for_volume(nrrd, iso));
  EXPECT_FALSE(dialog_.is_open());
  const volume::SurfaceSummary s = volume::summarize_surface(io::read_mesh(*opened_));
  EXPECT_TRUE(s.closed);
  EXPECT_EQ(s.genus, 0);
}

TEST_F(VolumeDialogTest, UnreadableVolumeThrowsAndStaysClosed) {
  std::ofstream(dir_ / "bad.nii") << "no";
  EXPECT_THROW(dialog_.begin(dir_ / "bad.nii"), IoError);
  EXPECT_FALSE(dialog_.is_open());
  volume_frame();
}

}  // namespace
}  // namespace scanpaint::app
