#include "paint/solid_texture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "core/errors.h"
#include "paint/canvas.h"
#include "paint_fixtures.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using test::kWhite;

constexpr Rgba8 kInk{20, 40, 200, 255};
constexpr Rgba8 kGold{230, 180, 30, 255};

SolidTexture checker(float scale, Vec3f offset = Vec3f::Zero()) {
  SolidTextureOptions o;
  o.scale = scale;
  o.offset = offset;
  o.colors = {kInk, kGold};
  return SolidTexture(o);
}

Vec3f random_point(std::mt19937& rng, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  return {u(rng), u(rng), u(rng)};
}

TEST(SolidTexture, CheckerboardAtKnownPositions) {
  const SolidTexture t = checker(1.0f);
  EXPECT_EQ(t.color_at(0, {0.5f, 0.5f, 0.5f}), kInk);    // cell (0, 0, 0): even
  EXPECT_EQ(t.color_at(0, {1.5f, 0.5f, 0.5f}), kGold);   // (1, 0, 0)
  EXPECT_EQ(t.color_at(0, {1.5f, 1.5f, 0.5f}), kInk);    // (1, 1, 0)
  EXPECT_EQ(t.color_at(0, {1.5f, 1.5f, 1.5f}), kGold);   // (1, 1, 1)
  EXPECT_EQ(t.color_at(0, {-0.5f, 0.5f, 0.5f}), kGold);  // (-1, 0, 0)
  EXPECT_EQ(t.color_at(0, {-0.5f, -0.5f, 0.5f}), kInk);  // (-1, -1, 0)
  EXPECT_EQ(t.value_at({2.25f, 0.25f, 0.25f}), 0.0f);
  EXPECT_EQ(t.value_at({3.25f, 0.25f, 0.25f}), 1.0f);
}

TEST(SolidTexture, CheckerboardMatchesTheClosedForm) {
  const float scale = 0.37f;
  const Vec3f offset(0.11f, -0.29f, 0.73f);
  const SolidTexture t = checker(scale, offset);
  std::mt19937 rng(5);
  int tested = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3f p = random_point(rng, 4.0f);
    long parity = 0;
    bool near_face = false;
    for (int k = 0; k < 3; ++k) {
      const double q = (static_cast<double>(p[k]) - offset[k]) / scale;
      const double f = q - std::floor(q);
      near_face = near_face || f < 1e-3 || f > 1 - 1e-3;  // float rounding may pick either side there
      parity += static_cast<long>(std::floor(q));
    }
    if (near_face) continue;
    ++tested;
    ASSERT_EQ(t.color_at(static_cast<std::uint32_t>(i), p), (parity & 1) ? kGold : kInk) << p.transpose();
  }
  EXPECT_GT(tested, 4900);
}

TEST(SolidTexture, OffsetMovesThePatternAndTheVertexIndexIsIgnored) {
  const Vec3f offset(0.25f, 1.625f, -0.375f);  // dyadic: p + offset - offset is exact
  for (const SolidPattern pattern :
       {SolidPattern::checker, SolidPattern::value_noise, SolidPattern::perlin, SolidPattern::marble}) {
    SolidTextureOptions o;
    o.pattern = pattern;
    o.scale = 0.5f;
    o.colors = {kInk, kGold};
    const SolidTexture plain(o);
    o.offset = offset;
    const SolidTexture moved(o);
    std::mt19937 rng(6);
    for (int i = 0; i < 500; ++i) {
      // Off the checker's cell faces (which sit on multiples of 0.5).
      const Vec3f p = (random_point(rng, 3.0f) * 8.0f).array().round() / 8.0f + 1.0f / 64.0f;
      ASSERT_EQ(moved.color_at(0, p + offset), plain.color_at(7, p)) << static_cast<int>(pattern);
      ASSERT_EQ(plain.color_at(0, p), plain.color_at(123456, p));
    }
  }
}

