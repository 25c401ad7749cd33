// The painter with a sensor fixed to the object (station 2): tracker painting and registration samples go
// through the live path's object reference, the wizard anchors it as collection starts, and a missing
// reference pauses painting with one warning.
#include <gtest/gtest.h>

#include <tuple>

#include "app/painter.h"
#include "paint/live_session.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

constexpr Rgba8 kObjectRefRed{255, 0, 0, 255};

// A painter on the unit icosphere with a red ball brush of radius 0.15, registered with the session's
// placement, painting from the tracker (stations 1 and, when `reference`, 2).
class PainterObjectReference : public ::testing::Test {
 protected:
  std::unique_ptr<Painter> make_painter(bool reference, bool registered = true) {
    auto p = std::make_unique<Painter>(renderer_);
    p->document().session_options.journal.sync = false;
    EXPECT_TRUE(p->document().set_mesh(test::icosphere(4), dir_ / ("sphere" + std::to_string(++painters_) + ".ply")));
    paint::Brush brush = p->brushes().brush();
    brush.shape.kind = paint::BrushShapeKind::sphere;
    brush.shape.radius = 0.15f;
    brush.source = std::make_shared<paint::SolidColor>(kObjectRefRed);
    EXPECT_TRUE(p->brushes().set_brush(brush));
    if (reference) {
      EXPECT_TRUE(p->stylus().set_tracker_stations(1, 2));
    }
    if (registered) {
      EXPECT_TRUE(p->document().set_registration(paint::live_test::mesh_from_tracker()));
    }
    return p;
  }

  static std::size_t red_count(const Painter& p) {
    std::size_t n = 0;
    for (const Rgba8& c : p.document().mesh().colors) n += c == kObjectRefRed;
    return n;
  }

  static std::size_t count_containing(const Painter& p, MessageLevel level, const std::string& text) {
    std::size_t n = 0;
    for (const Message& m : p.messages().messages()) n += m.level == level && m.text.find(text) != std::string::npos;
    return n;
  }

  test::TempDir dir_;
  render::NullRenderer renderer_;
  int painters_ = 0;
};

TEST_F(PainterObjectReference, AMovingObjectPaintsWhatAStillOnePaints) {
  paint::live_test::SessionOptions moving;
  moving.object_moves = true;
  auto still = make_painter(true);
  still->stylus().tracker_samples(paint::live_test::session({}));
  auto moved = make_painter(true);
  moved->stylus().tracker_samples(paint::live_test::session(moving));
  EXPECT_GT(red_count(*still), 100u);
  EXPECT_EQ(moved->document().mesh().colors, still->document().mesh().colors);
  // Without the reference station the painter takes the stylus as reported: the moving object's paint lands
  // elsewhere, and the still session paints as before.
  auto raw = make_painter(false);
  raw->stylus().tracker_samples(paint::live_test::session(moving));
  EXPECT_NE(raw->document().mesh().colors, still->document().mesh().colors);
  paint::live_test::SessionOptions bare;
  bare.with_reference = false;
  auto plain = make_painter(false);
  plain->stylus().tracker_samples(paint::live_test::session(bare));
  EXPECT_EQ(plain->document().mesh().colors, still->document().mesh().colors);
}

TEST_F(PainterObjectReference, AMissingReferencePausesWithOneWarningAndResumes) {
  auto p = make_painter(true);
  paint::live_test::SessionOptions none;
  none.with_reference = false;
  p->stylus().tracker_samples(paint::live_test::session(none));
  EXPECT_EQ(red_count(*p), 0u);
  EXPECT_FALSE(p->stylus().stylus_pose());  // not drawn in a frame that may be wrong
  EXPECT_EQ(count_containing(*p, MessageLevel::warning, "painting paused"), 1u);
  EXPECT_EQ(count_containing(*p, MessageLevel::warning, "station 2"), 1u);
  EXPECT_TRUE(p->stylus().live_path().paused());
  p->stylus().tracker_samples(paint::live_test::session({}));
  EXPECT_FALSE(p->stylus().live_path().paused());
  EXPECT_EQ(count_containing(*p, MessageLevel::info, "painting resumed"), 1u);
  EXPECT_GT(red_count(*p), 100u);
}

