// Textured meshes on the renderer: the GPU layout of UV seams (split vertices, their copies, faces grouped by
// texture) against brute force; the null renderer's texel uploads; and on a headless EGL context (Mesa
// llvmpipe) the OpenGL backend's textured frames against a CPU ray caster that samples the texture at each
// pixel's interpolated UV with the vertex shader's lighting, seams, partial texture uploads against full
// ones, and the lazy redraw of textured meshes against full redraws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>

#include "core/errors.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"
#include "render/gl_error.h"
#include "render/gl_renderer.h"
#include "render/gpu_layout.h"
#include "render/headless_context.h"
#include "render/image.h"
#include "render/mesh_sync.h"
#include "render/null_renderer.h"
#include "render/snapshot.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"
#include "support/textured_meshes.h"

namespace scanpaint::render {
namespace {

// ---- Meshes and textures built here ------------------------------------------------------------------------

// A texture of smooth ramps (bilinear filtering reproduces them exactly) that differ along u and v, so a flip,
// a transposition or a half-texel shift shows: r grows with the column, g with the row, b with both.
Texture ramp_texture(int width, int height) {
  Texture t;
  t.width = width;
  t.height = height;
  t.texels.resize(t.texel_count());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      t.texels[static_cast<std::size_t>(y * width + x)] = {
          static_cast<std::uint8_t>(20 + 14 * x), static_cast<std::uint8_t>(10 + 15 * y),
          static_cast<std::uint8_t>(200 - 5 * x - 6 * y), 255};
  return t;
}

// The grid [-1, 1]^2 in z = 0, UVs a planar map of its positions (u from 0.1 to 0.9 along x, v from 0.05 to
// 0.95 along y), one texture; vertex colours and materials vary, so modulation and lighting are checked too.
Mesh textured_grid(int cells, Texture texture) {
  Mesh m = test::grid_plane(cells, cells, 2.0f / static_cast<float>(cells), Vec3f(-1, -1, 0));
  compute_vertex_normals(m);
  m.colors.resize(m.vertex_count());
  m.materials.resize(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const Vec3f& p = m.positions[v];
    m.uvs.emplace_back(0.1f + 0.4f * (p.x() + 1), 0.05f + 0.45f * (p.y() + 1));
    m.colors[v] = {static_cast<std::uint8_t>(255 - 10 * (v % 7)), 255, static_cast<std::uint8_t>(180 + 9 * (v % 5)), 255};
    m.materials[v] = {static_cast<std::uint8_t>(20 * (v % 4)), static_cast<std::uint8_t>(4 + 10 * (v % 3))};
  }
  m.uv_triangles = m.triangles;
  m.textures.push_back(std::move(texture));
  return m;
}

// The unit cube, each side its own chart in a 3x2 atlas of solid cells (one colour per side), the chart inset
// by an eighth of a cell so that bilinear filtering stays inside its cell. Faces 0-5 use texture 0 and 6-11
// texture 1 (the same image in another size), so the renderer draws two groups.
constexpr Rgba8 kSideColors[6] = {{230, 40, 40, 255},  {40, 210, 40, 255},  {40, 60, 230, 255},
                                  {230, 220, 40, 255}, {220, 40, 220, 255}, {40, 220, 220, 255}};

Texture cell_texture(int cell) {
  Texture t;
  t.width = 3 * cell;
  t.height = 2 * cell;
  t.texels.resize(t.texel_count());
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      // Row 0 is the top, v = 1: cells q = 0..2 are the bottom row (v < 0.5).
      const int q = x / cell + 3 * (y < cell ? 1 : 0);
      t.texels[static_cast<std::size_t>(y * t.width + x)] = kSideColors[q];
    }
  return t;
}

Mesh seamed_cube() {
  Mesh m = test::textured_cube(true);
  for (int q = 0; q < 6; ++q) {
    const float u0 = static_cast<float>(q % 3) / 3.0f, v0 = static_cast<float>(q / 3) / 2.0f;
    const float iu = 1.0f / 24.0f, iv = 1.0f / 16.0f;  // an eighth of a cell
    Vec2f* uv = &m.uvs[4 * static_cast<std::size_t>(q)];
    uv[0] = {u0 + iu, v0 + iv};
    uv[1] = {u0 + 1.0f / 3.0f - iu, v0 + iv};
    uv[2] = {u0 + 1.0f / 3.0f - iu, v0 + 0.5f - iv};
    uv[3] = {u0 + iu, v0 + 0.5f - iv};
  }
  m.textures = {cell_texture(16), cell_texture(8)};
  compute_vertex_normals(m);
  m.ensure_colors();
  m.ensure_materials();
  return m;
}

// ---- The GPU layout ----------------------------------------------------------------------------------------

std::uint32_t mesh_vertex_of(const GpuMeshLayout& layout, std::uint32_t gpu) {
  return gpu < layout.mesh_vertices ? gpu : layout.extra_vertex[gpu - layout.mesh_vertices];
}

TEST(GpuLayout, EveryCornerGetsAGpuVertexWithItsPositionAndUv) {
  const Mesh cube = test::textured_cube(true);
  const GpuMeshLayout layout = build_gpu_layout(cube);
  ASSERT_TRUE(layout.textured);
  // Each cube vertex lies on three sides, each with its own chart: three distinct UVs, so two extra copies.
  EXPECT_EQ(layout.gpu_vertex_count(), 24u);
  ASSERT_EQ(layout.triangles.size(), cube.face_count());
  for (std::size_t i = 0; i < layout.triangles.size(); ++i) {
    const std::size_t f = layout.order[i];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t gpu = layout.triangles[i][k];
      ASSERT_LT(gpu, layout.gpu_vertex_count());
      EXPECT_EQ(mesh_vertex_of(layout, gpu), cube.triangles[f][k]);
      EXPECT_EQ(layout.uvs[gpu], test::corner_uv(cube, f, k));  // bit for bit
    }
  }
  // No two GPU vertices have the same mesh vertex and UV.
  std::set<std::tuple<std::uint32_t, float, float>> distinct;
  for (std::uint32_t g = 0; g < layout.gpu_vertex_count(); ++g)
    distinct.insert({mesh_vertex_of(layout, g), layout.uvs[g].x(), layout.uvs[g].y()});
  EXPECT_EQ(distinct.size(), layout.gpu_vertex_count());
  // Two textures, faces 0-5 and 6-11: drawn in mesh order, two groups.
  ASSERT_EQ(layout.groups.size(), 2u);
  EXPECT_EQ(layout.groups[0].texture, 0u);
  EXPECT_EQ(layout.groups[0].face_count, 6u);
  EXPECT_EQ(layout.groups[1].first_face, 6u);
  for (std::uint32_t f = 0; f < 12; ++f) EXPECT_EQ(layout.order[f], f);
}

