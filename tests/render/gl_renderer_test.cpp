// The OpenGL backend on a headless EGL context (Mesa llvmpipe), checked at known pixels.
#include "render/gl_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/errors.h"
#include "render/gl_error.h"
#include "render/headless_context.h"
#include "render/mesh_sync.h"
#include "render/snapshot.h"
#include "support/test_meshes.h"

namespace scanpaint::render {
namespace {

class GlRendererTest : public ::testing::Test {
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
  std::unique_ptr<HeadlessContext> context_;
  std::unique_ptr<GlRenderer> renderer_;
};

bool is_red(Rgba8 c) { return c.r > 120 && c.g < 40 && c.b < 40; }
bool is_grey(Rgba8 c) { return c.r > 60 && std::abs(c.r - c.g) < 6 && std::abs(c.r - c.b) < 6; }

// The sphere's +x half painted red, seen from +z: red on the right of the image, white on the left.
TEST_F(GlRendererTest, RedHalfOfSphereAppearsWhereExpected) {
  Mesh mesh = test::icosphere(4);
  compute_vertex_normals(mesh);
  mesh.ensure_colors();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if (mesh.positions[v].x() > 0) mesh.colors[v] = {255, 0, 0, 255};
  SnapshotOptions options;
  options.width = 200;
  options.height = 160;
  options.elevation_deg = 0;
  options.background = {0, 0, 64, 255};
  const RgbaImage image = render_snapshot(*renderer_, mesh, options);
  ASSERT_EQ(image.width, 200);
  ASSERT_EQ(image.height, 160);
  const OrbitCamera camera = camera_for(mesh, options);
  // Points on the visible hemisphere, projected with the camera's own math.
  for (const Vec3f& p : {Vec3f(0.5f, 0.2f, 0.84f), Vec3f(0.7f, -0.3f, 0.64f)}) {
    const auto px = camera.project(p.normalized(), 200, 160);
    ASSERT_TRUE(px);
    const Rgba8 c = image.at(static_cast<int>(px->x()), static_cast<int>(px->y()));
    EXPECT_TRUE(is_red(c)) << int(c.r) << " " << int(c.g) << " " << int(c.b);
  }
  for (const Vec3f& p : {Vec3f(-0.5f, 0.2f, 0.84f), Vec3f(-0.7f, -0.3f, 0.64f)}) {
    const auto px = camera.project(p.normalized(), 200, 160);
    ASSERT_TRUE(px);
    const Rgba8 c = image.at(static_cast<int>(px->x()), static_cast<int>(px->y()));
    EXPECT_TRUE(is_grey(c)) << int(c.r) << " " << int(c.g) << " " << int(c.b);
  }
  // Corners are background, exactly; and the row through the centre is red only right of the middle.
  for (const auto& [x, y] : {std::pair{0, 0}, {199, 0}, {0, 159}, {199, 159}})
    EXPECT_EQ(image.at(x, y), options.background);
  int red_left = 0, red_right = 0;
  for (int x = 0; x < 200; ++x)
    if (is_red(image.at(x, 80))) ++(x < 98 ? red_left : red_right);
  EXPECT_EQ(red_left, 0);
  EXPECT_GT(red_right, 25);
}

// A flat grid facing the eye: every vertex has n = (0, 0, 1), so the shading is the closed form of the
// vertex shader's Blinn-Phong with the fixed light direction.
TEST_F(GlRendererTest, BlinnPhongCoefficientsFollowTheMaterials) {
  Mesh mesh = test::grid_plane(8, 8, 0.25f, Vec3f(-1, -1, 0));
  compute_vertex_normals(mesh);
  mesh.colors.assign(mesh.vertex_count(), Rgba8{200, 100, 50, 255});
  SnapshotOptions options;
  options.width = 64;
  options.height = 64;
  options.elevation_deg = 0;
  const Vec3f light = Vec3f(0.3f, 0.45f, 1.0f).normalized();
  const float ambient = FrameDesc{}.ambient;
  const float diffuse = light.z();

  mesh.materials.assign(mesh.vertex_count(), Material{0, 32});
  RgbaImage image = render_snapshot(*renderer_, mesh, options);
  Rgba8 c = image.at(32, 32);
  EXPECT_NEAR(c.r, 200 * (ambient + (1 - ambient) * diffuse), 2.0);
  EXPECT_NEAR(c.g, 100 * (ambient + (1 - ambient) * diffuse), 2.0);
  EXPECT_NEAR(c.b, 50 * (ambient + (1 - ambient) * diffuse), 2.0);

  // Full specular strength with exponent 1 (shininess 0 is clamped to 1): + dot(n, h) at the centre, where
  // the direction to the eye is +z.
  const float n_dot_h = (light + Vec3f::UnitZ()).normalized().z();
  mesh.materials.assign(mesh.vertex_count(), Material{255, 0});
  image = render_snapshot(*renderer_, mesh, options);
  const Rgba8 shiny = image.at(32, 32);
  EXPECT_NEAR(shiny.g, std::min(255.0f, 100 * (ambient + (1 - ambient) * diffuse) + 255 * n_dot_h), 3.0);
  mesh.materials.assign(mesh.vertex_count(), Material{255, 1});
  EXPECT_EQ(render_snapshot(*renderer_, mesh, options).at(32, 32), shiny);
  // A high exponent narrows the highlight: at the centre dot(n, h) < 1 so the term shrinks.
  mesh.materials.assign(mesh.vertex_count(), Material{255, 200});
  const Rgba8 narrow = render_snapshot(*renderer_, mesh, options).at(32, 32);
  EXPECT_NEAR(narrow.g, 100 * (ambient + (1 - ambient) * diffuse) + 255 * std::pow(n_dot_h, 200.0f), 3.0);
}

TEST_F(GlRendererTest, PartialUploadChangesOnlyThoseVertices) {
  Mesh mesh = test::grid_plane(10, 10, 0.2f, Vec3f(-1, -1, 0));
  compute_vertex_normals(mesh);
  mesh.ensure_colors();
  SnapshotOptions options;
  options.width = 100;
  options.height = 100;
  options.elevation_deg = 0;
  MeshSync sync(0);
  const OrbitCamera camera = camera_for(mesh, options);
  FrameDesc frame = frame_for(camera, 100, 100);
  sync.flush(*renderer_, mesh);
  renderer_->draw(frame, {});
  const RgbaImage before = renderer_->read_pixels();

  // Paint the vertices of the grid's upper-right cell block (x, y > 0.5) red.
  std::vector<std::uint32_t> painted;
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
    if (mesh.positions[v].x() > 0.5f && mesh.positions[v].y() > 0.5f) {
      mesh.colors[v] = {255, 0, 0, 255};
      painted.push_back(v);
    }
  sync.mark_vertices(painted, attribute::kColors);
  const FrameUpload up = sync.flush(*renderer_, mesh);
  EXPECT_EQ(up.bytes, painted.size() * kColorBytes);
  renderer_->draw(frame, {});
  const RgbaImage after = renderer_->read_pixels();
  const auto inside = camera.project(Vec3f(0.8f, 0.8f, 0), 100, 100);
  const auto outside = camera.project(Vec3f(-0.5f, -0.5f, 0), 100, 100);
  ASSERT_TRUE(inside && outside);
  EXPECT_TRUE(is_red(after.at(static_cast<int>(inside->x()), static_cast<int>(inside->y()))));
  EXPECT_EQ(after.at(static_cast<int>(outside->x()), static_cast<int>(outside->y())),
            before.at(static_cast<int>(outside->x()), static_cast<int>(outside->y())));
  // Pixels left of x = 0.3 in mesh space are untouched.
  const auto edge = camera.project(Vec3f(0.3f, 0, 0), 100, 100);
  ASSERT_TRUE(edge);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < static_cast<int>(edge->x()); ++x) ASSERT_EQ(after.at(x, y), before.at(x, y)) << x << "," << y;
}

TEST_F(GlRendererTest, WireframeAndOverlayDrawLines) {
  Mesh mesh = test::grid_plane(4, 4, 0.5f, Vec3f(-1, -1, 0));
  compute_vertex_normals(mesh);
  SnapshotOptions options;
  options.width = 80;
  options.height = 80;
  options.elevation_deg = 0;
  const RgbaImage plain = render_snapshot(*renderer_, mesh, options);
  options.wireframe = true;
  const RgbaImage wired = render_snapshot(*renderer_, mesh, options);
  int dark = 0;
  for (std::size_t i = 0; i < wired.pixels.size(); ++i)
    if (wired.pixels[i].r < 40 && plain.pixels[i].r > 120) ++dark;
  EXPECT_GT(dark, 100) << "grid lines of the wireframe";

  Overlay overlay;
  overlay.lines.push_back({Vec3f(-0.9f, 0, 0.1f), {0, 255, 0, 255}});
  overlay.lines.push_back({Vec3f(0.9f, 0, 0.1f), {0, 255, 0, 255}});
  options.wireframe = false;
  const RgbaImage lined = render_snapshot(*renderer_, mesh, options, overlay);
  const OrbitCamera camera = camera_for(mesh, options);
  const auto mid = camera.project(Vec3f(0.3f, 0, 0.1f), 80, 80);
  ASSERT_TRUE(mid);
  bool found = false;
  for (int dy = -1; dy <= 1; ++dy) {
    const Rgba8 c = lined.at(static_cast<int>(mid->x()), static_cast<int>(mid->y()) + dy);
    found |= c.g > 200 && c.r < 60;
  }
  EXPECT_TRUE(found);
  EXPECT_GT(renderer_->counters().overlay_bytes, 0u);
}

TEST_F(GlRendererTest, ErrorsAreReported) {
  Mesh mesh = test::tetrahedron();
  const std::vector<VertexRange> ranges = {{0, 2}};
  EXPECT_THROW(renderer_->upload_ranges(mesh, ranges, attribute::kColors), InvalidInput);
  renderer_->upload_mesh(mesh);
  const std::vector<VertexRange> outside = {{2, 5}};
  EXPECT_THROW(renderer_->upload_ranges(mesh, outside, attribute::kColors), InvalidInput);
  FrameDesc frame;
  EXPECT_THROW(renderer_->draw(frame, {}), InvalidInput);
  Mesh broken = mesh;
  broken.triangles.push_back({0, 1, 99});
  EXPECT_THROW(renderer_->upload_mesh(broken), InvalidInput);
  EXPECT_NE(renderer_->description().find("OpenGL"), std::string::npos);
}

}  // namespace
}  // namespace scanpaint::render
