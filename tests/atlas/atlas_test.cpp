#include "atlas/atlas.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "atlas/charts.h"
#include "atlas/flatten.h"
#include "atlas/pack.h"
#include "atlas/texel_raster.h"
#include "atlas_validity.h"
#include "core/errors.h"
#include "core/subdivide.h"
#include "io/mesh_io.h"
#include "support/test_meshes.h"

namespace scanpaint::atlas {
namespace {

using Vec2d = Eigen::Vector2d;

double surface_area(const Mesh& mesh) {
  double a = 0;
  for (const Triangle& t : mesh.triangles) a += 0.5 * face_normal_weighted(mesh, t).norm();
  return a;
}

// The atlas applied to a copy of the mesh, checked by atlas_validity (independent of the atlas code).
void expect_valid(const Mesh& input, const Atlas& atlas) {
  Mesh mesh = input;
  apply_atlas(mesh, atlas);
  ASSERT_NO_THROW(mesh.validate());
  const test::ValidityReport r = test::check_atlas(mesh, atlas);
  EXPECT_EQ(r.flipped, 0u) << r.first_problem;
  EXPECT_EQ(r.overlapping_pairs, 0u) << r.first_problem;
  EXPECT_EQ(r.outside, 0u);
  EXPECT_EQ(r.shared_across_charts, 0u);
  EXPECT_EQ(r.not_discs, 0u) << r.first_problem;
  EXPECT_EQ(r.charts, atlas.charts.size());
  // Every face in exactly one chart: the charts' face counts add up to the faces.
  std::size_t faces = 0;
  for (const ChartReport& c : atlas.charts) faces += c.faces;
  EXPECT_EQ(faces, mesh.face_count());
  // The rasterizer (exact top-left rule) never gives a texel centre to two faces: no overlap at texel scale,
  // at the atlas's size and at four times it.
  for (const int scale : {1, 4}) {
    const int w = atlas.width * scale, h = atlas.height * scale;
    if (static_cast<double>(w) * h > 3e7) continue;
    std::vector<std::uint8_t> count(static_cast<std::size_t>(w) * h, 0);
    std::size_t twice = 0;
    for_each_texel(mesh, w, h, [&](const TexelHit& hit) {
      if (++count[static_cast<std::size_t>(hit.row) * w + hit.x] == 2) ++twice;
    });
    EXPECT_EQ(twice, 0u) << "scale " << scale;
  }
}

Mesh cube_of_grids(int n) {
  // Six n x n grids on the faces of a unit cube, sharing their edges' vertices (welded), outward-facing.
  Mesh mesh;
  std::map<std::array<int, 3>, std::uint32_t> index;
  auto vertex = [&](std::array<int, 3> p) {
    auto [it, inserted] = index.try_emplace(p, static_cast<std::uint32_t>(mesh.positions.size()));
    if (inserted) mesh.positions.emplace_back(p[0] / float(n), p[1] / float(n), p[2] / float(n));
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto at = [&](int a, int b) {
            std::array<int, 3> p{};
            p[axis] = side * n;
            p[(axis + 1) % 3] = a;
            p[(axis + 2) % 3] = b;
            return vertex(p);
          };
          const std::uint32_t v00 = at(i, j), v10 = at(i + 1, j), v11 = at(i + 1, j + 1), v01 = at(i, j + 1);
          if (side == 1) {
            mesh.triangles.push_back({v00, v10, v11});
            mesh.triangles.push_back({v00, v11, v01});
          } else {
            mesh.triangles.push_back({v00, v11, v10});
            mesh.triangles.push_back({v00, v01, v11});
          }
        }
  return mesh;
}

TEST(Atlas, FlatGridIsOneChartWithoutStretch) {
  const Mesh grid = scanpaint::test::grid_plane(12, 7, 0.25f);
  AtlasOptions options;
  options.texel_size = 0.01;
  const Atlas atlas = compute_atlas(grid, options);
  ASSERT_EQ(atlas.charts.size(), 1u);
  EXPECT_NEAR(atlas.l2_stretch, 1.0, 1e-6);
  EXPECT_NEAR(atlas.linf_stretch, 1.0, 1e-6);
  // 3 x 1.75 units at 100 texels per unit (a texel more where rounding lands just above), either way round,
  // plus the gutter on every side.
  const int g = options.gutter;
  EXPECT_GE(std::max(atlas.width, atlas.height), 300 + 2 * g);
  EXPECT_LE(std::max(atlas.width, atlas.height), 301 + 2 * g);
  EXPECT_GE(std::min(atlas.width, atlas.height), 175 + 2 * g);
  EXPECT_LE(std::min(atlas.width, atlas.height), 176 + 2 * g);
  EXPECT_NEAR(atlas.area_fraction, 300.0 * 175.0 / (atlas.width * atlas.height), 1e-6);
  expect_valid(grid, atlas);
}

TEST(Atlas, CubeChartsAreItsSixFaces) {
  const Mesh cube = cube_of_grids(4);
  AtlasOptions options;
  options.texel_size = 1.0 / 64;
  const Atlas atlas = compute_atlas(cube, options);
  EXPECT_EQ(atlas.charts.size(), 6u);
  for (const ChartReport& c : atlas.charts) {
    EXPECT_EQ(c.faces, 32u);
    EXPECT_NEAR(c.l2_stretch, 1.0, 1e-6);
  }
  // Every face of a chart has the same normal: charts end at the creases.
  std::map<std::uint32_t, Vec3f> chart_normal;
  for (std::uint32_t f = 0; f < cube.face_count(); ++f) {
    const Vec3f n = face_normal_weighted(cube, cube.triangles[f]).normalized();
    auto [it, inserted] = chart_normal.try_emplace(atlas.face_chart[f], n);
    EXPECT_GT(it->second.dot(n), 0.999f) << f;
  }
  // Six 64 x 64 squares with gutters: the packing wastes little.
  EXPECT_GT(atlas.area_fraction, 0.6);
  expect_valid(cube, atlas);
}

TEST(Atlas, SphereChartsAreValidDiscsWithBoundedStretch) {
  const Mesh sphere = scanpaint::test::icosphere(3);  // 1,280 faces, closed
  AtlasOptions options;
  options.texel_size = 0.01;
  const Atlas atlas = compute_atlas(sphere, options);
  EXPECT_GE(atlas.charts.size(), 4u);
  EXPECT_LT(atlas.l2_stretch, 1.1);
  EXPECT_LT(atlas.linf_stretch, 2.0);
  for (const ChartReport& c : atlas.charts) EXPECT_GE(c.l2_stretch, 1.0 - 1e-9);  // Sander's L2 is >= 1
  EXPECT_GT(atlas.area_fraction, 0.4);
  expect_valid(sphere, atlas);
}

TEST(Atlas, OneChartForTheWholeSphereIsCutIntoDiscs) {
  // With no cone and no crease limit the growth covers the sphere but for one face (it refuses to close
  // it); whatever happens, every chart must come out a disc.
  const Mesh sphere = scanpaint::test::icosphere(2);
  AtlasOptions options;
  options.texel_size = 0.02;
  options.segment.max_cone_deg = 180;
  options.segment.max_crease_deg = 180;
  const Atlas atlas = compute_atlas(sphere, options);
  EXPECT_GE(atlas.charts.size(), 2u);
  EXPECT_GE(atlas.splits_not_disc + atlas.splits_flipped + atlas.splits_crossing, 1u);
  expect_valid(sphere, atlas);
}

TEST(Atlas, TorusChartsAreDiscs) {
  const Mesh torus = test::torus(40, 16);
  AtlasOptions options;
  options.texel_size = 0.02;
  options.segment.max_cone_deg = 180;  // let charts wrap around: they must be cut
  options.segment.max_crease_deg = 180;
  const Atlas atlas = compute_atlas(torus, options);
  expect_valid(torus, atlas);
  AtlasOptions normal_options;
  normal_options.texel_size = 0.02;
  expect_valid(torus, compute_atlas(torus, normal_options));
}

TEST(Atlas, OpenConeAndTwoComponents) {
  AtlasOptions options;
  options.texel_size = 0.01;
  expect_valid(scanpaint::test::open_cone(24), compute_atlas(scanpaint::test::open_cone(24), options));
  const Mesh two = scanpaint::test::two_components();
  const Atlas atlas = compute_atlas(two, options);
  expect_valid(two, atlas);
  // No chart holds faces of both tetrahedra (vertices 0-3 and 4-7).
  std::map<std::uint32_t, bool> first_component;
  for (std::uint32_t f = 0; f < two.face_count(); ++f) {
    const bool first = two.triangles[f][0] < 4;
    auto [it, inserted] = first_component.try_emplace(atlas.face_chart[f], first);
    EXPECT_EQ(it->second, first);
  }
}

TEST(Atlas, NonManifoldAndDegenerateFacesGetValidCharts) {
  Mesh mesh = scanpaint::test::bowtie_and_fan();
  // A zero-area face (collinear corners) and a face repeating a vertex.
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.push_back({5, 0, 0});
  mesh.positions.push_back({6, 0, 0});
  mesh.positions.push_back({7, 0, 0});
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({0, 1, 1});
  AtlasOptions options;
  options.texel_size = 0.05;
  const Atlas atlas = compute_atlas(mesh, options);
  EXPECT_EQ(atlas.uv_triangles.size(), mesh.face_count());
  expect_valid(mesh, atlas);
}

TEST(Atlas, RefusesBadOptionsAndMeshes) {
  const Mesh sphere = scanpaint::test::icosphere(1);
  AtlasOptions options;
  for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    options.texel_size = bad;
    EXPECT_THROW(compute_atlas(sphere, options), InvalidInput) << bad;
  }
  options.texel_size = 1e-6;  // a 12.6 unit^2 sphere at 1e-6: ~3.5M texels a side
  try {
    compute_atlas(sphere, options);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("largest texture"), std::string::npos) << e.what();
  }
  options.texel_size = 0.01;
  EXPECT_THROW(compute_atlas(Mesh{}, options), InvalidInput);
  Mesh broken = sphere;
  broken.triangles[0][0] = 999;
  EXPECT_THROW(compute_atlas(broken, options), InvalidInput);
}