TEST(SolidTexture, ScaleIsTheFeatureSizeAndDetailLength) {
  SolidTextureOptions o;
  o.scale = 0.2f;
  for (const auto& [pattern, detail] : {std::pair{SolidPattern::checker, 0.2f},
                                        {SolidPattern::value_noise, 0.1f},
                                        {SolidPattern::perlin, 0.1f},
                                        {SolidPattern::marble, 0.05f}}) {
    o.pattern = pattern;
    EXPECT_FLOAT_EQ(SolidTexture(o).detail_length(), detail);
  }
  // Scaling positions and the scale together leaves the value alone.
  o.pattern = SolidPattern::perlin;
  const SolidTexture small(o);
  o.scale = 0.8f;
  const SolidTexture large(o);
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    const Vec3f p = (random_point(rng, 1.0f) * 16.0f).array().round() / 16.0f;
    ASSERT_NEAR(large.value_at(4.0f * p), small.value_at(p), 1e-5f);
  }
  EXPECT_EQ(SolidColor(kInk).detail_length(), 0.0f);
}

TEST(SolidTexture, RefusesUnusablePlacement) {
  SolidTextureOptions o;
  for (const float bad : {0.0f, -1.0f, std::nanf(""), INFINITY}) {
    o.scale = bad;
    EXPECT_THROW(SolidTexture{o}, InvalidInput) << bad;
  }
  o.scale = 1;
  o.offset = {0, NAN, 0};
  EXPECT_THROW(SolidTexture{o}, InvalidInput);
}

// The largest |f(q + d) - f(q)| / |d| over random short steps (many cross cell faces).
template <class F>
double steepest_step(F f, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, 1);
  double steepest = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3f q = random_point(rng, 20.0f);
    const Vec3f d = Vec3f(n(rng), n(rng), n(rng)).normalized() * 1e-3f;
    const Vec3f r = q + d;
    steepest = std::max(steepest, std::abs(static_cast<double>(f(r)) - f(q)) / (r - q).norm());
  }
  return steepest;
}

TEST(SolidTexture, ValueNoiseIsDeterministicBoundedAndContinuous) {
  std::mt19937 rng(8);
  double sum = 0;
  int differ = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3f q = random_point(rng, 50.0f);
    const float v = value_noise(q, 3);
    ASSERT_GE(v, 0.0f);
    ASSERT_LT(v, 1.0f);
    ASSERT_EQ(v, value_noise(q, 3));
    differ += v != value_noise(q, 4);
    sum += v;
    // Inside a cell the noise mixes the eight corner values (the noise at the integer corners).
    const Vec3f c = q.array().floor();
    float lo = 1, hi = 0;
    for (int k = 0; k < 8; ++k) {
      const float corner = value_noise(c + Vec3f(k & 1, (k >> 1) & 1, k >> 2), 3);
      lo = std::min(lo, corner);
      hi = std::max(hi, corner);
    }
    ASSERT_GE(v, lo - 1e-6f);
    ASSERT_LE(v, hi + 1e-6f);
  }
  EXPECT_GT(differ, 4900);             // the seed selects another noise
  EXPECT_NEAR(sum / 5000, 0.5, 0.03);  // lattice values uniform in [0, 1)
  // The quintic fade's slope is at most 15/8 per axis and corner values differ by less than 1.
  EXPECT_LE(steepest_step([](const Vec3f& q) { return value_noise(q, 3); }, 9), 1.875 * std::sqrt(3.0) + 0.01);
}

TEST(SolidTexture, GradientNoiseIsZeroOnTheLatticeBoundedAndContinuous) {
  std::mt19937 rng(10);
  for (int i = 0; i < 1000; ++i) {
    const Vec3f lattice = (random_point(rng, 100.0f)).array().round();
    ASSERT_EQ(gradient_noise(lattice, 1), 0.0f) << lattice.transpose();
  }
  float largest = 0;
  double sum = 0;
  int differ = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3f q = random_point(rng, 50.0f);
    const float n = gradient_noise(q, 1);
    ASSERT_LE(std::abs(n), 1.0f);
    ASSERT_EQ(n, gradient_noise(q, 1));
    differ += n != gradient_noise(q, 2);
    largest = std::max(largest, std::abs(n));
    sum += n;
  }
  EXPECT_GT(differ, 4900);
  EXPECT_GT(largest, 0.5f);  // not a flat field
  EXPECT_NEAR(sum / 5000, 0.0, 0.03);
  // Per axis: two faded weights of slope ≤ 15/8 times corner terms ≤ 2, plus gradient components ≤ 1.
  EXPECT_LE(steepest_step([](const Vec3f& q) { return gradient_noise(q, 1); }, 11), 8.5 * std::sqrt(3.0) + 0.01);
}

