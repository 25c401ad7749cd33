// The projector's image drawn on the GPU (undistorted render + distortion pass in the fragment shader)
// against the CPU projector view (ProjectorView::render: the same undistorted render through GlRenderer, then
// the remap table in double) and against the ground truth: every pixel's ray through the model cast at the
// mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "core/errors.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/projector_renderer.h"
#include "render/projector_view.h"
#include "spatial/surface_query.h"
#include "support/test_meshes.h"

namespace scanpaint::render {
namespace {

// Distinct names from projector_view_test.cpp's: the runner's files share unity translation units.
projector::ProjectorModel gpu_test_projector() {
  projector::ProjectorModel m;
  m.width = 480;
  m.height = 270;
  m.fx = 520;
  m.fy = 515;
  m.cx = 250.5;
  m.cy = 120.25;
  m.distortion = {-0.22, 0.06, 0.002, -0.0015, 0.01};
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY())).toRotationMatrix();
  m.projector_from_tracker = Eigen::Isometry3d::Identity();
  m.projector_from_tracker.linear() = R;
  m.projector_from_tracker.translation() = Eigen::Vector3d(0.1, -0.05, 4.5);
  return m;
}

Similarity gpu_test_registration() {
  Similarity s;
  s.scale = 2.0;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  s.translation = Eigen::Vector3d(0.4, 0, 0);
  return s;
}

//! A ball (radius 2 in mesh units, 1 in tracker units) with smoothly varying colours and a red patch where
//! pixel (360, 70)'s ray meets it, off the image centre where the lens moves it by pixels.
Mesh gpu_test_ball(const projector::ProjectorModel& model, const Similarity& mesh_from_tracker) {
  Mesh mesh = test::icosphere(4);
  for (Vec3f& p : mesh.positions) p = 2.0f * p + Vec3f(0.4f, 0, 0);
  mesh.colors.resize(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3f n = (mesh.positions[v] - Vec3f(0.4f, 0, 0)) / 2.0f;
    // Green and blue stay above 110, so that no part of the ball passes for the red patch.
    mesh.colors[v] = Rgba8{static_cast<std::uint8_t>(140 + 100 * n.x()), static_cast<std::uint8_t>(170 + 60 * n.y()),
                           static_cast<std::uint8_t>(170 + 60 * n.z()), 255};
  }
  const auto ray = model.ray(Eigen::Vector2d(360, 70));
  const Similarity tracker_from_mesh = mesh_from_tracker.inverse();
  Mesh tracker_mesh = mesh;
  for (Vec3f& p : tracker_mesh.positions) p = tracker_from_mesh.apply(p.cast<double>()).cast<float>();
  const auto hit = spatial::SurfaceQuery(tracker_mesh).intersect(ray->origin.cast<float>(), ray->direction.cast<float>());
  if (!hit) throw InvalidInput("test scene: the patch ray misses the ball");
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if ((tracker_mesh.positions[v] - hit->point).norm() < 0.3f) mesh.colors[v] = Rgba8{230, 20, 20, 255};
  return mesh;
}

int channel_difference(const Rgba8& a, const Rgba8& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

class GlProjectorRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      context_ = std::make_unique<HeadlessContext>();
    } catch (const std::exception& e) {
      GTEST_SKIP() << "no headless OpenGL context: " << e.what();
    }
  }
  std::unique_ptr<HeadlessContext> context_;
};