TEST(Atlas, ApplyReplacesUvsAndDropsOldTextures) {
  Mesh mesh = scanpaint::test::icosphere(1);
  AtlasOptions options;
  options.texel_size = 0.05;
  const Atlas atlas = compute_atlas(mesh, options);
  mesh.textures.push_back(Texture{"old.png", 1, 1, {Rgba8{}}});
  const std::vector<Vec3f> positions = mesh.positions;
  apply_atlas(mesh, atlas);
  EXPECT_FALSE(mesh.has_textures());
  EXPECT_EQ(mesh.uv_triangles.size(), mesh.face_count());
  EXPECT_EQ(mesh.positions, positions);  // vertices untouched: seams live in the UVs only
  // A closed sphere needs seams: more UVs than vertices.
  EXPECT_GT(mesh.uvs.size(), mesh.vertex_count());
}

TEST(AtlasOnScan, GlmarkBunny) {
  const Mesh bunny = io::read_mesh(scanpaint::test::glmark2_bunny_path());
  ASSERT_EQ(bunny.face_count(), 69666u);
  AtlasOptions options;
  // About a 2048 x 2048 texture.
  options.texel_size = std::sqrt(surface_area(bunny) / (0.7 * 2048.0 * 2048.0));
  const Atlas atlas = compute_atlas(bunny, options);
  RecordProperty("charts", static_cast<int>(atlas.charts.size()));
  std::cout << "bunny: " << atlas.charts.size() << " charts, " << atlas.width << " x " << atlas.height
            << ", L2 stretch " << atlas.l2_stretch << ", Linf " << atlas.linf_stretch << ", area fraction "
            << atlas.area_fraction << ", splits " << atlas.splits_not_disc << "/" << atlas.splits_flipped << "/"
            << atlas.splits_crossing << ", projected " << atlas.projected_charts << "\n";
  EXPECT_LT(atlas.l2_stretch, 1.2);
  EXPECT_GT(atlas.area_fraction, 0.42);
  EXPECT_LT(atlas.width, 4096);
  EXPECT_LT(atlas.height, 4096);
  expect_valid(bunny, atlas);
}

