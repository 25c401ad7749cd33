#include "texel/texel_canvas.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.h"
#include "paint/canvas.h"
#include "paint/image_texture.h"
#include "paint/solid_texture.h"
#include "texel_test_meshes.h"

namespace scanpaint::texel {
namespace {

using paint::Brush;
using paint::BrushPose;

constexpr Rgba8 kWhite{255, 255, 255, 255};

struct BrushCase {
  std::string name;
  Brush brush;
  float lift = 0.0f;  // the strokes' tips this much higher (a cone opens from its apex at the tip)
};

std::shared_ptr<const paint::ColorSource> noise_source() {
  paint::SolidTextureOptions o;
  o.pattern = paint::SolidPattern::value_noise;
  o.scale = 0.15f;
  o.colors = {Rgba8{20, 200, 40, 255}, Rgba8{250, 30, 90, 160}};
  o.seed = 5;
  return std::make_shared<paint::SolidTexture>(o);
}

std::shared_ptr<const paint::ColorSource> image_source() {
  auto image = std::make_shared<io::ImageRgba8>();
  image->width = 4;
  image->height = 3;
  for (int i = 0; i < 12; ++i)
    image->pixels.push_back(Rgba8{static_cast<std::uint8_t>(20 * i), static_cast<std::uint8_t>(255 - 15 * i), 90, 255});
  paint::ImageTextureOptions o;
  o.plane.origin = Vec3f(0.5f, 0.5f, 0.5f);
  o.plane.width = 0.9f;
  o.plane.height = 0.7f;
  return std::make_shared<paint::ImageTexture>(image, o);
}

// Every brush shape, filter, fill, occlusion and colour source, one or two at a time.
std::vector<BrushCase> brush_cases() {
  std::vector<BrushCase> cases;
  const auto add = [&](std::string name, auto&& edit) {
    Brush b;
    b.shape.kind = paint::BrushShapeKind::sphere;
    b.shape.radius = 0.14f;
    b.source = std::make_shared<paint::SolidColor>(Rgba8{200, 30, 10, 255});
    edit(b);
    const float lift = b.shape.kind == paint::BrushShapeKind::cone ? 0.2f : 0.0f;
    cases.push_back({std::move(name), b, lift});
  };
  add("sphere_over", [](Brush&) {});
  add("sphere_blend", [](Brush& b) { b.filter = {paint::FilterKind::blend, 0.4f}; });
  add("sphere_distance_linear", [](Brush& b) { b.filter = {paint::FilterKind::distance, 0.9f, paint::Falloff::linear}; });
  add("sphere_distance_smooth", [](Brush& b) { b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::smooth}; });
  add("cylinder_blend", [](Brush& b) {
    b.shape = {paint::BrushShapeKind::cylinder, 0.1f, 0.3f};
    b.filter = {paint::FilterKind::blend, 0.7f};
  });
  add("cone_distance", [](Brush& b) {
    b.shape.kind = paint::BrushShapeKind::cone;
    b.shape.angle_deg = 25.0f;
    b.shape.height = 0.3f;
    b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::proportional};
  });
  add("sphere_flood", [](Brush& b) { b.fill = paint::Fill::flood; });
  add("cone_flood_visible", [](Brush& b) {
    b.shape.kind = paint::BrushShapeKind::cone;
    b.shape.angle_deg = 30.0f;
    b.shape.height = 0.35f;
    b.fill = paint::Fill::flood;
    b.occlusion = paint::Occlusion::visible;
  });
  add("sphere_visible_noise", [](Brush& b) {
    b.occlusion = paint::Occlusion::visible;
    b.source = noise_source();
    b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::smooth};
  });
  add("sphere_none_image", [](Brush& b) {
    b.occlusion = paint::Occlusion::none;
    b.source = image_source();
  });
  add("cylinder_glue_pressure", [](Brush& b) {
    b.shape = {paint::BrushShapeKind::cylinder, 0.08f, 0.2f};
    b.glue = true;
    b.pressure = paint::Pressure{paint::PressureRange{0.5f, 1.5f}, paint::PressureRange{0.2f, 1.0f}, 1.0f};
  });
  return cases;
}

