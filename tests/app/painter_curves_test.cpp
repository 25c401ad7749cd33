// The painter's curve tool on the null renderer: the mouse (and the stylus, through the same document
// calls) traces curves over the mesh through curves::CurveTool, the overlay draws them and the patches
// their loops cut (coloured by label), Ctrl+Z and Ctrl+Shift+Z undo and redo them stroke by stroke, and
// they are kept in the project and recovered from the journal after a crash, undo history included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "app/painter.h"
#include "curves/network.h"
#include "curves/network_file.h"
#include "render/null_renderer.h"
#include "support/grid_scene.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

using test::facing_grid;
using test::kWhite;

constexpr int kCurveViewSize = 300;  // the grid spans pixels 54 to 246 (OrbitCamera::frame)
constexpr float kCurveGridEdge = 2.0f / 60;  // the grid's spacing

// A painter looking straight at the 2 x 2 grid in z = 0 (the camera on +z), the curve tool chosen.
struct CurveScene {
  render::NullRenderer renderer;
  Painter painter{renderer};
  explicit CurveScene(const std::filesystem::path& mesh_name) {
    painter.document().session_options.journal.sync = false;
    painter.view().set_viewport(kCurveViewSize, kCurveViewSize);
    EXPECT_TRUE(painter.document().set_mesh(facing_grid(), mesh_name));
    aim();
  }
  CurveScene() {
    painter.document().session_options.journal.sync = false;
    painter.view().set_viewport(kCurveViewSize, kCurveViewSize);
  }
  void aim() {
    painter.view().camera.elevation_deg = 0;
    painter.view().camera.azimuth_deg = 0;
    painter.tools().set_tool(Tool::curve);
    painter.draw_frame();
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
  // The square with corners (a, a) and (b, b) in pixels, one stroke per side, each starting where the last
  // ended (snapping joins them into one loop).
  void square(float a, float b) {
    drag(a, a, b, a, 10);
    drag(b, a, b, b, 10);
    drag(b, b, a, b, 10);
    drag(a, b, a, a, 10);
  }
  // Where the ray through pixel (x, y) meets the plane z = 0, solved directly.
  Vec3f plane_hit(float x, float y) const {
    const render::Ray ray = painter.view().camera.pick_ray(x, y, kCurveViewSize, kCurveViewSize);
    const float t = -ray.origin.z() / ray.direction.z();
    return ray.origin + t * ray.direction;
  }
  const curves::CurveNetwork& network() const {
    const curves::CurveNetwork* n = painter.document().curve_network();
    EXPECT_NE(n, nullptr);
    static const curves::CurveNetwork empty;
    return n ? *n : empty;
  }
};

float curve_distance_to_segment(const Vec3f& p, const Vec3f& a, const Vec3f& b) {
  const Vec3f ab = b - a;
  const float t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
  return (p - (a + t * ab)).norm();
}

std::vector<std::vector<std::uint32_t>> network_chains(const curves::CurveNetwork& network) {
  std::vector<std::vector<std::uint32_t>> out;
  for (const curves::Curve& c : network.curves()) out.push_back(c.vertices);
  return out;
}

TEST(PainterCurves, MouseTracesACurveAlongTheDragAndPaintsNothing) {
  scanpaint::test::TempDir dir;
  CurveScene scene(dir / "grid.ply");
  scene.drag(80, 140, 220, 170, 14);
  const curves::CurveNetwork& network = scene.network();
  ASSERT_EQ(network.curves().size(), 1u);
  const Mesh& mesh = scene.painter.document().mesh();
  const Vec3f a = scene.plane_hit(80, 140), b = scene.plane_hit(220, 170);
  const std::vector<std::uint32_t>& chain = network.curves()[0].vertices;
  // Every vertex within an edge length of the dragged segment; the chain runs its whole length.
  for (const std::uint32_t v : chain)
    EXPECT_LE(curve_distance_to_segment(mesh.positions[v], a, b), kCurveGridEdge) << "vertex " << v;
  EXPECT_LE((mesh.positions[chain.front()] - a).norm(), kCurveGridEdge);
  EXPECT_LE((mesh.positions[chain.back()] - b).norm(), kCurveGridEdge);
  for (std::size_t i = 1; i < chain.size(); ++i) {
    const float e = (mesh.positions[chain[i]] - mesh.positions[chain[i - 1]]).norm();
    EXPECT_LE(e, std::sqrt(2.0f) * kCurveGridEdge * 1.001f) << "curve edges are mesh edges";
  }
  for (const Rgba8& c : mesh.colors) ASSERT_EQ(c, kWhite);  // the curve tool does not paint
  EXPECT_FALSE(scene.painter.document().can_undo());        // nor push paint undo steps
  EXPECT_TRUE(scene.painter.document().modified());

  // The overlay draws each curve edge as a segment lifted off the surface along the normal (+z here), and
  // no patches (an open curve cuts none).
  scene.painter.draw_frame();
  const render::Overlay& overlay = scene.renderer.last_overlay();
  std::size_t matched = 0;
  for (std::size_t i = 1; i < chain.size(); ++i) {
    const Vec3f p = mesh.positions[chain[i - 1]], q = mesh.positions[chain[i]];
    for (std::size_t k = 0; k + 1 < overlay.lines.size(); k += 2) {
      const Vec3f& s = overlay.lines[k].position;
      const Vec3f& t = overlay.lines[k + 1].position;
      if ((s.head<2>() - p.head<2>()).norm() < 1e-6f && (t.head<2>() - q.head<2>()).norm() < 1e-6f && s.z() > 0 &&
          t.z() > 0 && s.z() < kCurveGridEdge) {
        ++matched;
        break;
      }
    }
  }
  EXPECT_EQ(matched, chain.size() - 1);
  EXPECT_TRUE(overlay.triangles.empty());
}

TEST(PainterCurves, ASquareOfFourStrokesCutsTwoPatchesDrawnByLabel) {
  scanpaint::test::TempDir dir;
  CurveScene scene(dir / "grid.ply");
  scene.square(100, 200);
  const curves::CurveNetwork& network = scene.network();
  ASSERT_EQ(network.curves().size(), 4u);
  const curves::PatchLabels* labels = scene.painter.document().patches();
  ASSERT_NE(labels, nullptr);
  ASSERT_EQ(labels->count, 2u);
  const Mesh& mesh = scene.painter.document().mesh();
  // Inside and outside, told apart by the face centroids against the dragged square (independent of the
  // flood fill), away from the traced boundary's one-edge zigzag.
  const Vec3f lo = scene.plane_hit(100, 200), hi = scene.plane_hit(200, 100);
  ASSERT_LT(lo.x(), hi.x());
  ASSERT_LT(lo.y(), hi.y());
  std::set<std::uint32_t> inside, outside;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Vec3f c = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f;
    const float margin = 2 * kCurveGridEdge;
    const bool in = c.x() > lo.x() + margin && c.x() < hi.x() - margin && c.y() > lo.y() + margin && c.y() < hi.y() - margin;
    const bool out = c.x() < lo.x() - margin || c.x() > hi.x() + margin || c.y() < lo.y() - margin || c.y() > hi.y() + margin;
    if (in) inside.insert(labels->face_patch[f]);
    if (out) outside.insert(labels->face_patch[f]);
  }
  ASSERT_EQ(inside.size(), 1u);
  ASSERT_EQ(outside.size(), 1u);
  EXPECT_NE(*inside.begin(), *outside.begin());