// ---- pieces ----

TEST(ChartMesh, EulerCharacteristicAndLoopsOfKnownShapes) {
  auto all_faces = [](const Mesh& m) {
    std::vector<std::uint32_t> f(m.face_count());
    for (std::uint32_t i = 0; i < f.size(); ++i) f[i] = i;
    return f;
  };
  const Mesh grid = scanpaint::test::grid_plane(3, 3);
  const ChartMesh disc = build_chart_mesh(grid, build_face_adjacency(grid), all_faces(grid));
  EXPECT_EQ(disc.euler_characteristic(), 1);
  EXPECT_EQ(disc.boundary_loops, 1u);
  EXPECT_TRUE(disc.is_disc());
  const Mesh sphere = scanpaint::test::icosphere(1);
  const ChartMesh closed = build_chart_mesh(sphere, build_face_adjacency(sphere), all_faces(sphere));
  EXPECT_EQ(closed.euler_characteristic(), 2);
  EXPECT_EQ(closed.boundary_loops, 0u);
  EXPECT_FALSE(closed.is_disc());
  const Mesh torus = test::torus(8, 6);
  const ChartMesh ring = build_chart_mesh(torus, build_face_adjacency(torus), all_faces(torus));
  EXPECT_EQ(ring.euler_characteristic(), 0);
  EXPECT_EQ(ring.boundary_loops, 0u);
  // An annulus: the torus without two rings of quads (i = 0 and i = 4), leaving two tubes; one tube is a
  // cylinder with two boundary loops.
  std::vector<std::uint32_t> tube;
  for (std::uint32_t f = 0; f < torus.face_count(); ++f) {
    const int i = static_cast<int>(f / 12);
    if (i >= 1 && i <= 3) tube.push_back(f);
  }
  const FaceAdjacency adjacency = build_face_adjacency(torus);
  const ChartMesh cylinder = build_chart_mesh(torus, adjacency, tube);
  EXPECT_EQ(cylinder.euler_characteristic(), 0);
  EXPECT_EQ(cylinder.boundary_loops, 2u);
  EXPECT_FALSE(cylinder.is_disc());
  // Split in two: both halves connected and non-empty, together the tube.
  const auto halves = split_chart(adjacency, cylinder.faces);
  EXPECT_EQ(halves[0].size() + halves[1].size(), tube.size());
  EXPECT_FALSE(halves[0].empty());
  EXPECT_FALSE(halves[1].empty());
  // Two triangles meeting at one vertex: two local vertices there, two loops.
  Mesh bow;
  bow.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  bow.triangles = {{0, 1, 2}, {0, 3, 4}};
  const ChartMesh pinched = build_chart_mesh(bow, build_face_adjacency(bow), {0, 1});
  EXPECT_EQ(pinched.local_to_mesh.size(), 6u);
  EXPECT_EQ(pinched.boundary_loops, 2u);
  EXPECT_FALSE(pinched.is_disc());
}