TEST(GpuLayout, CopiesOfRangesAndTextureGroupsMatchBruteForce) {
  // A grid whose UV map is cut along a column (a seam: the vertices there have two UVs) and whose faces
  // alternate irregularly between three textures.
  Mesh m = test::grid_plane(9, 7, 0.1f);
  for (const Vec3f& p : m.positions) m.uvs.emplace_back(p.x(), p.y());
  m.uv_triangles = m.triangles;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    Triangle& t = m.uv_triangles[f];
    const bool right = (m.positions[m.triangles[f][0]].x() + m.positions[m.triangles[f][1]].x() +
                        m.positions[m.triangles[f][2]].x()) > 3 * 0.5f;
    if (!right) continue;
    for (int k = 0; k < 3; ++k) {
      // The right half's corners get their own UV (shifted), so the seam column's vertices have two.
      m.uvs.push_back(m.uvs[t[k]] + Vec2f(0.5f, 0));
      t[k] = static_cast<std::uint32_t>(m.uvs.size() - 1);
    }
  }
  for (int t = 0; t < 3; ++t) m.textures.push_back(test::patterned_texture(4, 4, static_cast<std::uint8_t>(t)));
  for (std::size_t f = 0; f < m.face_count(); ++f) m.face_textures.push_back(static_cast<std::uint16_t>((f * 7 / 3) % 3));
  m.validate();
  const GpuMeshLayout layout = build_gpu_layout(m);
  ASSERT_TRUE(layout.textured);

  // Brute force: the distinct UVs of each vertex.
  std::vector<std::set<std::pair<float, float>>> uvs_of(m.vertex_count());
  for (std::size_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k) uvs_of[m.triangles[f][k]].insert({test::corner_uv(m, f, k).x(), test::corner_uv(m, f, k).y()});
  std::size_t expected_extras = 0;
  for (const auto& s : uvs_of) expected_extras += s.empty() ? 0 : s.size() - 1;
  EXPECT_EQ(layout.extra_count(), expected_extras);
  EXPECT_EQ(expected_extras, 8u);  // the 8 vertices of the seam column x = 0.5 (one copy each)

  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const auto first = static_cast<std::uint32_t>(rng() % m.vertex_count());
    const auto count = static_cast<std::uint32_t>(rng() % (m.vertex_count() - first + 1));
    const VertexRange copies = layout.copies_of({first, count});
    std::set<std::uint32_t> expected, got;
    for (std::uint32_t g = static_cast<std::uint32_t>(m.vertex_count()); g < layout.gpu_vertex_count(); ++g)
      if (const std::uint32_t v = mesh_vertex_of(layout, g); v >= first && v < first + count) expected.insert(g);
    for (std::uint32_t g = copies.first; g < copies.first + copies.count; ++g) got.insert(g);
    ASSERT_EQ(got, expected) << "range " << first << " + " << count;
  }

  // Faces grouped by texture, stably; position inverts order.
  std::size_t i = 0;
  for (const GpuMeshLayout::Group& g : layout.groups) {
    ASSERT_EQ(g.first_face, i);
    std::uint32_t previous = 0;
    for (std::uint32_t j = 0; j < g.face_count; ++j, ++i) {
      const std::uint32_t f = layout.order[i];
      EXPECT_EQ(m.face_texture(f), g.texture);
      if (j > 0) {
        EXPECT_GT(f, previous);
      }
      previous = f;
      EXPECT_EQ(layout.position[f], i);
    }
  }
  EXPECT_EQ(i, m.face_count());
  EXPECT_EQ(layout.groups.size(), 3u);
}