  // The overlay tints every face by its patch, in face order: one colour inside, another outside.
  scene.painter.draw_frame();
  const render::Overlay& overlay = scene.renderer.last_overlay();
  ASSERT_EQ(overlay.triangles.size(), 3 * mesh.face_count());
  std::set<std::uint32_t> colour_of[2];
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const Rgba8 c = overlay.triangles[3 * f].color;
    EXPECT_GT(c.a, 0);
    EXPECT_LT(c.a, 255);
    const std::uint32_t key = (std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | c.b;
    colour_of[labels->face_patch[f] == *inside.begin() ? 0 : 1].insert(key);
  }
  EXPECT_EQ(colour_of[0].size(), 1u);
  EXPECT_EQ(colour_of[1].size(), 1u);
  EXPECT_NE(*colour_of[0].begin(), *colour_of[1].begin());
}

TEST(PainterCurves, UndoAndRedoByKeysWorkOnCurvesWithTheCurveTool) {
  scanpaint::test::TempDir dir;
  CurveScene scene(dir / "grid.ply");
  // A paint stroke first, with the paint tool.
  scene.painter.tools().set_tool(Tool::paint);
  scene.drag(72, 72, 100, 72, 4);
  ASSERT_TRUE(scene.painter.document().can_undo());
  const std::vector<Rgba8> painted = scene.painter.document().mesh().colors;
  scene.painter.tools().set_tool(Tool::curve);
  scene.drag(100, 150, 200, 150, 10);
  scene.drag(150, 100, 150, 200, 10);
  const auto two = network_chains(scene.network());
  ASSERT_EQ(two.size(), 2u);
  scene.painter.tools().key(Key::z, modifier::kControl);
  EXPECT_EQ(network_chains(scene.network()), (std::vector<std::vector<std::uint32_t>>{two[0]}));
  EXPECT_EQ(scene.painter.document().mesh().colors, painted);  // the paint stroke stays
  scene.painter.tools().key(Key::z, modifier::kControl | modifier::kShift);
  EXPECT_EQ(network_chains(scene.network()), two);
  scene.painter.tools().key(Key::z, modifier::kControl);
  scene.painter.tools().key(Key::z, modifier::kControl);
  EXPECT_TRUE(scene.network().empty());
  EXPECT_FALSE(scene.painter.document().curve_undo());
  scene.painter.tools().key(Key::y, modifier::kControl);
  EXPECT_EQ(network_chains(scene.network()).size(), 1u);
  // Back to the paint tool, Ctrl+Z undoes paint again.
  scene.painter.tools().set_tool(Tool::paint);
  scene.painter.tools().key(Key::z, modifier::kControl);
  for (const Rgba8& c : scene.painter.document().mesh().colors) ASSERT_EQ(c, kWhite);
  EXPECT_EQ(network_chains(scene.network()).size(), 1u);
}