std::vector<std::vector<BrushPose>> strokes(float lift = 0.0f) {
  // Two strokes over the bump, the brush pointing down and a little sideways; the second turns the brush.
  std::vector<std::vector<BrushPose>> s(2);
  for (int i = 0; i < 5; ++i) {
    BrushPose p = BrushPose::pointing(Vec3f(0.25f + 0.08f * i, 0.35f + 0.03f * i, 0.06f + lift), Vec3f(0.2f, 0.1f, -1.0f));
    p.force = 0.2f * i;
    s[0].push_back(p);
  }
  for (int i = 0; i < 4; ++i) {
    BrushPose p = BrushPose::pointing(Vec3f(0.6f - 0.05f * i, 0.3f + 0.1f * i, 0.05f + lift), Vec3f(-0.1f * i, 0.3f, -1.0f));
    p.force = 1.0f - 0.25f * i;
    s[1].push_back(p);
  }
  return s;
}

void paint_vertices(Mesh& m, const Brush& b, float lift) {
  paint::Canvas canvas(m, b);
  for (const auto& stroke : strokes(lift)) {
    canvas.begin_stroke();
    for (const BrushPose& p : stroke) canvas.paint(p);
    canvas.end_stroke();
  }
}

void paint_texels(TexelCanvas& canvas, float lift = 0.0f) {
  for (const auto& stroke : strokes(lift)) {
    canvas.begin_stroke();
    for (const BrushPose& p : stroke) canvas.paint(p);
    canvas.end_stroke();
  }
}

Rgba8 texel_at(const Mesh& m, int x, int y) { return m.textures[0].texels[static_cast<std::size_t>(y) * m.textures[0].width + x]; }

TEST(TexelCanvas, TexelAtAVertexGetsTheVertexPaint) {
  const int n = 24;
  const Mesh base = test::uv_grid(n, 4, 128);
  for (const BrushCase& c : brush_cases()) {
    SCOPED_TRACE(c.name);
    Mesh vertices = base;
    vertices.colors.assign(vertices.vertex_count(), kWhite);
    paint_vertices(vertices, c.brush, c.lift);
    Mesh texels = base;
    TexelCanvas canvas(texels, c.brush);
    paint_texels(canvas, c.lift);
    std::size_t painted = 0, differ = 0;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const std::size_t v = static_cast<std::size_t>(j * (n + 1) + i);
        const Rgba8 expected = vertices.colors[v];
        const Rgba8 got = texel_at(texels, 4 + 4 * i, 4 + 4 * j);
        painted += expected != kWhite;
        if (expected != got) {
          ++differ;
          if (differ < 4)
            ADD_FAILURE() << "vertex " << i << "," << j << ": vertex (" << int(expected.r) << "," << int(expected.g) << ","
                          << int(expected.b) << "," << int(expected.a) << ") texel (" << int(got.r) << "," << int(got.g)
                          << "," << int(got.b) << "," << int(got.a) << ")";
        }
      }
    EXPECT_EQ(differ, 0u);
    // The strokes paint part of the mesh, not all of it.
    EXPECT_GT(painted, 20u);
    EXPECT_LT(painted, vertices.vertex_count() / 2);
  }
}

TEST(TexelCanvas, PaintsEveryTextureOfTheMesh) {
  // Faces alternate between two textures of the same size and chart: each texture's texel at a vertex
  // (where one of its faces has that corner) gets the vertex's paint, and dirty rectangles name both.
  const int n = 12;
  Mesh base = test::uv_grid(n, 4, 64);
  base.textures.push_back(base.textures[0]);
  base.face_textures.assign(base.face_count(), 0);
  for (std::size_t f = 1; f < base.face_count(); f += 2) base.face_textures[f] = 1;
  Brush b;
  b.shape.radius = 0.3f;
  b.source = noise_source();
  b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::linear};
  Mesh vertices = base;
  vertices.colors.assign(vertices.vertex_count(), kWhite);
  paint_vertices(vertices, b, 0.0f);
  Mesh texels = base;
  TexelCanvas canvas(texels, b);
  paint_texels(canvas);
  std::size_t checked = 0;
  for (std::uint32_t t = 0; t < 2; ++t)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const int x = 4 + 4 * i, y = 4 + 4 * j;
        if (canvas.map().kind(t, x, y) != TexelKind::covered) continue;
        ++checked;
        EXPECT_EQ(texels.textures[t].texels[static_cast<std::size_t>(y) * 64 + x], vertices.colors[j * (n + 1) + i])
            << "texture " << t << " vertex " << i << "," << j;
      }
  EXPECT_GT(checked, 200u);
  bool seen[2] = {false, false};
  for (const DirtyRect& r : canvas.take_dirty_rects()) seen[r.texture] = true;
  EXPECT_TRUE(seen[0] && seen[1]);
}