TEST(GpuLayout, UntexturedMeshesKeepTheirOwnVertices) {
  Mesh m = test::icosphere(1);
  EXPECT_FALSE(build_gpu_layout(m).textured);
  Mesh uvs_only = test::textured_cube(false);
  uvs_only.textures.clear();
  EXPECT_FALSE(build_gpu_layout(uvs_only).textured);  // UVs without an image: drawn with vertex colours
  EXPECT_EQ(full_upload_bytes(m), m.vertex_count() * vertex_bytes(attribute::kAll) + m.face_count() * 12);
}

// ---- The null renderer -------------------------------------------------------------------------------------

TEST(NullRendererTexels, RecordsTexelRectsAndRefusesBadOnes) {
  Mesh cube = seamed_cube();
  NullRenderer r;
  const std::vector<TexelRect> rects = {{2, 3, 4, 5}, {0, 0, 48, 1}};
  EXPECT_THROW(r.upload_texels(cube, 0, rects), InvalidInput);  // nothing uploaded yet
  r.upload_mesh(cube);
  // 24 GPU vertices (every vertex on three charts) with 8 bytes of UV each; textures counted apart.
  EXPECT_EQ(r.counters().mesh_bytes, 24 * (vertex_bytes(attribute::kAll) + 8) + 12 * 12);
  EXPECT_EQ(r.counters().texture_bytes, (48 * 32 + 24 * 16) * 4u);
  r.upload_texels(cube, 0, rects);
  ASSERT_EQ(r.texel_uploads().size(), 1u);
  EXPECT_EQ(r.texel_uploads()[0].texture, 0u);
  EXPECT_EQ(r.texel_uploads()[0].rects, rects);
  EXPECT_EQ(r.counters().texture_bytes, (48 * 32 + 24 * 16 + 20 + 48) * 4u);
  // A colour range reaches the copies: vertices 0-1 have 2 extra copies each.
  const std::vector<VertexRange> range = {{0, 2}};
  const std::uint64_t before = r.counters().mesh_bytes;
  r.upload_ranges(cube, range, attribute::kColors);
  EXPECT_EQ(r.counters().mesh_bytes - before, 6 * kColorBytes);

  for (const TexelRect bad : {TexelRect{-1, 0, 2, 2}, TexelRect{0, 0, 49, 1}, TexelRect{40, 30, 8, 3},
                              TexelRect{0, 0, -1, 1}})
    EXPECT_THROW(r.upload_texels(cube, 0, std::span(&bad, 1)), InvalidInput) << bad.x << " " << bad.width;
  EXPECT_THROW(r.upload_texels(cube, 2, rects), InvalidInput);  // no texture 2
  Mesh resized = cube;
  resized.textures[0] = cell_texture(4);
  const TexelRect small{0, 0, 1, 1};
  EXPECT_THROW(r.upload_texels(resized, 0, std::span(&small, 1)), InvalidInput);  // size differs from the GPU's
  EXPECT_EQ(r.texel_uploads().size(), 1u);

  // A texel upload makes the next frame full (lazy redraw follows colours and materials only).
  FrameDesc frame;
  frame.width = frame.height = 8;
  r.draw(frame, {});
  r.draw(frame, {});
  EXPECT_EQ(r.counters().last_kind, FrameKind::lazy);
  r.upload_texels(cube, 1, std::span(&small, 1));
  r.draw(frame, {});
  EXPECT_EQ(r.last_full_reason(), FullReason::texture);
}

