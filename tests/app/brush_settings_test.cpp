// The brush panel's logic with no window: colour sources built from settings, texture files, the image plane
// and its tool, the presets, and undo of texture and displacement strokes, on the null renderer.
#include "app/brush_settings.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

#include "app/brush_presets.h"
#include "app/painter.h"
#include "core/errors.h"
#include "support/grid_scene.h"
#include "render/image.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

using test::facing_grid;
using test::kWhite;

constexpr Rgba8 kInk{20, 30, 200, 255};
constexpr Rgba8 kGold{230, 190, 40, 255};

paint::SolidTextureOptions checker(float scale) {
  paint::SolidTextureOptions t;
  t.pattern = paint::SolidPattern::checker;
  t.scale = scale;
  t.colors = {kInk, kGold};
  return t;
}

// Independent of SolidTexture: even cells show colors[0].
Rgba8 checker_truth(const Vec3f& p, float scale) {
  const long sum = std::lround(std::floor(p.x() / scale)) + std::lround(std::floor(p.y() / scale)) +
                   std::lround(std::floor(p.z() / scale));
  return sum % 2 == 0 ? kInk : kGold;
}

std::filesystem::path write_test_png(const std::filesystem::path& path, int w, int h, Rgba8 fill) {
  render::write_png(render::RgbaImage(w, h, fill), path);
  return path;
}

TEST(BrushSettings, SolidTextureFromAndToABrush) {
  BrushSettings s;
  s.source = SourceKind::solid_texture;
  s.solid = checker(0.25f);
  const paint::Brush brush = build_brush(s);
  const auto* texture = dynamic_cast<const paint::SolidTexture*>(brush.source.get());
  ASSERT_NE(texture, nullptr);
  for (const Vec3f& p : {Vec3f(0.1f, 0.1f, 0.1f), Vec3f(0.3f, 0.1f, 0.1f), Vec3f(-0.1f, 0.6f, 0.1f)})
    EXPECT_EQ(texture->color_at(0, p), checker_truth(p, 0.25f)) << p.transpose();
  const BrushSettings back = settings_from_brush(brush);
  EXPECT_EQ(back.source, SourceKind::solid_texture);
  EXPECT_EQ(back.solid.scale, 0.25f);
  EXPECT_EQ(back.solid.colors[1], kGold);
}

TEST(BrushSettings, UnusableSettingsNameWhatIsWrong) {
  BrushSettings s;
  s.source = SourceKind::volume_texture;
  try {
    build_brush(s);
    FAIL() << "built a volume texture with no volume";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("volume texture"), std::string::npos) << e.what();
  }
  s.source = SourceKind::image_texture;
  EXPECT_THROW(build_brush(s), InvalidInput);
  s.source = SourceKind::solid_texture;
  s.solid.scale = 0;
  try {
    build_brush(s);
    FAIL() << "built a solid texture of scale 0";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("solid texture"), std::string::npos) << e.what();
  }
  s.source = SourceKind::solid_color;
  set_displacement(s, true);
  s.brush.displace->amount = -1;
  EXPECT_THROW(build_brush(s), InvalidInput);
}

TEST(BrushSettings, SwitchingSourcesKeepsTheImageAndItsPlane) {
  test::TempDir dir;
  BrushSettings s;
  s.image_options.plane.width = 0.5f;
  load_image(s, write_test_png(dir / "wide.png", 8, 2, kGold));
  EXPECT_EQ(s.source, SourceKind::image_texture);
  EXPECT_FLOAT_EQ(s.image_options.plane.height, 0.125f) << "the height follows the image's aspect";
  s.image_options.plane.origin = Vec3f(1, 2, 3);
  s.source = SourceKind::solid_color;
  const paint::Brush solid = build_brush(s);
  BrushSettings back = settings_from_brush(solid, s);
  EXPECT_EQ(back.source, SourceKind::solid_color);
  back.source = SourceKind::image_texture;
  const paint::Brush image = build_brush(back);
  const auto* texture = dynamic_cast<const paint::ImageTexture*>(image.source.get());
  ASSERT_NE(texture, nullptr);
  EXPECT_EQ(texture->options().plane.origin, Vec3f(1, 2, 3));
  EXPECT_EQ(texture->image().width, 8);
  // A brush from elsewhere that holds an image gives its image back.
  const BrushSettings from_image = settings_from_brush(image);
  ASSERT_TRUE(from_image.image);
  EXPECT_EQ(from_image.image->height, 2);
}