TEST_F(GlProjectorRendererTest, MatchesTheCpuProjectorViewPixelForPixel) {
  const projector::ProjectorModel model = gpu_test_projector();
  const Similarity registration = gpu_test_registration();
  const Mesh mesh = gpu_test_ball(model, registration);

  GlRenderer cpu_renderer(GlRendererOptions{.offscreen = true, .lazy_redraw = false});
  const ProjectorView view(model);
  const RgbaImage cpu = view.render(cpu_renderer, mesh, registration);
  const RgbaImage cpu_undistorted = cpu_renderer.read_pixels();

  GlProjectorRenderer gpu(model);
  ASSERT_EQ(gpu.view().undistorted_width(), view.undistorted_width());
  gpu.upload_mesh(mesh);
  gpu.draw_object(registration);
  const RgbaImage image = gpu.read_pixels();
  const RgbaImage undistorted = gpu.read_undistorted();
  ASSERT_EQ(image.width, model.width);
  ASSERT_EQ(image.height, model.height);
  ASSERT_EQ(undistorted.width, cpu_undistorted.width);
  ASSERT_EQ(undistorted.height, cpu_undistorted.height);

  // The undistorted renders: the same triangles through the same matrices, unlit.
  std::size_t undistorted_differ = 0;
  for (std::size_t i = 0; i < undistorted.pixels.size(); ++i)
    undistorted_differ += channel_difference(undistorted.pixels[i], cpu_undistorted.pixels[i]) > 1;
  EXPECT_LE(undistorted_differ, undistorted.pixels.size() / 2000) << "undistorted pixels that differ";

  // The distorted images: float Newton in the shader against the double table on the CPU.
  std::size_t close = 0, lit = 0;
  int worst = 0;
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const int d = channel_difference(image.pixels[i], cpu.pixels[i]);
    worst = std::max(worst, d);
    close += d <= 2;
    lit += cpu.pixels[i].r + cpu.pixels[i].g + cpu.pixels[i].b > 0;
  }
  std::cout << "GPU projector image against the CPU one: " << 100.0 * close / image.pixels.size()
            << "% of pixels within 2 levels, worst " << worst << " levels; " << lit << " lit pixels; undistorted renders differ in "
            << undistorted_differ << " pixels\n";
  ASSERT_GT(lit, image.pixels.size() / 10);
  EXPECT_GE(double(close), 0.999 * image.pixels.size());
  EXPECT_LE(worst, 40);
}

enum class GpuSeen { black, other, red };

GpuSeen gpu_classify(const Rgba8& c) {
  if (c.r > 180 && c.g < 90 && c.b < 90) return GpuSeen::red;
  return c.r + c.g + c.b < 60 ? GpuSeen::black : GpuSeen::other;
}

TEST_F(GlProjectorRendererTest, MatchesTheGroundTruthProjectionThroughTheModel) {
  const projector::ProjectorModel model = gpu_test_projector();
  const Similarity registration = gpu_test_registration();
  const Mesh mesh = gpu_test_ball(model, registration);
  GlProjectorRenderer gpu(model);
  gpu.upload_mesh(mesh);
  gpu.draw_object(registration);
  const RgbaImage image = gpu.read_pixels();

  Mesh tracker_mesh = mesh;
  const Similarity tracker_from_mesh = registration.inverse();
  for (Vec3f& p : tracker_mesh.positions) p = tracker_from_mesh.apply(p.cast<double>()).cast<float>();
  const spatial::SurfaceQuery query(tracker_mesh);
  std::size_t agree = 0, truth_red = 0, seen_red = 0;
  Eigen::Vector2d truth_centroid = Eigen::Vector2d::Zero(), seen_centroid = Eigen::Vector2d::Zero();
  for (int v = 0; v < model.height; ++v) {
    for (int u = 0; u < model.width; ++u) {
      GpuSeen truth = GpuSeen::black;
      const auto ray = model.ray(Eigen::Vector2d(u, v));
      if (const auto hit = ray ? query.intersect(ray->origin.cast<float>(), ray->direction.cast<float>()) : std::nullopt) {
        // The hit's colour, interpolated as Gouraud shading does, named by the same classifier.
        const Triangle& t = tracker_mesh.triangles[hit->face];
        const float w[3] = {1 - hit->u - hit->v, hit->u, hit->v};
        float c[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) {
          const Rgba8& vc = tracker_mesh.colors[t[k]];
          c[0] += w[k] * vc.r;
          c[1] += w[k] * vc.g;
          c[2] += w[k] * vc.b;
        }
        const GpuSeen named = gpu_classify(Rgba8{static_cast<std::uint8_t>(std::lround(c[0])),
                                                 static_cast<std::uint8_t>(std::lround(c[1])),
                                                 static_cast<std::uint8_t>(std::lround(c[2])), 255});
        truth = named == GpuSeen::red ? GpuSeen::red : GpuSeen::other;
      }
      const GpuSeen seen = gpu_classify(image.at(u, v));
      // Pixels the classifier cannot name (blends at the patch's edge) count as agreeing with neither.
      agree += seen == truth;
      if (truth == GpuSeen::red) {
        truth_centroid += Eigen::Vector2d(u, v);
        ++truth_red;
      }
      if (seen == GpuSeen::red) {
        seen_centroid += Eigen::Vector2d(u, v);
        ++seen_red;
      }
    }
  }
  ASSERT_GT(truth_red, 300u);
  ASSERT_GT(seen_red, 0u);
  truth_centroid /= double(truth_red);
  seen_centroid /= double(seen_red);
  const double agreement = double(agree) / image.pixels.size();
  std::cout << "GPU projector image: " << 100 * agreement << "% of pixels agree with the ray-cast truth; patch centroid off by "
            << (seen_centroid - truth_centroid).norm() << " px (" << seen_red << " red pixels, truth " << truth_red << ")\n";
  EXPECT_GT(agreement, 0.98);
  EXPECT_LT((seen_centroid - truth_centroid).norm(), 0.5);
  EXPECT_NEAR(double(seen_red), double(truth_red), 0.08 * truth_red);
}