TEST(TexelCanvas, RefusesBrushesItCannotPaint) {
  Mesh m = test::uv_grid(4, 4, 32);
  Brush specular;
  specular.channels.specular = true;
  EXPECT_THROW(TexelCanvas(m, specular), InvalidInput);
  Brush displace;
  displace.displace = paint::Displacement{0.01f, 1, 0.1f};
  EXPECT_THROW(TexelCanvas(m, displace), InvalidInput);
  TexelCanvas canvas(m, Brush{});
  EXPECT_THROW(canvas.set_brush(specular), InvalidInput);
  BrushPose bad;
  bad.tip = Vec3f(NAN, 0, 0);
  EXPECT_THROW(canvas.paint(bad), InvalidInput);
  Mesh plain = m;
  plain.uvs.clear();
  plain.uv_triangles.clear();
  EXPECT_THROW(TexelCanvas(plain, Brush{}), InvalidInput);
}

// A chart boundary that is a seam: the fold edge of the strip appears in both charts.
TEST(TexelCanvas, SeamTexelsGetTheSamePaintInBothCharts) {
  for (const int n : {12, 5}) {
    SCOPED_TRACE(n);
    Mesh m = test::seam_strip(n);
    Brush b;
    b.shape.radius = 0.5f;
    b.occlusion = paint::Occlusion::none;
    b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::linear};
    b.source = noise_source();
    TexelCanvas canvas(m, b);
    canvas.paint(BrushPose::pointing(Vec3f(0.85f, 0.45f, 0.2f), Vec3f(1, 0, -1)));
    canvas.paint(BrushPose::pointing(Vec3f(0.9f, 0.65f, 0.15f), Vec3f(1, 0.2f, -1)));
    canvas.end_stroke();
    std::size_t painted = 0;
    for (int row = 4; row <= 16; ++row) {
      const Rgba8 a = texel_at(m, 16, row), c = texel_at(m, 40, row);
      painted += a != kWhite;
      if (n == 12) {
        EXPECT_EQ(a, c) << "row " << row;  // every seam texel sits on a vertex: the same point, bit for bit
      } else {
        // Points interpolated along the edge in two faces may differ in the last bit.
        EXPECT_LE(std::abs(a.r - c.r), 1) << "row " << row;
        EXPECT_LE(std::abs(a.g - c.g), 1) << "row " << row;
        EXPECT_LE(std::abs(a.b - c.b), 1) << "row " << row;
        EXPECT_LE(std::abs(a.a - c.a), 1) << "row " << row;
      }
    }
    EXPECT_GT(painted, 8u);
  }
}

// Gutter dilation: after painting, every gutter texel equals its nearest chart texel (brute force over the
// image, the nearest covered texel by squared distance; where several tie, any of them may be the source, so
// the test accepts a texel equal to one of the nearest).
TEST(TexelCanvas, GutterTexelsEqualTheirNearestChartTexel) {
  Mesh m = test::seam_strip(5);
  Brush b;
  b.shape.radius = 0.45f;
  b.occlusion = paint::Occlusion::none;
  b.source = noise_source();
  TexelCanvas canvas(m, b);
  canvas.paint(BrushPose::pointing(Vec3f(0.9f, 0.1f, 0.2f), Vec3f(1, 0, -1)));
  canvas.paint(BrushPose::pointing(Vec3f(0.9f, 0.8f, 0.2f), Vec3f(1, 0, -1)));
  canvas.end_stroke();
  const TexelMap& map = canvas.map();
  const int w = m.textures[0].width, h = m.textures[0].height;
  std::size_t checked = 0, changed = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (map.kind(0, x, y) != TexelKind::gutter) continue;
      int best = 1 << 30;
      for (int yy = 0; yy < h; ++yy)
        for (int xx = 0; xx < w; ++xx)
          if (map.kind(0, xx, yy) == TexelKind::covered) best = std::min(best, (xx - x) * (xx - x) + (yy - y) * (yy - y));
      bool equal_to_a_nearest = false;
      for (int yy = 0; yy < h; ++yy)
        for (int xx = 0; xx < w; ++xx)
          if (map.kind(0, xx, yy) == TexelKind::covered && (xx - x) * (xx - x) + (yy - y) * (yy - y) == best &&
              texel_at(m, xx, yy) == texel_at(m, x, y))
            equal_to_a_nearest = true;
      EXPECT_TRUE(equal_to_a_nearest) << "gutter texel " << x << ", " << y;
      ++checked;
      changed += texel_at(m, x, y) != kWhite;
    }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(changed, 20u);
  // Texels outside charts and gutter keep their value.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (map.kind(0, x, y) == TexelKind::empty) {
        EXPECT_EQ(texel_at(m, x, y), kWhite);
      }
}