TEST(BrushSettings, BadTextureFilesLeaveTheSettingsAlone) {
  test::TempDir dir;
  BrushSettings s;
  EXPECT_THROW(load_image(s, dir / "missing.png"), IoError);
  EXPECT_THROW(load_volume(s, dir / "missing.vol"), IoError);
  { std::ofstream(dir / "garbage.png") << "not an image"; }
  EXPECT_THROW(load_image(s, dir / "garbage.png"), IoError);
  EXPECT_EQ(s.source, SourceKind::solid_color);
  EXPECT_FALSE(s.image);
  EXPECT_FALSE(s.volume);
}

TEST(BrushSettings, PlaneRotationFromNormalAndUp) {
  const Eigen::Matrix3f identity = plane_rotation(Vec3f(0, 0, 2), Vec3f(0, 1, 0)).toRotationMatrix();
  EXPECT_TRUE(identity.isApprox(Eigen::Matrix3f::Identity(), 1e-6f));
  // Facing +x with up +z: right = up × normal = z × x = y.
  const Eigen::Matrix3f r = plane_rotation(Vec3f(1, 0, 0), Vec3f(0, 0.5f, 1)).toRotationMatrix();
  EXPECT_TRUE(r.col(2).isApprox(Vec3f(1, 0, 0), 1e-6f));
  EXPECT_TRUE(r.col(1).isApprox(Vec3f(0, 0.5f, 1).normalized(), 1e-6f));
  EXPECT_TRUE(r.col(0).isApprox(r.col(1).cross(r.col(2)), 1e-6f));
  // Up along the normal: another up is chosen, still perpendicular.
  const Eigen::Matrix3f p = plane_rotation(Vec3f(0, 1, 0), Vec3f(0, 3, 0)).toRotationMatrix();
  EXPECT_NEAR(p.col(1).dot(Vec3f(0, 1, 0)), 0.0f, 1e-6f);
  EXPECT_NEAR(p.determinant(), 1.0f, 1e-5f);
  EXPECT_THROW(plane_rotation(Vec3f::Zero(), Vec3f::UnitY()), InvalidInput);
  EXPECT_THROW(plane_rotation(Vec3f(NAN, 0, 1), Vec3f::UnitY()), InvalidInput);
}

class PainterBrushTest : public ::testing::Test {
 protected:
  void SetUp() override {
    painter_.document().session_options.journal.sync = false;
    painter_.view().set_viewport(kSize, kSize);
    ASSERT_TRUE(painter_.document().set_mesh(facing_grid(), dir_ / "grid.ply"));
    painter_.view().camera.elevation_deg = 0;
    painter_.view().camera.azimuth_deg = 0;
    painter_.draw_frame();
  }

  void drag(float x0, float y0, float x1, float y1, int steps, int modifiers = 0) {
    painter_.tools().mouse_move(x0, y0);
    painter_.tools().mouse_button(MouseButton::left, true, x0, y0, modifiers);
    for (int i = 1; i <= steps; ++i) {
      const float s = static_cast<float>(i) / static_cast<float>(steps);
      painter_.tools().mouse_move(x0 + s * (x1 - x0), y0 + s * (y1 - y0));
    }
    painter_.tools().mouse_button(MouseButton::left, false, x1, y1, modifiers);
  }

  // Loads a test image and makes the settings an image texture with an axis-aligned plane.
  void use_image_texture() {
    BrushSettings s = painter_.brushes().brush_settings();
    s.image_options.plane = paint::TexturePlane{};
    s.image_options.plane.width = 0.8f;
    ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
    ASSERT_TRUE(painter_.brushes().load_texture(SourceKind::image_texture, write_test_png(dir_ / "square.png", 4, 4, kGold)));
    ASSERT_TRUE(painter_.brushes().image_plane());
  }

  const paint::TexturePlane& brush_plane() const {
    const auto* texture = dynamic_cast<const paint::ImageTexture*>(painter_.brushes().brush().source.get());
    EXPECT_NE(texture, nullptr);
    return texture->options().plane;
  }