TEST(MeshSyncTexels, MarkedRectsGoOutWithTheNextFlush) {
  Mesh cube = seamed_cube();
  NullRenderer r;
  MeshSync sync;
  sync.flush(r, cube);
  const std::vector<TexelRect> a = {{1, 1, 2, 2}}, b = {{5, 6, 3, 1}, {0, 0, 1, 1}};
  sync.mark_texels(1, a);
  sync.mark_texels(0, b);
  sync.mark_texels(1, b);
  EXPECT_TRUE(sync.pending());
  const FrameUpload up = sync.flush(r, cube);
  EXPECT_EQ(up.texel_rects, 5u);
  EXPECT_EQ(up.texture_bytes, (4 + 3 + 1 + 3 + 1) * 4u);
  ASSERT_EQ(r.texel_uploads().size(), 2u);  // one call per texture, in texture order
  EXPECT_EQ(r.texel_uploads()[0].texture, 0u);
  EXPECT_EQ(r.texel_uploads()[0].rects, b);
  EXPECT_EQ(r.texel_uploads()[1].texture, 1u);
  EXPECT_EQ(r.texel_uploads()[1].rects.size(), 3u);
  EXPECT_FALSE(sync.pending());
  // After a full upload is pending, marked texels are not sent separately (the full upload has them).
  sync.mark_all();
  sync.mark_texels(0, a);
  sync.flush(r, cube);
  EXPECT_EQ(r.texel_uploads().size(), 2u);
}

// ---- OpenGL against a CPU reference ------------------------------------------------------------------------

Vec3f sample_bilinear_repeat(const Texture& t, const Vec2f& uv) {
  // GL's coordinates: s = u, t = 1 - v over rows stored top first; texel centres at half integers.
  const double x = static_cast<double>(uv.x()) * t.width - 0.5, y = (1.0 - static_cast<double>(uv.y())) * t.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  auto wrap = [](long i, int n) { return static_cast<int>(((i % n) + n) % n); };
  auto texel = [&](long cx, long cy) -> Eigen::Vector3d {
    const Rgba8 c = t.texels[static_cast<std::size_t>(wrap(cy, t.height) * t.width + wrap(cx, t.width))];
    return Eigen::Vector3d(c.r, c.g, c.b) / 255.0;
  };
  const long x0 = static_cast<long>(fx), y0 = static_cast<long>(fy);
  const Eigen::Vector3d c = (1 - ay) * ((1 - ax) * texel(x0, y0) + ax * texel(x0 + 1, y0)) +
                            ay * ((1 - ax) * texel(x0, y0 + 1) + ax * texel(x0 + 1, y0 + 1));
  return c.cast<float>();
}

// What the vertex shader computes for one vertex: the diffuse factor and the specular term.
struct VertexLight {
  double light = 0, specular = 0;
};

VertexLight light_vertex(const Mesh& mesh, std::size_t v, const Eigen::Matrix4f& model_view, float ambient) {
  const Eigen::Vector4f eye4 = model_view * mesh.positions[v].homogeneous();
  const Eigen::Vector3d eye = eye4.head<3>().cast<double>();
  const Eigen::Vector3d to_eye = (-eye).normalized();
  Eigen::Vector3d n = (model_view.topLeftCorner<3, 3>() * mesh.normals[v]).cast<double>();
  n = n.norm() > 1e-20 ? n.normalized() : to_eye;
  if (n.dot(to_eye) < 0) n = -n;
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.45, 1.0).normalized();
  const double diffuse = std::max(n.dot(light), 0.0);
  const Eigen::Vector3d halfway = (light + to_eye).normalized();
  const Material m = mesh.has_materials() ? mesh.materials[v] : kDefaultMaterial;
  const double exponent = std::max(1.0, static_cast<double>(m.shininess));
  const double specular = diffuse > 0 ? m.specular / 255.0 * std::pow(std::max(n.dot(halfway), 0.0), exponent) : 0.0;
  return {ambient + (1 - ambient) * diffuse, specular};
}