TEST(SolidTexture, MarbleHasBandsAndStaysInRange) {
  SolidTextureOptions o;
  o.pattern = SolidPattern::marble;
  o.scale = 1.0f;
  const SolidTexture t(o);
  float lo = 1, hi = 0;
  std::mt19937 rng(12);
  for (int i = 0; i < 5000; ++i) {
    const float v = t.value_at(random_point(rng, 10.0f));
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_LT(lo, 0.02f);
  EXPECT_GT(hi, 0.98f);
  // Mixed colours lie between the two.
  o.colors = {kInk, kGold};
  const SolidTexture coloured(o);
  for (int i = 0; i < 500; ++i) {
    const Rgba8 c = coloured.color_at(0, random_point(rng, 10.0f));
    ASSERT_GE(c.r, kInk.r);
    ASSERT_LE(c.r, kGold.r);
    ASSERT_LE(c.b, kInk.b);
    ASSERT_GE(c.b, kGold.b);
  }
  // Continuous: slope bounded by π/2 · (1 + Σ_o 2^o·slope(perlin) / 2^o) for three octaves.
  EXPECT_LE(steepest_step([&](const Vec3f& q) { return t.value_at(q); }, 13),
            0.5 * M_PI * (1 + 3 * 8.5 * std::sqrt(3.0)) + 0.01);
}

io::RgbaVolume two_by_two() {
  // Voxel (x, y, z) = (100x + 50, 100y + 50, 100z + 50, 255).
  io::RgbaVolume v;
  v.nx = v.ny = v.nz = 2;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x)
        v.voxels.push_back({static_cast<std::uint8_t>(100 * x + 50), static_cast<std::uint8_t>(100 * y + 50),
                            static_cast<std::uint8_t>(100 * z + 50), 255});
  return v;
}

TEST(VolumeTexture, TrilinearBetweenVoxelCentres) {
  VolumeTextureOptions o;
  o.offset = {1.0f, 2.0f, 3.0f};
  o.scale = 0.5f;
  const VolumeTexture t(std::make_shared<io::RgbaVolume>(two_by_two()), o);
  EXPECT_EQ(t.detail_length(), 0.5f);
  EXPECT_EQ(t.color_at(0, {1.0f, 2.0f, 3.0f}), (Rgba8{50, 50, 50, 255}));
  EXPECT_EQ(t.color_at(0, {1.5f, 2.0f, 3.5f}), (Rgba8{150, 50, 150, 255}));
  // Trilinear in each axis: the colour is 50 + 100 · (voxel coordinate) per channel, exactly.
  std::mt19937 rng(14);
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < 500; ++i) {
    const Vec3f f(u(rng), u(rng), u(rng));
    const Rgba8 c = t.color_at(0, o.offset + o.scale * f);
    ASSERT_NEAR(c.r, 50 + 100 * f.x(), 0.51);
    ASSERT_NEAR(c.g, 50 + 100 * f.y(), 0.51);
    ASSERT_NEAR(c.b, 50 + 100 * f.z(), 0.51);
    ASSERT_EQ(c.a, 255);
  }
}

TEST(VolumeTexture, ClampPaintsNothingOutsideAndTileRepeats) {
  VolumeTextureOptions o;
  o.scale = 1.0f;
  auto volume = std::make_shared<io::RgbaVolume>(two_by_two());
  const VolumeTexture clamped(volume, o);
  // The volume's box is [-0.5, 1.5]³: its outer half voxel shows the edge voxels.
  EXPECT_EQ(clamped.color_at(0, {-0.4f, 0.0f, 0.0f}), (Rgba8{50, 50, 50, 255}));
  EXPECT_EQ(clamped.color_at(0, {1.4f, 1.0f, 1.0f}), (Rgba8{150, 150, 150, 255}));
  EXPECT_EQ(clamped.color_at(0, {-0.6f, 0.0f, 0.0f}).a, 0);
  EXPECT_EQ(clamped.color_at(0, {0.0f, 1.6f, 0.0f}).a, 0);
  EXPECT_EQ(clamped.color_at(0, {0.0f, 0.0f, -7.0f}).a, 0);
  o.wrap = TextureWrap::tile;
  const VolumeTexture tiled(volume, o);
  std::mt19937 rng(15);
  for (int i = 0; i < 200; ++i) {
    const Vec3f p = (random_point(rng, 1.0f) * 8.0f).array().round() / 8.0f;
    const Vec3f shift = Vec3f(2.0f * static_cast<float>(i % 5 - 2), -4.0f, 6.0f);
    ASSERT_EQ(tiled.color_at(0, p + shift), tiled.color_at(0, p));
  }
  // Halfway across the seam between voxel 1 and voxel 0 of the next tile.
  EXPECT_EQ(tiled.color_at(0, {1.5f, 0.0f, 0.0f}), (Rgba8{100, 50, 50, 255}));
}