  static constexpr int kSize = 300;
  test::TempDir dir_;
  render::NullRenderer renderer_;
  Painter painter_{renderer_};
};

TEST_F(PainterBrushTest, CheckerStrokeShowsBothColoursWhereTheTextureSays) {
  BrushSettings s = painter_.brushes().brush_settings();
  s.source = SourceKind::solid_texture;
  s.solid = checker(0.1f);
  s.brush.shape.radius = 0.3f;
  ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
  EXPECT_FALSE(painter_.brushes().brush_color());
  drag(120, 150, 180, 150, 6);
  std::size_t ink = 0, gold = 0;
  const Mesh& mesh = painter_.document().mesh();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (mesh.colors[v] == kWhite) continue;
    // Vertices on cell boundaries may round either way; the rest follow the closed form.
    const Vec3f q = mesh.positions[v] / 0.1f;
    const bool on_boundary = std::abs(q.x() - std::round(q.x())) < 1e-3f || std::abs(q.y() - std::round(q.y())) < 1e-3f;
    if (!on_boundary) {
      EXPECT_EQ(mesh.colors[v], checker_truth(mesh.positions[v], 0.1f)) << v;
    }
    ink += mesh.colors[v] == kInk;
    gold += mesh.colors[v] == kGold;
  }
  EXPECT_GT(ink, 20u);
  EXPECT_GT(gold, 20u);
  // Ctrl+Z takes the whole textured stroke back.
  painter_.tools().key(Key::z, modifier::kControl);
  for (const Rgba8& c : painter_.document().mesh().colors) ASSERT_EQ(c, kWhite);
}

TEST_F(PainterBrushTest, DraftSettingsWithoutAFileKeepTheBrushAndSayWhy) {
  const paint::Brush before = painter_.brushes().brush();
  BrushSettings s = painter_.brushes().brush_settings();
  s.source = SourceKind::volume_texture;
  EXPECT_FALSE(painter_.brushes().set_brush_settings(s));
  EXPECT_EQ(painter_.brushes().brush_settings().source, SourceKind::volume_texture) << "the panel keeps showing the choice";
  EXPECT_NE(painter_.brushes().brush_settings_error().find("no volume file"), std::string::npos);
  EXPECT_EQ(painter_.brushes().brush().source, before.source);
  ASSERT_NE(painter_.messages().last_error(), nullptr);
  EXPECT_FALSE(painter_.brushes().load_texture(SourceKind::volume_texture, dir_ / "missing.vol"));
  EXPECT_NE(painter_.messages().last_error()->text.find("missing.vol"), std::string::npos);

  // A one-voxel tiled volume paints its colour everywhere it reaches.
  io::RgbaVolume volume;
  volume.nx = volume.ny = volume.nz = 1;
  volume.voxels = {kInk};
  io::write_volume_file(volume, dir_ / "ink.vol");
  ASSERT_TRUE(painter_.brushes().load_texture(SourceKind::volume_texture, dir_ / "ink.vol"));
  s = painter_.brushes().brush_settings();
  s.volume_options.wrap = paint::TextureWrap::tile;
  s.volume_options.scale = 0.05f;
  s.brush.shape.radius = 0.1f;
  ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
  EXPECT_TRUE(painter_.brushes().brush_settings_error().empty());
  ASSERT_NE(dynamic_cast<const paint::VolumeTexture*>(painter_.brushes().brush().source.get()), nullptr);
  drag(140, 150, 160, 150, 3);
  std::size_t ink = 0;
  for (const Rgba8& c : painter_.document().mesh().colors) {
    EXPECT_TRUE(c == kWhite || c == kInk);
    ink += c == kInk;
  }
  EXPECT_GT(ink, 20u);
}