TEST_F(GlProjectorRendererTest, WithoutDistortionTheImageIsTheUndistortedRendersInnerPart) {
  projector::ProjectorModel model = gpu_test_projector();
  model.distortion = {};
  const Similarity registration = gpu_test_registration();
  GlProjectorRenderer gpu(model);
  gpu.upload_mesh(gpu_test_ball(model, registration));
  gpu.draw_object(registration);
  const RgbaImage image = gpu.read_pixels(), undistorted = gpu.read_undistorted();
  // The margin is the bilinear neighbours' pixel on each side.
  const int margin_x = (undistorted.width - image.width) / 2, margin_y = (undistorted.height - image.height) / 2;
  ASSERT_EQ(margin_x, 1);
  ASSERT_EQ(margin_y, 1);
  std::size_t differ = 0;
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) differ += channel_difference(image.at(u, v), undistorted.at(u + 1, v + 1)) > 1;
  EXPECT_EQ(differ, 0u);
}

TEST_F(GlProjectorRendererTest, FollowsPaintSentAsRangesAndRefusesBadFrames) {
  const projector::ProjectorModel model = gpu_test_projector();
  const Similarity registration = gpu_test_registration();
  Mesh mesh = gpu_test_ball(model, registration);
  GlProjectorRenderer gpu(model);
  gpu.upload_mesh(mesh);
  // Every vertex blue, sent as one range: the image has no red left.
  for (Rgba8& c : mesh.colors) c = Rgba8{10, 20, 240, 255};
  const VertexRange all{0, static_cast<std::uint32_t>(mesh.vertex_count())};
  gpu.upload_ranges(mesh, std::span<const VertexRange>(&all, 1), attribute::kColors);
  gpu.draw_object(registration);
  const RgbaImage image = gpu.read_pixels();
  std::size_t red = 0, blue = 0;
  for (const Rgba8& c : image.pixels) {
    red += gpu_classify(c) == GpuSeen::red;
    blue += c.b > 200 && c.r < 40;
  }
  EXPECT_EQ(red, 0u);
  EXPECT_GT(blue, image.pixels.size() / 10);
  EXPECT_EQ(gpu.counters().frames, 1u);

  FrameDesc wrong = gpu.frame_for(registration);
  wrong.width = model.width;
  EXPECT_THROW(gpu.draw(wrong, {}), InvalidInput);
  const VertexRange beyond{0, static_cast<std::uint32_t>(mesh.vertex_count() + 1)};
  EXPECT_THROW(gpu.upload_ranges(mesh, std::span<const VertexRange>(&beyond, 1), attribute::kColors), InvalidInput);
  projector::ProjectorModel empty = model;
  empty.width = 0;
  EXPECT_THROW(GlProjectorRenderer{empty}, InvalidInput);
}

}  // namespace
}  // namespace scanpaint::render
