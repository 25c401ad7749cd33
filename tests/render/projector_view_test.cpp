// The projector view against the ground truth: every pixel's ray through the hidden projector model
// (undistortion included) cast at the mesh, coloured by the hit's interpolated vertex colour.
#include <gtest/gtest.h>

#include <memory>

#include "core/errors.h"
#include "render/gl_renderer.h"
#include "render/headless_context.h"
#include "render/projector_view.h"
#include "spatial/surface_query.h"
#include "support/test_meshes.h"

namespace scanpaint::render {
namespace {

projector::ProjectorModel small_projector() {
  projector::ProjectorModel m;
  m.width = 480;
  m.height = 270;
  m.fx = 520;
  m.fy = 515;
  m.cx = 250.5;
  m.cy = 120.25;
  m.distortion = {-0.22, 0.06, 0.002, -0.0015, 0};
  // Looking at the tracker origin from 4.5 units away, turned about two axes.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY())).toRotationMatrix();
  m.projector_from_tracker = Eigen::Isometry3d::Identity();
  m.projector_from_tracker.linear() = R;
  m.projector_from_tracker.translation() = Eigen::Vector3d(0.1, -0.05, 4.5);
  return m;
}

TEST(ProjectorProjection, MapsPointsToThePinholesPixels) {
  const projector::ProjectorModel m = small_projector();
  const Eigen::Matrix4f clip_from_tracker = projector_projection(m.fx, m.fy, m.cx, m.cy, m.width, m.height, 1.0f, 10.0f) *
                                            projector_eye_from_tracker(m);
  projector::ProjectorModel pinhole = m;
  pinhole.distortion = {};
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(-0.8, 0.6, -0.3), Eigen::Vector3d(0, 0, 0)}) {
    const Eigen::Vector4f clip = clip_from_tracker * x.cast<float>().homogeneous();
    const Eigen::Vector2d ndc(clip.x() / clip.w(), clip.y() / clip.w());
    // Pixel centres: u + 0.5 of width from the left, v + 0.5 of height from the top.
    const Eigen::Vector2d pixel((ndc.x() + 1) / 2 * m.width - 0.5, (1 - ndc.y()) / 2 * m.height - 0.5);
    EXPECT_LT((pixel - *pinhole.project(x)).norm(), 1e-3) << x.transpose();
    EXPECT_GT(clip.z() / clip.w(), -1.0f);
    EXPECT_LT(clip.z() / clip.w(), 1.0f);
  }
}

enum class Seen { black, white, red };

//! Red where red clearly dominates (the patch, and its blends with white or black); else black or white by
//! brightness (the silhouette's greys).
Seen classify(const Rgba8& c) {
  if (c.r > c.g + 100) return Seen::red;
  return c.g < 128 ? Seen::black : Seen::white;
}

struct Truth {
  std::vector<Seen> pixels;
  Eigen::Vector2d red_centroid = Eigen::Vector2d::Zero();
  std::size_t red = 0;
};

//! Each pixel's ray through the model, cast at the mesh in tracker coordinates.
Truth ground_truth(const projector::ProjectorModel& model, const Mesh& tracker_mesh) {
  const spatial::SurfaceQuery query(tracker_mesh);
  Truth t;
  for (int v = 0; v < model.height; ++v) {
    for (int u = 0; u < model.width; ++u) {
      Seen seen = Seen::black;
      const auto ray = model.ray(Eigen::Vector2d(u, v));
      if (const auto hit = ray ? query.intersect(ray->origin.cast<float>(), ray->direction.cast<float>()) : std::nullopt) {
        const Triangle& tri = tracker_mesh.triangles[hit->face];
        const auto interpolate = [&](auto channel) {
          return (1 - hit->u - hit->v) * channel(tracker_mesh.colors[tri[0]]) + hit->u * channel(tracker_mesh.colors[tri[1]]) +
                 hit->v * channel(tracker_mesh.colors[tri[2]]);
        };
        const float r = interpolate([](const Rgba8& c) { return float(c.r); });
        const float g = interpolate([](const Rgba8& c) { return float(c.g); });
        seen = r > g + 100 ? Seen::red : Seen::white;
      }
      if (seen == Seen::red) {
        t.red_centroid += Eigen::Vector2d(u, v);
        ++t.red;
      }
      t.pixels.push_back(seen);
    }
  }
  if (t.red) t.red_centroid /= static_cast<double>(t.red);
  return t;
}

class ProjectorViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      context_ = std::make_unique<HeadlessContext>();
    } catch (const std::exception& e) {
      GTEST_SKIP() << "no headless OpenGL context: " << e.what();
    }
    renderer_ = std::make_unique<GlRenderer>(GlRendererOptions{.offscreen = true});
  }
  std::unique_ptr<HeadlessContext> context_;
  std::unique_ptr<GlRenderer> renderer_;
};

TEST_F(ProjectorViewTest, MatchesTheGroundTruthProjectionPixelForPixel) {
  const projector::ProjectorModel model = small_projector();
  // A unit ball in the mesh's own units, twice the tracker's: mesh = 2 * tracker + (0.4, 0, 0).
  Similarity mesh_from_tracker;
  mesh_from_tracker.scale = 2.0;
  mesh_from_tracker.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  mesh_from_tracker.translation = Eigen::Vector3d(0.4, 0, 0);
  Mesh mesh = test::icosphere(4);
  for (Vec3f& p : mesh.positions) p = 2.0f * p + Vec3f(0.4f, 0, 0);
  mesh.colors.assign(mesh.vertex_count(), Rgba8{255, 255, 255, 255});
  // Paint a patch off the image's centre, where the distortion moves it by pixels.
  const auto ray = model.ray(Eigen::Vector2d(360, 70));
  ASSERT_TRUE(ray);
  Mesh tracker_mesh = mesh;
  const Similarity tracker_from_mesh = mesh_from_tracker.inverse();
  for (Vec3f& p : tracker_mesh.positions) p = tracker_from_mesh.apply(p.cast<double>()).cast<float>();
  const auto hit = spatial::SurfaceQuery(tracker_mesh).intersect(ray->origin.cast<float>(), ray->direction.cast<float>());
  ASSERT_TRUE(hit);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if ((tracker_mesh.positions[v] - hit->point).norm() < 0.3f) mesh.colors[v] = tracker_mesh.colors[v] = Rgba8{230, 20, 20, 255};
  }

  const ProjectorView view(model);
  EXPECT_GT(view.undistorted_width(), model.width);
  const RgbaImage image = view.render(*renderer_, mesh, mesh_from_tracker);
  ASSERT_EQ(image.width, model.width);
  ASSERT_EQ(image.height, model.height);
  const Truth truth = ground_truth(model, tracker_mesh);
  ASSERT_GT(truth.red, 300u);

  std::size_t agree = 0, red = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int v = 0; v < model.height; ++v) {
    for (int u = 0; u < model.width; ++u) {
      const Seen seen = classify(image.at(u, v));
      agree += seen == truth.pixels[static_cast<std::size_t>(v) * model.width + u];
      if (seen == Seen::red) {
        centroid += Eigen::Vector2d(u, v);
        ++red;
      }
    }
  }
  centroid /= static_cast<double>(std::max<std::size_t>(red, 1));
  const double agreement = double(agree) / truth.pixels.size();
  std::cout << "projector view: " << 100 * agreement << "% of pixels agree with the ground truth; patch centroid off by "
            << (centroid - truth.red_centroid).norm() << " px, " << red << " red pixels (truth " << truth.red << ")\n";
  EXPECT_GT(agreement, 0.99);
  EXPECT_LT((centroid - truth.red_centroid).norm(), 0.5);
  EXPECT_NEAR(double(red), double(truth.red), 0.05 * truth.red);

  // The distortion matters here: without it the patch would land more than twice the tolerance away.
  projector::ProjectorModel pinhole = model;
  pinhole.distortion = {};
  EXPECT_GT((ground_truth(pinhole, tracker_mesh).red_centroid - truth.red_centroid).norm(), 1.0);
}

TEST(ProjectorView, RefusesBadSizesAndImages) {
  projector::ProjectorModel m = small_projector();
  m.width = 0;
  EXPECT_THROW(ProjectorView{m}, InvalidInput);
  const ProjectorView view(small_projector());
  EXPECT_THROW(view.distort(RgbaImage(10, 10)), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::render