TEST(VolumeTexture, TransparentVoxelsDoNotDarkenTheirNeighbours) {
  io::RgbaVolume v;
  v.nx = 2;
  v.ny = v.nz = 1;
  v.voxels = {{255, 0, 0, 255}, {0, 0, 0, 0}};
  const VolumeTexture t(std::make_shared<io::RgbaVolume>(v), {});
  EXPECT_EQ(t.color_at(0, {0.5f, 0.0f, 0.0f}), (Rgba8{255, 0, 0, 128}));
  EXPECT_EQ(t.color_at(0, {1.0f, 0.0f, 0.0f}), (Rgba8{0, 0, 0, 0}));
  EXPECT_THROW(VolumeTexture(nullptr, {}), InvalidInput);
  v.voxels.pop_back();
  EXPECT_THROW(VolumeTexture(std::make_shared<io::RgbaVolume>(v), {}), InvalidInput);
}

// A grid in z = 0 and one sample of a sphere brush over it, pointing down.
struct PaintedGrid {
  Mesh mesh;
  Vec3f tip{1.5f, 1.5f, 0.2f};
  float radius = 0.9f;
};

Brush textured_brush(std::shared_ptr<const ColorSource> source, float radius) {
  Brush b;
  b.shape.radius = radius;
  b.source = std::move(source);
  return b;
}

Mesh painted_with(Mesh m, const Brush& brush, const Vec3f& tip) {
  compute_vertex_normals(m);
  m.colors.assign(m.vertex_count(), kWhite);
  Canvas canvas(m, brush);
  canvas.paint(BrushPose::pointing(tip, -Vec3f::UnitZ()));
  canvas.end_stroke();
  return m;
}

TEST(SolidTexture, CanvasPaintsTheTextureColoursInsideTheBrush) {
  PaintedGrid g;
  g.mesh = scanpaint::test::grid_plane(60, 60, 0.05f);
  SolidTextureOptions o;
  o.scale = 0.13f;
  o.offset = {0.01f, 0.02f, 0.0f};
  o.colors = {kInk, kGold};
  for (const SolidPattern pattern : {SolidPattern::checker, SolidPattern::marble}) {
    o.pattern = pattern;
    const auto texture = std::make_shared<SolidTexture>(o);
    const Mesh m = painted_with(g.mesh, textured_brush(texture, g.radius), g.tip);
    int inside = 0;
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
      const double d = (m.positions[v] - g.tip).cast<double>().norm();
      if (d < g.radius - 1e-4) {
        ++inside;
        ASSERT_EQ(m.colors[v], texture->color_at(0, m.positions[v])) << v;
      } else if (d > g.radius + 1e-4) {
        ASSERT_EQ(m.colors[v], kWhite) << v;
      }
    }
    EXPECT_GT(inside, 800);
  }
}

TEST(SolidTexture, PaintFollowsThePositionNotTheIndex) {
  const Mesh grid = scanpaint::test::grid_plane(40, 40, 0.075f);
  // The same surface with its vertices shuffled: vertex i of grid is vertex order[i] of shuffled.
  std::vector<std::uint32_t> order(grid.vertex_count());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(16));
  Mesh shuffled = grid;
  for (std::size_t i = 0; i < order.size(); ++i) shuffled.positions[order[i]] = grid.positions[i];
  for (Triangle& t : shuffled.triangles)
    for (std::uint32_t& v : t) v = order[v];
  SolidTextureOptions o;
  o.pattern = SolidPattern::checker;
  o.scale = 0.2f;
  o.colors = {kInk, kGold};
  const Brush brush = textured_brush(std::make_shared<SolidTexture>(o), 0.9f);
  const Mesh a = painted_with(grid, brush, {1.5f, 1.5f, 0.2f});
  const Mesh b = painted_with(shuffled, brush, {1.5f, 1.5f, 0.2f});
  int textured = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    ASSERT_EQ(b.colors[order[i]], a.colors[i]) << i;
    textured += a.colors[i] == kGold;
  }
  EXPECT_GT(textured, 100);
}

}  // namespace
}  // namespace scanpaint::paint