struct Comparison {
  std::size_t interior = 0, interior_bad = 0;  // pixels at least a pixel inside their triangle
  std::size_t edge = 0, edge_bad = 0;          // pixels near an edge: must match one of the faces there
  int worst = 0;                               // the largest interior channel difference
  std::string first_bad;
};

// Casts a ray through every pixel centre, takes the nearest face (brute force), interpolates UV, colour and
// the per-vertex light with the hit's barycentrics (perspective-correct, as GL's), samples the texture
// bilinearly with wrapping and compares with `image` within `tolerance` levels per channel.
Comparison compare_with_reference(const Mesh& mesh, const FrameDesc& frame, const RgbaImage& image, int tolerance) {
  const Eigen::Matrix4f model_view = frame.view * frame.model;
  const Eigen::Matrix4d mvp = (frame.projection * model_view).cast<double>();
  const Eigen::Matrix4d inverse = mvp.inverse();
  std::vector<VertexLight> lights(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) lights[v] = light_vertex(mesh, v, model_view, frame.ambient);
  const int w = frame.width, h = frame.height;
  // Window coordinates (pixels, y down) of each vertex.
  std::vector<Eigen::Vector2d> window(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Eigen::Vector4d c = mvp * mesh.positions[v].cast<double>().homogeneous();
    window[v] = {(c.x() / c.w() + 1) / 2 * w, (1 - c.y() / c.w()) / 2 * h};
  }
  auto segment_distance = [](const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-30), 0.0, 1.0);
    return (p - (a + t * ab)).norm();
  };
  // Distance from p to the triangle (0 inside), in pixels.
  auto triangle_distance = [&](const Eigen::Vector2d& p, const Triangle& t) {
    const Eigen::Vector2d &a = window[t[0]], &b = window[t[1]], &c = window[t[2]];
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
    const double d0 = cross(b - a, p - a), d1 = cross(c - b, p - b), d2 = cross(a - c, p - c);
    const bool inside = (d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0);
    const double edge = std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
    return inside ? -edge : edge;
  };
  // The colour face f shows at the point of the ray through the pixel on f's plane.
  auto shade = [&](std::size_t f, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) -> std::optional<Rgba8> {
    const Triangle& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const Eigen::Vector3d e1 = b - a, e2 = c - a, pv = dir.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300) return std::nullopt;
    const Eigen::Vector3d tv = origin - a, qv = tv.cross(e1);
    const double b1 = tv.dot(pv) / det, b2 = dir.dot(qv) / det, b0 = 1 - b1 - b2;
    const double bary[3] = {b0, b1, b2};
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    Eigen::Vector3d color = Eigen::Vector3d::Zero();
    double light = 0, specular = 0;
    for (int k = 0; k < 3; ++k) {
      uv += bary[k] * test::corner_uv(mesh, f, k).cast<double>();
      const Rgba8 vc = mesh.colors[t[k]];
      color += bary[k] * Eigen::Vector3d(vc.r, vc.g, vc.b) / 255.0;
      light += bary[k] * lights[t[k]].light;
      specular += bary[k] * lights[t[k]].specular;
    }
    const Vec3f texel = sample_bilinear_repeat(mesh.textures[mesh.face_texture(f)], uv.cast<float>());
    auto level = [&](int i) {
      const double x = texel[i] * color[i] * light + specular;
      return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255));
    };
    return Rgba8{level(0), level(1), level(2), 255};
  };
  auto close = [&](Rgba8 a, Rgba8 b, int tol) {
    return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
  };
  auto diff = [](Rgba8 a, Rgba8 b) { return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)}); };

  Comparison out;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      const double nx = p.x() / w * 2 - 1, ny = 1 - p.y() / h * 2;
      const Eigen::Vector4d near4 = inverse * Eigen::Vector4d(nx, ny, -1, 1), far4 = inverse * Eigen::Vector4d(nx, ny, 1, 1);
      const Eigen::Vector3d origin = near4.head<3>() / near4.w(), dir = far4.head<3>() / far4.w() - origin;
      // The nearest face whose triangle contains the pixel centre, and the faces within a pixel of it.
      std::optional<std::size_t> hit;
      double hit_depth = 0, hit_inside = 0;
      std::vector<std::size_t> near_faces;
      for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        const double d = triangle_distance(p, mesh.triangles[f]);
        if (d <= 1.0) near_faces.push_back(f);
        if (d > 0) continue;
        // Depth along the ray: the barycentric solve's parameter.
        const Triangle& t = mesh.triangles[f];
        const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
        const Eigen::Vector3d normal = (mesh.positions[t[1]] - mesh.positions[t[0]]).cross(mesh.positions[t[2]] - mesh.positions[t[0]]).cast<double>();
        const double denom = normal.dot(dir);
        if (std::abs(denom) < 1e-300) continue;
        const double s = normal.dot(a - origin) / denom;
        if (!hit || s < hit_depth) {
          hit = f;
          hit_depth = s;
          hit_inside = -d;
        }
      }
      const Rgba8 got = image.at(x, y);
      if (hit && hit_inside >= 1.0) {
        ++out.interior;
        const Rgba8 want = *shade(*hit, origin, dir);
        const int d = diff(got, want);
        out.worst = std::max(out.worst, d);
        if (d > tolerance) {
          if (out.interior_bad++ == 0)
            out.first_bad = "pixel " + std::to_string(x) + "," + std::to_string(y) + " face " + std::to_string(*hit) +
                            ": got " + std::to_string(got.r) + " " + std::to_string(got.g) + " " + std::to_string(got.b) +
                            ", want " + std::to_string(want.r) + " " + std::to_string(want.g) + " " + std::to_string(want.b);
        }
      } else if (!near_faces.empty()) {
        ++out.edge;
        bool ok = close(got, frame.background, 0);
        for (const std::size_t f : near_faces) {
          if (ok) break;
          const auto want = shade(f, origin, dir);
          ok = want && close(got, *want, tolerance + 2);
        }
        out.edge_bad += ok ? 0 : 1;
      } else {
        // Far from every triangle: the background, exactly.
        ++out.edge;
        out.edge_bad += got == frame.background ? 0 : 1;
      }
    }
  }
  return out;
}

class TexturedGlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      context_ = std::make_unique<HeadlessContext>();
    } catch (const GlError& e) {
      GTEST_SKIP() << "no headless OpenGL context: " << e.what();
    }
    renderer_ = std::make_unique<GlRenderer>(GlRendererOptions{.offscreen = true});
  }
  void TearDown() override {
    renderer_.reset();
    context_.reset();
  }
  RgbaImage draw(Renderer& r, const FrameDesc& frame) {
    r.draw(frame, {});
    return r.read_pixels();
  }
  std::unique_ptr<HeadlessContext> context_;
  std::unique_ptr<GlRenderer> renderer_;
};

FrameDesc view_of(const Mesh& mesh, int width, int height, float azimuth, float elevation) {
  SnapshotOptions options;
  options.width = width;
  options.height = height;
  options.azimuth_deg = azimuth;
  options.elevation_deg = elevation;
  return frame_for(camera_for(mesh, options), width, height);
}

std::size_t count_differing_pixels(const RgbaImage& a, const RgbaImage& b) {
  if (a.width != b.width || a.height != b.height) return static_cast<std::size_t>(-1);
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) n += a.pixels[i] == b.pixels[i] ? 0 : 1;
  return n;
}

// A textured, coloured, shiny grid seen at a slant (perspective): every pixel as the CPU reference has it.
TEST_F(TexturedGlTest, QuadMatchesTheCpuReferencePixelByPixel) {
  const Mesh mesh = textured_grid(4, ramp_texture(16, 12));
  for (const auto& [azimuth, elevation] : {std::pair{0.0f, 0.0f}, {35.0f, 25.0f}, {-50.0f, -30.0f}}) {
    const FrameDesc frame = view_of(mesh, 160, 120, azimuth, elevation);
    renderer_->upload_mesh(mesh);
    const RgbaImage image = draw(*renderer_, frame);
    const Comparison c = compare_with_reference(mesh, frame, image, 3);
    EXPECT_GT(c.interior, 1500u) << azimuth;
    EXPECT_EQ(c.interior_bad, 0u) << azimuth << ": " << c.first_bad << " (worst " << c.worst << ")";
    EXPECT_EQ(c.edge_bad, 0u) << azimuth << " of " << c.edge;
  }
}