TEST_F(PainterBrushTest, PlaneToolMovesTurnsAndScalesThePlaneInClosedForm) {
  use_image_texture();
  painter_.tools().set_tool(Tool::plane);
  const float ppu = painter_.view().camera.pixels_per_unit_at_target(kSize);
  const Eigen::Matrix4f view = painter_.view().camera.view();
  const Vec3f right = view.block<1, 3>(0, 0).transpose(), up = view.block<1, 3>(1, 0).transpose();

  // Drag 40 px right and 30 px down: the origin moves 40 / ppu along right and 30 / ppu down the view's up.
  const std::vector<Rgba8> colors = painter_.document().mesh().colors;
  drag(100, 100, 140, 130, 5);
  EXPECT_EQ(painter_.document().mesh().colors, colors) << "the plane tool does not paint";
  const Vec3f expected = (40 * right - 30 * up) / ppu;
  EXPECT_TRUE(painter_.brushes().image_plane()->origin.isApprox(expected, 1e-4f))
      << painter_.brushes().image_plane()->origin.transpose() << " vs " << expected.transpose();
  EXPECT_TRUE(brush_plane().origin.isApprox(expected, 1e-4f)) << "the brush takes the plane on release";

  // Shift+drag 60 px right turns it by 30 degrees about the view's up (+y here): the normal z goes to
  // (sin 30°, 0, cos 30°).
  drag(100, 100, 160, 100, 4, modifier::kShift);
  const Vec3f normal = painter_.brushes().image_plane()->rotation.normalized() * Vec3f::UnitZ();
  const float a = 30.0f * std::numbers::pi_v<float> / 180.0f;
  EXPECT_TRUE(normal.isApprox(Vec3f(std::sin(a), 0, std::cos(a)), 1e-4f)) << normal.transpose();
  EXPECT_TRUE(painter_.brushes().image_plane()->origin.isApprox(expected, 1e-4f)) << "turning keeps the centre";

  // The wheel scales by 1.1 per step, Ctrl+drag by e per 100 px upwards.
  const float w0 = painter_.brushes().image_plane()->width, h0 = painter_.brushes().image_plane()->height;
  const float camera_distance = painter_.view().camera.distance;
  painter_.tools().scroll(2);
  EXPECT_NEAR(painter_.brushes().image_plane()->width, w0 * 1.21f, 1e-5f);
  EXPECT_NEAR(painter_.brushes().image_plane()->height, h0 * 1.21f, 1e-5f);
  EXPECT_EQ(painter_.view().camera.distance, camera_distance) << "the wheel does not zoom with the plane tool";
  drag(100, 200, 100, 100, 5, modifier::kControl);
  EXPECT_NEAR(painter_.brushes().image_plane()->width, w0 * 1.21f * std::numbers::e_v<float>, 1e-3f);
  EXPECT_NEAR(brush_plane().width, painter_.brushes().image_plane()->width, 1e-6f);
}