TEST(TexelCanvas, UndoRedoRestoreTilesAndReportDirtyRects) {
  Mesh m = test::uv_grid(24, 4, 128);
  Brush b;
  b.shape.radius = 0.15f;
  b.source = noise_source();
  TexelCanvas canvas(m, b);
  const Texture original = m.textures[0];
  EXPECT_TRUE(canvas.take_dirty_rects().empty());
  paint_texels(canvas);
  const Texture painted = m.textures[0];
  ASSERT_NE(painted, original);
  EXPECT_EQ(canvas.undo_depth(), 2u);
  // Every changed texel is inside a dirty rectangle, and the rectangles lie in the image.
  const auto covered_by = [&](const std::vector<DirtyRect>& rects, const Texture& before, const Texture& after) {
    for (const DirtyRect& r : rects) {
      EXPECT_EQ(r.texture, 0u);
      EXPECT_GE(r.x, 0);
      EXPECT_GE(r.y, 0);
      EXPECT_GT(r.width, 0);
      EXPECT_GT(r.height, 0);
      EXPECT_LE(r.x + r.width, after.width);
      EXPECT_LE(r.y + r.height, after.height);
    }
    std::size_t differing = 0;
    for (int y = 0; y < after.height; ++y)
      for (int x = 0; x < after.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * after.width + x;
        if (before.texels[i] == after.texels[i]) continue;
        ++differing;
        const bool inside = std::any_of(rects.begin(), rects.end(), [&](const DirtyRect& r) {
          return x >= r.x && x < r.x + r.width && y >= r.y && y < r.y + r.height;
        });
        EXPECT_TRUE(inside) << "texel " << x << ", " << y << " changed outside every dirty rectangle";
      }
    return differing;
  };
  const std::vector<DirtyRect> rects = canvas.take_dirty_rects();
  EXPECT_GT(covered_by(rects, original, painted), 100u);
  // One rectangle per touched tile: no two overlap, each within one tile.
  for (std::size_t i = 0; i < rects.size(); ++i) {
    EXPECT_EQ(rects[i].x / kTileSize, (rects[i].x + rects[i].width - 1) / kTileSize);
    EXPECT_EQ(rects[i].y / kTileSize, (rects[i].y + rects[i].height - 1) / kTileSize);
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_FALSE(rects[i].x / kTileSize == rects[j].x / kTileSize && rects[i].y / kTileSize == rects[j].y / kTileSize);
  }
  EXPECT_TRUE(canvas.take_dirty_rects().empty());

  canvas.undo();
  canvas.undo();
  EXPECT_EQ(m.textures[0], original);
  EXPECT_FALSE(canvas.can_undo());
  covered_by(canvas.take_dirty_rects(), painted, original);
  canvas.redo();
  canvas.redo();
  EXPECT_EQ(m.textures[0], painted);
  covered_by(canvas.take_dirty_rects(), original, painted);
  // Undo one stroke and paint anew: the redo stack is gone.
  canvas.undo();
  canvas.paint(BrushPose::pointing(Vec3f(0.5f, 0.5f, 0.1f), Vec3f(0, 0, -1)));
  canvas.end_stroke();
  EXPECT_FALSE(canvas.can_redo());
  EXPECT_EQ(canvas.undo_depth(), 2u);
}

TEST(TexelCanvas, UndoBudgetDropsOldStrokes) {
  Mesh m = test::uv_grid(24, 4, 128);
  Brush b;
  b.shape.radius = 0.15f;
  TexelCanvasOptions options;
  options.undo_budget_bytes = 64 * 1024;  // a few tiles
  TexelCanvas canvas(m, b, options);
  for (int s = 0; s < 6; ++s) {
    b.source = std::make_shared<paint::SolidColor>(Rgba8{static_cast<std::uint8_t>(40 * s), 10, 10, 255});
    canvas.set_brush(b);
    canvas.paint(BrushPose::pointing(Vec3f(0.2f + 0.1f * s, 0.5f, 0.1f), Vec3f(0, 0, -1)));
    canvas.end_stroke();
    EXPECT_LE(canvas.history_bytes(), options.undo_budget_bytes);
  }
  EXPECT_LT(canvas.undo_depth(), 6u);
  EXPECT_GT(canvas.undo_depth(), 0u);
}