// The seamed cube from three corners: each side shows its own chart's colour up to its edges, and no pixel
// along an edge has a colour of neither side (a missing vertex split would interpolate across charts).
TEST_F(TexturedGlTest, CubeSeamsShowOnlyEachSidesOwnChart) {
  const Mesh cube = seamed_cube();
  renderer_->upload_mesh(cube);
  for (const auto& [azimuth, elevation] : {std::pair{35.0f, 30.0f}, {-130.0f, -35.0f}, {160.0f, 10.0f}}) {
    const FrameDesc frame = view_of(cube, 150, 130, azimuth, elevation);
    const RgbaImage image = draw(*renderer_, frame);
    const Comparison c = compare_with_reference(cube, frame, image, 3);
    EXPECT_GT(c.interior, 3000u);
    EXPECT_EQ(c.interior_bad, 0u) << c.first_bad << " (worst " << c.worst << ")";
    EXPECT_EQ(c.edge_bad, 0u) << "of " << c.edge << " edge pixels";
  }
}

// Changing texels in rectangles and uploading only them gives the frame a full upload of the changed mesh
// gives, bit for bit; and the change shows.
TEST_F(TexturedGlTest, PartialTextureUploadEqualsFullUpload) {
  Mesh cube = seamed_cube();
  GlRenderer full({.offscreen = true, .lazy_redraw = false});
  renderer_->upload_mesh(cube);
  const FrameDesc frame = view_of(cube, 140, 120, 35, 30);
  const RgbaImage before = draw(*renderer_, frame);
  std::mt19937 rng(11);
  std::vector<TexelRect> rects[2];
  for (int i = 0; i < 6; ++i) {
    const std::uint32_t t = static_cast<std::uint32_t>(i % 2);
    Texture& tex = cube.textures[t];
    const int w = 1 + static_cast<int>(rng() % 9), h = 1 + static_cast<int>(rng() % 7);
    const int x = static_cast<int>(rng() % static_cast<unsigned>(tex.width - w + 1));
    const int y = static_cast<int>(rng() % static_cast<unsigned>(tex.height - h + 1));
    for (int yy = y; yy < y + h; ++yy)
      for (int xx = x; xx < x + w; ++xx)
        tex.texels[static_cast<std::size_t>(yy * tex.width + xx)] = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), 0, 255};
    rects[t].push_back({x, y, w, h});
  }
  // A rectangle in the middle of a row (the row length and skips matter) over the visible +z side (q = 1).
  for (int yy = 20; yy < 26; ++yy)
    for (int xx = 18; xx < 30; ++xx) cube.textures[0].texels[static_cast<std::size_t>(yy * 48 + xx)] = {255, 255, 255, 255};
  rects[0].push_back({18, 20, 12, 6});
  for (std::uint32_t t = 0; t < 2; ++t) renderer_->upload_texels(cube, t, rects[t]);
  const RgbaImage partial = draw(*renderer_, frame);
  full.upload_mesh(cube);
  const RgbaImage reference = draw(full, frame);
  EXPECT_EQ(count_differing_pixels(partial, reference), 0u);
  EXPECT_GT(count_differing_pixels(before, partial), 50u);
  EXPECT_EQ(renderer_->last_full_reason(), FullReason::texture);
}