TEST_F(PainterBrushTest, PlaceThePlaneUnderTheCursorFacingTheCamera) {
  EXPECT_FALSE(painter_.tools().place_plane_at(150, 150)) << "no image texture yet";
  use_image_texture();
  painter_.view().camera.azimuth_deg = 30;
  painter_.view().camera.elevation_deg = 20;
  // Where the ray through the pixel meets z = 0, solved directly.
  const render::Ray ray = painter_.view().camera.pick_ray(160, 140, kSize, kSize);
  const Vec3f hit = ray.origin - ray.origin.z() / ray.direction.z() * ray.direction;
  painter_.tools().mouse_move(160, 140);
  painter_.tools().key(Key::p, 0);
  const paint::TexturePlane plane = *painter_.brushes().image_plane();
  EXPECT_TRUE(plane.origin.isApprox(hit, 1e-4f)) << plane.origin.transpose() << " vs " << hit.transpose();
  // Facing the eye: the normal is the direction from the target to the eye (azimuth turns it towards +x,
  // elevation raises it).
  const float az = 30 * std::numbers::pi_v<float> / 180, el = 20 * std::numbers::pi_v<float> / 180;
  const Vec3f to_eye(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  const Eigen::Matrix3f r = plane.rotation.normalized().toRotationMatrix();
  EXPECT_TRUE(r.col(2).isApprox(to_eye, 1e-4f)) << r.col(2).transpose();
  EXPECT_NEAR(r.col(0).y(), 0.0f, 1e-5f) << "upright: the image's right stays level";
  EXPECT_GT(r.col(1).y(), 0.0f);
  EXPECT_TRUE(brush_plane().origin.isApprox(hit, 1e-4f));
  // Off the mesh: a warning, the plane stays.
  painter_.view().camera.azimuth_deg = 0;
  painter_.view().camera.elevation_deg = 0;
  EXPECT_FALSE(painter_.tools().place_plane_at(2, 2));
  EXPECT_TRUE(painter_.brushes().image_plane()->origin.isApprox(hit, 1e-4f));
  // Alt+click with the plane tool places it too.
  painter_.tools().set_tool(Tool::plane);
  painter_.tools().mouse_button(MouseButton::left, true, 150, 150, modifier::kAlt);
  painter_.tools().mouse_button(MouseButton::left, false, 150, 150, modifier::kAlt);
  EXPECT_LT(painter_.brushes().image_plane()->origin.norm(), 0.02f);
}

TEST_F(PainterBrushTest, ThePlaneIsDrawnWhileAnImageTextureIsSelected) {
  painter_.draw_frame();
  const std::size_t plain = renderer_.last_overlay().lines.size();
  use_image_texture();
  BrushSettings s = painter_.brushes().brush_settings();
  s.image_options.plane.origin = Vec3f(0.1f, -0.2f, 0.05f);
  s.image_options.plane.rotation = Eigen::Quaternionf(Eigen::AngleAxisf(0.5f, Vec3f::UnitZ()));
  ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
  painter_.draw_frame();
  const auto& lines = renderer_.last_overlay().lines;
  EXPECT_GT(lines.size(), plain + 8);
  // Each image corner origin ± w/2 right ± h/2 up is an end of two outline segments.
  const Eigen::Matrix3f r = s.image_options.plane.rotation.toRotationMatrix();
  const float hw = 0.4f, hh = 0.4f;  // 0.8 wide, and square
  for (const float sx : {-1.0f, 1.0f})
    for (const float sy : {-1.0f, 1.0f}) {
      const Vec3f corner = s.image_options.plane.origin + sx * hw * r.col(0) + sy * hh * r.col(1);
      int ends = 0;
      for (const auto& v : lines) ends += (v.position - corner).norm() < 1e-5f;
      EXPECT_EQ(ends, 2) << corner.transpose();
    }
  // A solid colour again: no plane.
  s.source = SourceKind::solid_color;
  ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
  painter_.draw_frame();
  EXPECT_EQ(renderer_.last_overlay().lines.size(), plain);
}

TEST_F(PainterBrushTest, EveryBuiltinPresetValidatesAndPaints) {
  const float diagonal = bounds(painter_.document().mesh()).diagonal();
  const std::vector<BrushPreset> presets = builtin_presets(diagonal);
  for (const char* name : {"checkerboard", "marble", "displace (pull)"})
    EXPECT_TRUE(std::any_of(presets.begin(), presets.end(), [&](const BrushPreset& p) { return p.name == name; }))
        << name;
  for (const BrushPreset& preset : presets) {
    SCOPED_TRACE(preset.name);
    const Mesh start = painter_.document().mesh();
    EXPECT_NO_THROW(paint::validate_brush(preset.brush));
    ASSERT_TRUE(painter_.brushes().set_brush(preset.brush));
    const auto pose = painter_.tools().mouse_pose(150, 150);
    ASSERT_TRUE(pose);
    // Two samples of one stroke, so that the displacement moves something whatever the falloff.
    ASSERT_TRUE(painter_.document().paint(*pose));
    ASSERT_TRUE(painter_.document().paint(*pose));
    painter_.document().end_stroke();
    const Mesh& m = painter_.document().mesh();
    const bool changed = m.colors != start.colors || m.positions != start.positions || m.triangles != start.triangles ||
                         (start.has_materials() ? m.materials != start.materials : m.has_materials());
    EXPECT_TRUE(changed);
    ASSERT_TRUE(painter_.document().undo());
    EXPECT_EQ(painter_.document().mesh().colors, start.colors);
    EXPECT_EQ(painter_.document().mesh().positions, start.positions);
    EXPECT_EQ(painter_.document().mesh().triangles, start.triangles);
  }
  EXPECT_THROW(builtin_presets(0), InvalidInput);
}

TEST_F(PainterBrushTest, DisplacementStrokeIsUndoneBitForBitWithFullUploads) {
  BrushSettings s = painter_.brushes().brush_settings();
  s.source = SourceKind::solid_color;
  s.brush.shape.radius = 0.15f;
  s.brush.filter.kind = paint::FilterKind::distance;
  s.brush.filter.falloff = paint::Falloff::smooth;
  s.displace = paint::Displacement{0.01f, 1, 0.02f};  // shorter than the grid's edges: they split
  set_displacement(s, true);
  ASSERT_TRUE(painter_.brushes().set_brush_settings(s));
  painter_.draw_frame();
  const Mesh before = painter_.document().mesh();
  const std::uint64_t full_before = renderer_.counters().full_uploads;

  drag(130, 150, 170, 150, 8);
  const Mesh after = painter_.document().mesh();
  EXPECT_GT(after.vertex_count(), before.vertex_count());
  EXPECT_GT(after.face_count(), before.face_count());
  // Pulled towards the camera (+z), never away; original vertices keep their x and y.
  float highest = 0;
  for (std::size_t v = 0; v < before.vertex_count(); ++v) {
    EXPECT_GE(after.positions[v].z(), 0.0f);
    highest = std::max(highest, after.positions[v].z());
  }
  EXPECT_GT(highest, 0.01f);
  painter_.draw_frame();
  EXPECT_EQ(renderer_.counters().full_uploads, full_before + 1) << "new vertices: the whole mesh goes up";
  EXPECT_EQ(renderer_.uploaded_vertex_count(), after.vertex_count());

  painter_.tools().key(Key::z, modifier::kControl);
  EXPECT_EQ(painter_.document().mesh().positions, before.positions);
  EXPECT_EQ(painter_.document().mesh().triangles, before.triangles);
  EXPECT_EQ(painter_.document().mesh().colors, before.colors);
  EXPECT_EQ(painter_.document().mesh().face_count(), before.face_count());
  painter_.draw_frame();
  EXPECT_EQ(renderer_.counters().full_uploads, full_before + 2);
  EXPECT_EQ(renderer_.uploaded_vertex_count(), before.vertex_count());
  EXPECT_EQ(renderer_.uploaded_face_count(), before.face_count());

  // Redo brings the displaced mesh back exactly; mouse picking follows the new surface.
  painter_.tools().key(Key::z, modifier::kControl | modifier::kShift);
  EXPECT_EQ(painter_.document().mesh().positions, after.positions);
  EXPECT_EQ(painter_.document().mesh().triangles, after.triangles);
  const auto pose = painter_.tools().mouse_pose(150, 150);
  ASSERT_TRUE(pose);
  EXPECT_GT(pose->tip.z(), 0.005f);
}

// The panel's pressure switch keeps its parameters while off, and the curves it draws are the response the
// canvas applies (Pressure::response, then the ranges), computed here from the closed form.
TEST(BrushSettings, PressureIsKeptWhileOffAndItsCurveFollowsTheResponse) {
  BrushSettings s;
  s.brush.filter.kind = paint::FilterKind::blend;
  s.brush.filter.alpha = 0.7f;
  PressureCurve flat = pressure_curve(s.brush, 5);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(flat.radius_factor[i], 1.0f);
    EXPECT_FLOAT_EQ(flat.alpha[i], 0.7f) << "without pressure the filter's alpha";
  }
  s.pressure = paint::Pressure{paint::PressureRange{0.25f, 2.0f}, paint::PressureRange{0.1f, 0.9f}, 2.0f};
  set_pressure(s, true);
  ASSERT_TRUE(s.brush.pressure.has_value());
  const PressureCurve c = pressure_curve(build_brush(s), 5);
  ASSERT_EQ(c.force.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    const float f = static_cast<float>(i) / 4.0f, r = f * f;
    EXPECT_FLOAT_EQ(c.force[i], f);
    EXPECT_NEAR(c.radius_factor[i], 0.25f + r * 1.75f, 1e-6f);
    EXPECT_NEAR(c.alpha[i], 0.1f + r * 0.8f, 1e-6f);
  }
  set_pressure(s, false);
  EXPECT_FALSE(s.brush.pressure.has_value());
  set_pressure(s, true);
  EXPECT_FLOAT_EQ(s.brush.pressure->gamma, 2.0f) << "kept while off";
  // A brush read with pressure shows its own parameters.
  paint::Brush loaded = s.brush;
  loaded.pressure->gamma = 0.5f;
  EXPECT_FLOAT_EQ(settings_from_brush(loaded, BrushSettings{}).pressure.gamma, 0.5f);
  EXPECT_THROW(pressure_curve(s.brush, 1), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::app