// Fig. 5A of the paper: two parallel sheets inside one brush. The flood fill paints the sheet of its seed,
// the volume fill both, on texels as on vertices.
TEST(TexelCanvas, FloodFillStaysOnTheSeedSheet) {
  Mesh m = test::uv_grid(12, 4, 128, 0.0f);
  const std::size_t nv = m.vertex_count(), nf = m.face_count(), nu = m.uvs.size();
  for (std::size_t v = 0; v < nv; ++v) m.positions.push_back(m.positions[v] + Vec3f(0, 0, -0.05f));
  for (std::size_t i = 0; i < nu; ++i) m.uvs.push_back(m.uvs[i] + Vec2f(0, -60.0f / 128.0f));
  for (std::size_t f = 0; f < nf; ++f) {
    const Triangle t = m.triangles[f];
    const auto o = static_cast<std::uint32_t>(nv);
    m.triangles.push_back({t[0] + o, t[1] + o, t[2] + o});
    const auto ou = static_cast<std::uint32_t>(nu);
    m.uv_triangles.push_back({t[0] + ou, t[1] + ou, t[2] + ou});
  }
  compute_vertex_normals(m);
  for (const paint::Fill fill : {paint::Fill::flood, paint::Fill::volume}) {
    Brush b;
    b.fill = fill;
    b.shape.radius = 0.2f;
    b.occlusion = paint::Occlusion::none;
    Mesh vm = m;
    vm.colors.assign(vm.vertex_count(), kWhite);
    paint::Canvas vertex_canvas(vm, b);
    vertex_canvas.paint(BrushPose::pointing(Vec3f(0.5f, 0.5f, 0.1f), Vec3f(0, 0, -1)));
    Mesh tm = m;
    TexelCanvas canvas(tm, b);
    canvas.paint(BrushPose::pointing(Vec3f(0.5f, 0.5f, 0.1f), Vec3f(0, 0, -1)));
    // Vertex (6, 6) of each sheet: texel (28, 28) on the top sheet, (28, 88) on the lower one.
    const std::size_t top = 6 * 13 + 6, lower = nv + top;
    EXPECT_EQ(texel_at(tm, 28, 28), vm.colors[top]);
    EXPECT_EQ(texel_at(tm, 28, 88), vm.colors[lower]);
    EXPECT_NE(texel_at(tm, 28, 28), kWhite);
    if (fill == paint::Fill::flood) {
      EXPECT_EQ(texel_at(tm, 28, 88), kWhite);
    } else {
      EXPECT_NE(texel_at(tm, 28, 88), kWhite);
    }
  }
}

TEST(TexelCanvas, SameTexturesWhateverTheThreadCount) {
  // Visible occlusion casts its rays in parallel past 128 rays; the result must not depend on it.
  Brush b;
  b.shape.radius = 0.2f;
  b.occlusion = paint::Occlusion::visible;
  b.source = noise_source();
  b.filter = {paint::FilterKind::distance, 1.0f, paint::Falloff::smooth};
  std::vector<Texture> results;
  for (const int threads : {1, 2}) {
    Mesh m = test::uv_grid(24, 4, 128);
    tbb::task_arena arena(threads);
    arena.execute([&] {
      TexelCanvas canvas(m, b);
      paint_texels(canvas);
      EXPECT_GT(canvas.last_stats().rays, 128u);
    });
    results.push_back(m.textures[0]);
  }
  EXPECT_EQ(results[0], results[1]);
}

TEST(TexelCanvas, CostFollowsTheBrushNotTheTexture) {
  // The same brush on the same mesh at two texture sizes: the texels tested grow with the texel density
  // under the brush (16 times for 4 times the resolution), and a small brush tests a small part of the map.
  for (const int size : {128, 512}) {
    Mesh m = test::uv_grid(24, size / 32, size);
    Brush b;
    b.shape.radius = 0.05f;
    TexelCanvas canvas(m, b);
    canvas.paint(BrushPose::pointing(Vec3f(0.5f, 0.5f, 0.08f), Vec3f(0, 0, -1)));
    const TexelSampleStats& s = canvas.last_stats();
    EXPECT_GT(s.painted, 0u);
    EXPECT_LT(s.candidates, canvas.map().covered_texels() / 20);
    EXPECT_LT(s.candidates, 6 * s.in_volume);
  }
}

}  // namespace
}  // namespace scanpaint::texel