// Vertex colours painted on a textured mesh with two textures, seam vertices among them (each has copies):
// lazy frames equal full redraws pixel for pixel, and they are lazy. The cube is subdivided twice (192 faces,
// its seams kept) so that a stroke touches few enough faces for a lazy frame; vertices 0-7 are its corners.
TEST_F(TexturedGlTest, LazyRedrawOfATexturedMeshIsPixelIdentical) {
  Mesh cube = subdivide_midpoint(seamed_cube(), 2);
  compute_vertex_normals(cube);
  cube.ensure_colors();
  cube.ensure_materials();
  ASSERT_GT(build_gpu_layout(cube).extra_count(), 16u);
  GlRenderer full({.offscreen = true, .lazy_redraw = false});
  MeshSync sync(0);
  const FrameDesc frame = view_of(cube, 128, 112, 35, 30);
  sync.flush(*renderer_, cube);
  full.upload_mesh(cube);
  EXPECT_EQ(count_differing_pixels(draw(*renderer_, frame), draw(full, frame)), 0u);
  const RgbaImage before = renderer_->read_pixels();
  const std::vector<std::vector<std::uint32_t>> strokes = {{6}, {5, 7}, {1, 2}};
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    for (const std::uint32_t v : strokes[i]) cube.colors[v] = {static_cast<std::uint8_t>(60 * i), 90, 30, 255};
    if (i == 2) for (const std::uint32_t v : strokes[i]) cube.materials[v] = {255, 4};
    sync.mark_vertices(strokes[i], i == 2 ? attribute::kColors | attribute::kMaterials : attribute::kColors);
    sync.flush(*renderer_, cube);
    full.upload_mesh(cube);
    const RgbaImage lazy_image = draw(*renderer_, frame);
    EXPECT_EQ(renderer_->counters().last_kind, FrameKind::lazy) << i << ": " << to_string(renderer_->last_full_reason());
    EXPECT_EQ(count_differing_pixels(lazy_image, draw(full, frame)), 0u) << "stroke " << i;
  }
  EXPECT_GT(count_differing_pixels(before, renderer_->read_pixels()), 300u);
}

TEST_F(TexturedGlTest, RefusesATextureLargerThanTheGpuAllows) {
  Mesh cube = seamed_cube();
  // A texture wider than any GPU's GL_MAX_TEXTURE_SIZE (16384 on llvmpipe, 32768 at most today), one row
  // high so the test needs little memory.
  constexpr int kWide = 100000;
  cube.textures[1].width = kWide;
  cube.textures[1].height = 1;
  cube.textures[1].texels.assign(kWide, Rgba8{});
  try {
    renderer_->upload_mesh(cube);
    FAIL() << "a texture wider than GL_MAX_TEXTURE_SIZE was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("texture 1"), std::string::npos) << e.what();
  }
}

// ---- `scanpaint render` of a textured OBJ --------------------------------------------------------------------

#ifdef SCANPAINT_CLI_PATH
TEST(RenderCommandTextured, ObjShowsItsTextureWhereTheUvsPutIt) {
  test::TempDir dir;
  // A square facing +z with a texture of four solid quadrants: red top left, green top right, blue bottom
  // left, yellow bottom right (rows top first; v up).
  Mesh quad = test::grid_plane(2, 2, 1.0f, Vec3f(-1, -1, 0));
  for (const Vec3f& p : quad.positions) quad.uvs.emplace_back((p.x() + 1) / 2, (p.y() + 1) / 2);
  quad.uv_triangles = quad.triangles;
  Texture t;
  t.name = "quadrants.png";
  t.width = t.height = 32;
  const Rgba8 colors[4] = {{230, 30, 30, 255}, {30, 220, 30, 255}, {30, 30, 230, 255}, {230, 220, 30, 255}};
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) t.texels.push_back(colors[(y >= 16 ? 2 : 0) + (x >= 16 ? 1 : 0)]);
  quad.textures.push_back(t);
  io::write_mesh(quad, dir / "quad.obj");
  const std::string command = std::string(SCANPAINT_CLI_PATH) + " render " + (dir / "quad.obj").string() + " -o " +
                              (dir / "quad.png").string() + " --width 120 --height 120 --elevation 0 >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const RgbaImage image = read_image(dir / "quad.png");
  SnapshotOptions options;
  options.width = options.height = 120;
  options.elevation_deg = 0;
  const OrbitCamera camera = camera_for(quad, options);
  const Vec3f centres[4] = {{-0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}};
  for (int q = 0; q < 4; ++q) {
    const auto px = camera.project(centres[q], 120, 120);
    ASSERT_TRUE(px);
    const Rgba8 c = image.at(static_cast<int>(px->x()), static_cast<int>(px->y()));
    // Lit by the headlight (ambient 0.25 + 0.75 n.l, plus a little specular): the quadrant's colour, darker.
    const Rgba8 want = colors[q];
    for (const auto& [got_channel, want_channel] : {std::pair{c.r, want.r}, {c.g, want.g}, {c.b, want.b}}) {
      if (want_channel > 200) {
        EXPECT_GT(got_channel, 170) << "quadrant " << q;
      } else {
        EXPECT_LT(got_channel, 70) << "quadrant " << q;
      }
    }
  }
}
#endif

}  // namespace
}  // namespace scanpaint::render