TEST_F(PainterObjectReference, TheWizardAnchorsTheReferenceAsCollectionStarts) {
  auto p = make_painter(true, false);
  RegistrationWizard& wizard = *p->document().wizard();
  ASSERT_EQ(wizard.step(), WizardStep::collect);
  const tracking::RigidPose sensor0 = paint::live_test::sensor_at_rest();
  const auto reference = [&](double t) {
    const tracking::RigidPose pose = paint::live_test::object_motion(t) * sensor0;
    tracking::PoseSample s;
    s.t_s = t;
    s.station = 2;
    s.position = pose.position;
    s.orientation = pose.orientation;
    return s;
  };
  const auto stylus = [](double t, const Eigen::Vector3d& position) {
    tracking::PoseSample s;
    s.t_s = t;
    s.position = position;
    s.pressed = true;
    return s;
  };
  // The reference's first sample comes with the object at one place; it is moved before collection starts.
  const Eigen::Vector3d first(0.2, 0.1, -0.3), second(-0.4, 0.5, 0.25);
  std::vector<tracking::PoseSample> samples{reference(0.0), reference(1.0), stylus(1.0, first)};
  // Then moved again while collecting: the second point, touched on the object, moves with it.
  const tracking::RigidPose since_start = paint::live_test::object_motion(2.0) * paint::live_test::object_motion(1.0).inverse();
  samples.push_back(reference(2.0));
  samples.push_back(stylus(2.0, since_start.apply(second)));
  p->stylus().tracker_samples(samples);
  ASSERT_EQ(wizard.samples().size(), 2u);
  // In the tracker frame as the object stood when collection started.
  EXPECT_LT((wizard.samples()[0] - first).norm(), 1e-9);
  EXPECT_LT((wizard.samples()[1] - second).norm(), 1e-9);
}

TEST_F(PainterObjectReference, StationsAreChecked) {
  auto p = make_painter(false);
  EXPECT_FALSE(p->stylus().set_tracker_stations(1, 1));
  ASSERT_TRUE(p->messages().last_error());
  EXPECT_NE(p->messages().last_error()->text.find("station"), std::string::npos);
  EXPECT_FALSE(p->stylus().live_path().has_reference());  // unchanged
  EXPECT_FALSE(p->stylus().set_tracker_stations(0, std::nullopt));
  EXPECT_TRUE(p->stylus().set_tracker_stations(3, 1));
  EXPECT_EQ(p->stylus().live_path().config().stylus_station, 3);
  // A station the project cannot keep is refused, the previous choice left in place.
  EXPECT_FALSE(p->stylus().set_tracker_stations(3, 65));
  EXPECT_EQ(p->stylus().live_path().config().reference_station, std::optional<int>(1));
}

// The project keeps the stations: saved, reopened, and also replayed from the journal after a crash.
TEST_F(PainterObjectReference, TheProjectKeepsTheStations) {
  std::filesystem::path saved, crashed;
  {
    auto p = make_painter(false);
    ASSERT_TRUE(p->stylus().set_tracker_stations(2, 4));
    ASSERT_TRUE(p->document().save());
    saved = p->document().path();
  }
  {
    auto p = make_painter(false);
    ASSERT_TRUE(p->stylus().set_tracker_stations(3, 1));
    crashed = p->document().path();
  }  // gone without saving: the journal holds the choice
  for (const auto& [path, stylus, reference] : {std::tuple{saved, 2, 4}, std::tuple{crashed, 3, 1}}) {
    SCOPED_TRACE(path.string());
    Painter q(renderer_);
    q.document().session_options.journal.sync = false;
    ASSERT_TRUE(q.document().open(path));
    EXPECT_EQ(q.document().recovery_offer().has_value(), path == crashed);
    if (q.document().recovery_offer()) {
      ASSERT_TRUE(q.document().recover(session::Recovery::replay));
    }
    EXPECT_EQ(q.stylus().live_path().config().stylus_station, stylus);
    EXPECT_EQ(q.stylus().live_path().config().reference_station, std::optional<int>(reference));
    ASSERT_NE(q.document().project_tracker(), nullptr);
    EXPECT_EQ(q.document().project_tracker()->reference_station, std::optional<int>(reference));
  }
}

}  // namespace
}  // namespace scanpaint::app
