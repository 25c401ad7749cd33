// The painter's projector output on the null renderer: the object's placement through the registration and
// the object sensor (closed form), its prediction to the display time, and the projector's colours following
// the paint.
#include <gtest/gtest.h>

#include <chrono>

#include "app/painter.h"
#include "app/projector_output.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

Similarity projector_test_registration() {
  Similarity s;
  s.scale = 0.5;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.translation = Eigen::Vector3d(0.2, -0.4, 1.5);
  return s;
}

tracking::PoseSample reference_sample(double t_s, const tracking::RigidPose& pose,
                                      std::chrono::steady_clock::time_point received) {
  tracking::PoseSample s;
  s.t_s = t_s;
  s.station = 2;
  s.position = pose.position;
  s.orientation = pose.orientation;
  s.received = received;
  return s;
}

class ProjectorOutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    painter_ = std::make_unique<Painter>(renderer_);
    painter_->document().session_options.journal.sync = false;
    Mesh ball = test::icosphere(3);
    ball.colors.assign(ball.vertex_count(), Rgba8{120, 140, 160, 255});
    ASSERT_TRUE(painter_->document().set_mesh(std::move(ball), dir_ / "ball.ply"));
    output_ = std::make_unique<ProjectorOutput>(painter_->document(), painter_->stylus(), painter_->messages());
  }
  test::TempDir dir_;
  render::NullRenderer renderer_;
  std::unique_ptr<Painter> painter_;
  std::unique_ptr<ProjectorOutput> output_;
};

TEST_F(ProjectorOutputTest, PlacesTheObjectThroughTheRegistrationAndItsSensor) {
  const auto now = std::chrono::steady_clock::now();
  EXPECT_FALSE(output_->placement(now)) << "no registration yet";
  const Similarity registration = projector_test_registration();
  ASSERT_TRUE(painter_->document().set_registration(registration));
  // No object sensor: the registration itself.
  auto placed = output_->placement(now);
  ASSERT_TRUE(placed);
  EXPECT_LT((placed->mesh_from_tracker.matrix() - registration.matrix()).norm(), 1e-12);

  // With one: black until it reports; then a mesh point is where the sensor carried it since the anchor.
  ASSERT_TRUE(painter_->stylus().set_tracker_stations(1, 2));
  EXPECT_FALSE(output_->placement(now));
  output_->predict = false;
  const tracking::RigidPose anchor{Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()))};
  const tracking::RigidPose moved{Eigen::Vector3d(-2, 0.5, 4), Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(1, 1, 0).normalized()))};
  const tracking::PoseSample samples[] = {reference_sample(0.0, anchor, now), reference_sample(0.5, moved, now)};
  painter_->stylus().tracker_samples(samples);
  placed = output_->placement(now);
  ASSERT_TRUE(placed);
  const Similarity tracker_from_mesh_at_anchor = registration.inverse();
  for (const Vec3f& p : painter_->document().mesh().positions) {
    const Eigen::Vector3d m = p.cast<double>();
    // The point sat at tracker_from_mesh(m) when the anchor was taken and moved rigidly with the sensor.
    const Eigen::Vector3d now_in_tracker = moved.apply(anchor.inverse().apply(tracker_from_mesh_at_anchor.apply(m)));
    EXPECT_LT((placed->mesh_from_tracker.apply(now_in_tracker) - m).norm(), 1e-9);
  }
}