TEST(FaceAdjacency, SkipsNonManifoldAndMisorientedEdges) {
  const Mesh m = scanpaint::test::bowtie_and_fan();
  const FaceAdjacency a = build_face_adjacency(m);
  // Symmetric: every link is mutual.
  for (std::uint32_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k)
      if (const std::int32_t g = a.neighbour[f][k]; g >= 0) {
        EXPECT_EQ(a.neighbour[g][a.opposite_edge[f][k]], int(f));
      }
  Mesh flipped;
  flipped.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  flipped.triangles = {{0, 1, 2}, {1, 2, 3}};  // both run edge 1 -> 2 the same way
  const FaceAdjacency b = build_face_adjacency(flipped);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(b.neighbour[0][k], -1);
}

TEST(Stretch, ClosedFormsOfScalings) {
  const Vec3d q0(0, 0, 0), q1(1, 0, 0), q2(0, 1, 0);
  // UV = 3D: isometry.
  TriangleStretch s = triangle_stretch(q0, q1, q2, {0, 0}, {1, 0}, {0, 1});
  EXPECT_NEAR(s.l2, 1.0, 1e-12);
  EXPECT_NEAR(s.linf, 1.0, 1e-12);
  // UV scaled by (sx, sy): the map UV -> 3D has singular values 1/sx, 1/sy.
  const double sx = 2.0, sy = 0.5;
  s = triangle_stretch(q0, q1, q2, {0, 0}, {sx, 0}, {0, sy});
  EXPECT_NEAR(s.l2, std::sqrt(0.5 * (1 / (sx * sx) + 1 / (sy * sy))), 1e-12);
  EXPECT_NEAR(s.linf, 1 / sy, 1e-12);
  // Clockwise: infinite.
  EXPECT_TRUE(std::isinf(triangle_stretch(q0, q1, q2, {0, 0}, {0, 1}, {1, 0}).l2));
}