TEST(PainterCurves, TheStylusTracesWithTheCurveToolToo) {
  scanpaint::test::TempDir dir;
  CurveScene scene(dir / "grid.ply");
  // The document's paint calls, as StylusInput makes them for tracker samples, trace in curve mode.
  Document& document = scene.painter.document();
  for (int i = 0; i <= 20; ++i) {
    const float x = -0.5f + 0.05f * static_cast<float>(i);
    EXPECT_TRUE(document.paint(paint::BrushPose::pointing(Vec3f(x, 0.2f, 0.001f), Vec3f(0, 0, -1))));
  }
  document.end_stroke();
  ASSERT_EQ(scene.network().curves().size(), 1u);
  for (const std::uint32_t v : scene.network().curves()[0].vertices)
    EXPECT_LE(curve_distance_to_segment(document.mesh().positions[v], Vec3f(-0.5f, 0.2f, 0), Vec3f(0.5f, 0.2f, 0)), kCurveGridEdge);
  for (const Rgba8& c : document.mesh().colors) ASSERT_EQ(c, kWhite);
}

TEST(PainterCurves, CurvesAreSavedInTheProject) {
  scanpaint::test::TempDir dir;
  std::vector<std::vector<std::uint32_t>> saved;
  std::filesystem::path project;
  {
    CurveScene scene(dir / "grid.ply");
    scene.square(100, 200);
    saved = network_chains(scene.network());
    ASSERT_TRUE(scene.painter.document().save());
    project = scene.painter.document().path();
  }
  CurveScene reopened;
  ASSERT_TRUE(reopened.painter.document().open(project));
  EXPECT_FALSE(reopened.painter.document().recovery_offer());
  EXPECT_EQ(network_chains(reopened.network()), saved);
  ASSERT_NE(reopened.painter.document().patches(), nullptr);
  EXPECT_EQ(reopened.painter.document().patches()->count, 2u);
}

TEST(PainterCurves, CurvesExportAsCurvesJsonThatReadsBack) {
  scanpaint::test::TempDir dir;
  CurveScene scene(dir / "grid.ply");
  EXPECT_FALSE(scene.painter.document().export_curves(dir / "none.json"));  // no curves yet
  EXPECT_FALSE(std::filesystem::exists(dir / "none.json"));
  scene.square(100, 200);
  ASSERT_TRUE(scene.painter.document().export_curves(dir / "grid-curves.json"));
  const Mesh& mesh = scene.painter.document().mesh();
  const Topology topology = build_topology(mesh);
  const curves::CurveNetwork back = curves::read_curves_file(dir / "grid-curves.json", mesh, topology);
  EXPECT_EQ(network_chains(back), network_chains(scene.network()));
}

// Every curve runs along edges of the mesh as it is now.
::testing::AssertionResult along_edges(const curves::CurveNetwork& network, const Mesh& mesh) {
  const Topology topology = build_topology(mesh);
  for (const curves::Curve& c : network.curves())
    for (std::size_t i = 1; i < c.vertices.size(); ++i) {
      if (c.vertices[i] >= mesh.vertex_count() || c.vertices[i - 1] >= mesh.vertex_count())
        return ::testing::AssertionFailure() << "vertex out of range";
      const auto row = topology.vertex_vertices.row(c.vertices[i - 1]);
      if (std::find(row.begin(), row.end(), c.vertices[i]) == row.end())
        return ::testing::AssertionFailure() << c.vertices[i - 1] << " and " << c.vertices[i] << " share no edge";
    }
  return ::testing::AssertionSuccess();
}