TEST_F(ProjectorOutputTest, PredictsTheSensorToTheDisplayTime) {
  ASSERT_TRUE(painter_->document().set_registration(projector_test_registration()));
  ASSERT_TRUE(painter_->stylus().set_tracker_stations(1, 2));
  // The object slides at 20 units/s along x and turns at 1 rad/s, sampled at 100 Hz.
  const auto start = std::chrono::steady_clock::now();
  const auto pose_at = [](double t) {
    return tracking::RigidPose{Eigen::Vector3d(20 * t, 1, 2), Eigen::Quaterniond(Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()))};
  };
  std::vector<tracking::PoseSample> samples;
  for (int i = 0; i <= 10; ++i) {
    const double t = 0.01 * i;
    samples.push_back(reference_sample(t, pose_at(t), start + std::chrono::milliseconds(10 * i)));
    painter_->stylus().tracker_samples(std::span<const tracking::PoseSample>(&samples.back(), 1));
    ASSERT_TRUE(output_->placement(samples.back().received));  // the predictor sees every sample
  }
  // Shown 30 ms after the newest sample arrived: predicted, the mesh lands where the object then is.
  const auto display = samples.back().received + std::chrono::milliseconds(30);
  const double t_display = 0.1 + 0.03;
  const auto predicted = output_->placement(display);
  ASSERT_TRUE(predicted);
  EXPECT_NEAR(predicted->horizon_ms, 30.0, 1e-6);
  output_->predict = false;
  const auto unpredicted = output_->placement(display);
  ASSERT_TRUE(unpredicted);
  EXPECT_EQ(unpredicted->horizon_ms, 0.0);
  const tracking::RigidPose anchor = pose_at(0);
  const Similarity tracker_from_mesh_at_anchor = projector_test_registration().inverse();
  double worst_predicted = 0, worst_unpredicted = 0;
  for (const Vec3f& p : painter_->document().mesh().positions) {
    const Eigen::Vector3d m = p.cast<double>();
    const Eigen::Vector3d truth = pose_at(t_display).apply(anchor.inverse().apply(tracker_from_mesh_at_anchor.apply(m)));
    worst_predicted = std::max(worst_predicted, (predicted->mesh_from_tracker.inverse().apply(m) - truth).norm());
    worst_unpredicted = std::max(worst_unpredicted, (unpredicted->mesh_from_tracker.inverse().apply(m) - truth).norm());
  }
  // Constant velocity and turn rate: the prediction is exact; without it the object lags 30 ms of motion.
  EXPECT_LT(worst_predicted, 1e-6);
  EXPECT_GT(worst_unpredicted, 0.5);
}

TEST_F(ProjectorOutputTest, TheProjectorsColoursFollowThePaint) {
  ASSERT_TRUE(output_->mesh());
  const std::size_t n = output_->mesh()->vertex_count();
  // Paint only (the default): nothing painted yet, all black.
  for (const Rgba8& c : output_->mesh()->colors) ASSERT_EQ(c, (Rgba8{0, 0, 0, 255}));
  EXPECT_TRUE(output_->flush(renderer_).full);
  paint::Brush brush = painter_->brushes().brush();
  brush.shape.kind = paint::BrushShapeKind::sphere;
  brush.shape.radius = 0.3f;
  brush.source = std::make_shared<paint::SolidColor>(Rgba8{250, 10, 10, 255});
  ASSERT_TRUE(painter_->brushes().set_brush(brush));
  paint::BrushPose pose;
  pose.tip = painter_->document().mesh().positions[0];
  ASSERT_TRUE(painter_->document().paint(pose));
  painter_->document().end_stroke();
  std::size_t red = 0, black = 0;
  const Mesh& painted = painter_->document().mesh();
  for (std::size_t v = 0; v < n; ++v) {
    const Rgba8 c = output_->mesh()->colors[v];
    if (painted.colors[v] == Rgba8{250, 10, 10, 255}) {
      EXPECT_EQ(c, (Rgba8{250, 10, 10, 255}));
      ++red;
    } else {
      EXPECT_EQ(c, (Rgba8{0, 0, 0, 255}));
      ++black;
    }
  }
  EXPECT_GT(red, 3u);
  EXPECT_GT(black, n / 2);
  // Only the painted vertices go to the GPU.
  const render::FrameUpload upload = output_->flush(renderer_);
  EXPECT_FALSE(upload.full);
  EXPECT_EQ(upload.vertices_touched, red);
  // The whole model, compensated: the unpainted surface is lit white, the paint divided by the own colour
  // (red wanted on a grey-blue surface: full red, no green or blue).
  output_->set_color_options({projector::ProjectorContent::whole_model, true});
  for (std::size_t v = 0; v < n; ++v) {
    const Rgba8 c = output_->mesh()->colors[v];
    if (painted.colors[v] == Rgba8{250, 10, 10, 255}) {
      EXPECT_EQ(c.r, 255);
      EXPECT_LT(c.g, 40);
    } else {
      EXPECT_EQ(c, (Rgba8{255, 255, 255, 255}));
    }
  }
  EXPECT_TRUE(output_->flush(renderer_).full);
}

}  // namespace
}  // namespace scanpaint::app