TEST(Flatten, LscmOfADevelopableStripIsIsometric) {
  // A grid bent into a quarter cylinder (developable): LSCM should unroll it with stretch 1 (up to the
  // chords' flatness, exact here since each triangle is flat and the strip unrolls along its ruling).
  Mesh m = scanpaint::test::grid_plane(8, 4, 0.2f);
  for (Vec3f& p : m.positions) {
    const float a = p.x() / 1.6f * float(M_PI) / 2;
    p = Vec3f(std::sin(a), p.y(), 1 - std::cos(a));
  }
  std::vector<std::uint32_t> faces(m.face_count());
  for (std::uint32_t i = 0; i < faces.size(); ++i) faces[i] = i;
  const ChartMesh chart = build_chart_mesh(m, build_face_adjacency(m), faces);
  const Flattening flat = flatten_chart(m, chart);
  EXPECT_TRUE(flat.valid());
  EXPECT_TRUE(flat.solved);
  const ChartStretch s = chart_stretch(m, chart, flat.uv);
  EXPECT_NEAR(s.l2, 1.0, 1e-4);
  EXPECT_NEAR(s.linf, 1.0, 1e-3);
}

TEST(Pack, SkylineRectanglesDoNotOverlapAndStayInTheStrip) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> side(1, 40);
  std::vector<PackRect> rects(300);
  for (PackRect& r : rects) r = {side(rng), side(rng)};
  const PackResult p = pack_rectangles(rects);
  std::vector<std::array<int, 4>> boxes;
  double area = 0;
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const int w = p.placements[i].rotated ? rects[i].height : rects[i].width;
    const int h = p.placements[i].rotated ? rects[i].width : rects[i].height;
    boxes.push_back({p.placements[i].x, p.placements[i].y, p.placements[i].x + w, p.placements[i].y + h});
    EXPECT_GE(p.placements[i].x, 0);
    EXPECT_GE(p.placements[i].y, 0);
    EXPECT_LE(p.placements[i].x + w, p.width);
    EXPECT_LE(p.placements[i].y + h, p.height);
    area += double(w) * h;
  }
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const auto& a = boxes[i];
      const auto& b = boxes[j];
      EXPECT_FALSE(a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]) << i << " " << j;
    }
  EXPECT_GT(area / (double(p.width) * p.height), 0.75);
}

TEST(Pack, MinimalBoxOfATurnedRectangle) {
  std::vector<Vec2d> points;
  const double angle = 0.6;
  for (const auto& c : {Vec2d(0, 0), Vec2d(3, 0), Vec2d(3, 1), Vec2d(0, 1), Vec2d(1.5, 0.5)})
    points.push_back(Eigen::Rotation2Dd(angle) * c);
  const double turn = minimal_box_angle(points);
  Vec2d lo = Vec2d::Constant(1e9), hi = -lo;
  for (const Vec2d& p : points) {
    const Vec2d q = Eigen::Rotation2Dd(turn) * p;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  EXPECT_NEAR((hi - lo).prod(), 3.0, 1e-9);
}

TEST(TexelRaster, SquareCoversEveryTexelOnceWithWeightsSummingToOne) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.uv_triangles = m.triangles;
  for (const int size : {1, 7, 64}) {
    std::vector<int> count(size * size, 0);
    for_each_texel(m, size, size, [&](const TexelHit& h) {
      ++count[h.row * size + h.x];
      EXPECT_NEAR(h.weight[0] + h.weight[1] + h.weight[2], 1.0f, 1e-6f);
      // The weights give back the texel centre.
      const Vec2f c = texel_centre_uv(h.x, h.row, size, size);
      Vec2f p = Vec2f::Zero();
      for (int k = 0; k < 3; ++k) p += h.weight[k] * m.uvs[m.uv_triangles[h.face][k]];
      EXPECT_NEAR((p - c).norm(), 0.0f, 1e-5f);
    });
    for (const int c : count) EXPECT_EQ(c, 1) << size;
  }
  // Mirrored: the same coverage.
  m.uvs = {{1, 0}, {0, 0}, {0, 1}, {1, 1}};
  int covered = 0;
  for_each_texel(m, 16, 16, [&](const TexelHit&) { ++covered; });
  EXPECT_EQ(covered, 256);
  EXPECT_THROW(for_each_texel(Mesh{}, 4, 4, [](const TexelHit&) {}), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::atlas