TEST(PainterCurves, DisplacementSplittingEdgesRethreadsTheCurvesAndRecoveryKeepsThem) {
  scanpaint::test::TempDir dir;
  std::vector<std::vector<std::uint32_t>> before, split;
  std::filesystem::path project;
  {
    CurveScene scene(dir / "grid.ply");
    ASSERT_TRUE(scene.painter.document().save());
    scene.drag(90, 150, 210, 150, 12);
    before = network_chains(scene.network());
    ASSERT_EQ(before.size(), 1u);
    // A displacement that splits the edges under it (shorter than the grid's), across the curve.
    scene.painter.tools().set_tool(Tool::paint);
    paint::Brush brush = scene.painter.brushes().brush();
    brush.shape.radius = 0.15f;
    brush.filter.kind = paint::FilterKind::distance;
    brush.displace = paint::Displacement{0.01f, 1, 0.02f};
    ASSERT_TRUE(scene.painter.brushes().set_brush(brush));
    const std::size_t vertices = scene.painter.document().mesh().vertex_count();
    scene.drag(150, 140, 150, 160, 3);
    const Mesh& mesh = scene.painter.document().mesh();
    ASSERT_GT(mesh.vertex_count(), vertices) << "no edge was split";
    split = network_chains(scene.network());
    ASSERT_EQ(split.size(), 1u);
    EXPECT_TRUE(along_edges(scene.network(), mesh));
    EXPECT_GT(split[0].size(), before[0].size());  // the split edges' midpoints joined the curve
    EXPECT_EQ(split[0].front(), before[0].front());
    EXPECT_EQ(split[0].back(), before[0].back());
    // Undoing the displacement takes the new vertices away: the curve is the one traced.
    ASSERT_TRUE(scene.painter.document().undo());
    EXPECT_EQ(scene.painter.document().mesh().vertex_count(), vertices);
    EXPECT_EQ(network_chains(scene.network()), before);
    ASSERT_TRUE(scene.painter.document().redo());
    EXPECT_EQ(network_chains(scene.network()), split);
    project = scene.painter.document().path();
  }
  CurveScene reopened;
  ASSERT_TRUE(reopened.painter.document().open(project));
  ASSERT_TRUE(reopened.painter.document().recover(session::Recovery::replay));
  EXPECT_EQ(network_chains(reopened.network()), split);
  EXPECT_TRUE(along_edges(reopened.network(), reopened.painter.document().mesh()));
}

TEST(PainterCurves, CrashRecoveryRestoresTheCurvesAndTheirUndo) {
  scanpaint::test::TempDir dir;
  std::vector<std::vector<std::uint32_t>> on_screen, after_undo;
  std::filesystem::path project;
  {
    CurveScene scene(dir / "grid.ply");
    ASSERT_TRUE(scene.painter.document().save());
    scene.drag(100, 150, 200, 150, 10);
    scene.drag(150, 100, 150, 200, 10);
    scene.drag(90, 90, 210, 210, 12);
    scene.painter.tools().key(Key::z, modifier::kControl);  // the third is undone: a redo step
    scene.drag(100, 225, 200, 232, 10);                     // and dropped by a new stroke
    scene.drag(72, 80, 72, 130, 6);
    on_screen = network_chains(scene.network());
    scene.painter.tools().key(Key::z, modifier::kControl);
    after_undo = network_chains(scene.network());
    scene.painter.tools().key(Key::y, modifier::kControl);
    project = scene.painter.document().path();
    // The painter goes without saving: what a crash leaves.
  }
  ASSERT_EQ(on_screen.size(), 4u);
  CurveScene reopened;
  ASSERT_TRUE(reopened.painter.document().open(project));
  ASSERT_TRUE(reopened.painter.document().recovery_offer());
  EXPECT_NE(reopened.painter.document().recovery_offer()->summary.find("curve"), std::string::npos)
      << reopened.painter.document().recovery_offer()->summary;
  ASSERT_TRUE(reopened.painter.document().recover(session::Recovery::replay));
  reopened.aim();
  EXPECT_EQ(network_chains(reopened.network()), on_screen);
  // Undo reaches back through the recovered history, stroke by stroke.
  reopened.painter.tools().key(Key::z, modifier::kControl);
  EXPECT_EQ(network_chains(reopened.network()), after_undo);
  for (int i = 0; i < 3; ++i) reopened.painter.tools().key(Key::z, modifier::kControl);
  EXPECT_TRUE(reopened.network().empty());
  EXPECT_FALSE(reopened.painter.document().curve_undo());
}

}  // namespace
}  // namespace scanpaint::app
