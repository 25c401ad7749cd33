// The live path (paint/live_path.h): one pose to a brush pose, press and release into strokes, the object's
// reference sensor (a moving object paints what a still one does; a missing or stale reference pauses) and
// the prediction hook.

#include "paint/live_path.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "live_session.h"
#include "paint/canvas.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

constexpr double kLiveNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kLiveInf = std::numeric_limits<double>::infinity();

// Records what the live path asks of its sink.
struct LiveRecordingSink final : StrokeSink {
  std::vector<std::string> calls;
  std::vector<BrushPose> poses;
  bool accept = true;
  bool paint(const BrushPose& pose) override {
    calls.push_back("paint");
    poses.push_back(pose);
    return accept;
  }
  void end_stroke() override { calls.push_back("end"); }
};

tracking::PoseSample live_sample(double t, int station, bool pressed, Eigen::Vector3d position = Eigen::Vector3d(1, 2, 3)) {
  tracking::PoseSample s;
  s.t_s = t;
  s.station = station;
  s.pressed = pressed;
  s.position = position;
  return s;
}

// --- brush_pose: one pose ---

TEST(BrushPoseOfSample, MapsTipAndOrientationThroughTheRegistration) {
  const Similarity m = live_test::mesh_from_tracker();
  const Eigen::Vector3d tip(0.3, -0.2, 0.9);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 1, 1).normalized()));
  const auto pose = brush_pose(tip, q, m);
  ASSERT_TRUE(pose);
  // Independent: the matrix form of the similarity, and the stylus direction turned by its rotation.
  const Eigen::Vector4d tip_h = m.matrix() * Eigen::Vector4d(tip.x(), tip.y(), tip.z(), 1);
  EXPECT_LT((pose->tip.cast<double>() - tip_h.head<3>()).norm(), 1e-5);
  const Eigen::Vector3d direction = m.rotation.toRotationMatrix() * (q.toRotationMatrix() * Eigen::Vector3d::UnitX());
  EXPECT_LT((pose->direction().cast<double>() - direction).norm(), 1e-6);
}

TEST(BrushPoseOfSample, RejectsNonFinitePoses) {
  const Similarity m = live_test::mesh_from_tracker();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  EXPECT_FALSE(brush_pose(Eigen::Vector3d(kLiveNaN, 0, 0), id, m));
  EXPECT_FALSE(brush_pose(Eigen::Vector3d(0, kLiveInf, 0), id, m));
  EXPECT_FALSE(brush_pose(Eigen::Vector3d(0, 0, -kLiveInf), id, m));
  EXPECT_FALSE(brush_pose(Eigen::Vector3d::Zero(), Eigen::Quaterniond(kLiveNaN, 0, 0, 0), m));
  EXPECT_FALSE(brush_pose(Eigen::Vector3d::Zero(), Eigen::Quaterniond(1, kLiveInf, 0, 0), m));
  // Finite in double, not in the float the brush takes.
  EXPECT_FALSE(brush_pose(Eigen::Vector3d(1e300, 0, 0), id, m));
  // A registration that blows the tip up.
  Similarity huge = m;
  huge.scale = 1e300;
  EXPECT_FALSE(brush_pose(Eigen::Vector3d(1e10, 0, 0), id, huge));
  EXPECT_TRUE(brush_pose(Eigen::Vector3d(1, 2, 3), id, m));
}

// --- press and release ---

TEST(LivePathStrokes, APressOpensHeldSamplesPaintAReleaseCloses) {
  LivePath live;
  LiveRecordingSink sink;
  const Similarity m;
  live.feed(live_sample(0, 1, false), m, sink);
  EXPECT_TRUE(sink.calls.empty());  // released with no stroke: nothing to close (a mouse stroke goes on)
  const PaintStep first = live.feed(live_sample(1, 1, true), m, sink);
  EXPECT_TRUE(first.started_stroke);
  EXPECT_TRUE(first.painted);
  live.feed(live_sample(2, 1, true), m, sink);
  const PaintStep release = live.feed(live_sample(3, 1, false), m, sink);
  EXPECT_TRUE(release.ended_stroke);
  live.feed(live_sample(4, 1, false), m, sink);
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"end", "paint", "paint", "end"}));
  EXPECT_EQ(live.strokes(), 1u);
  EXPECT_FALSE(live.in_stroke());
}

TEST(LivePathStrokes, OtherStationsAreIgnored) {
  LiveConfig config;
  config.stylus_station = 3;
  LivePath live(config);
  LiveRecordingSink sink;
  EXPECT_EQ(live.feed(live_sample(0, 1, true), Similarity{}, sink).status, LiveStatus::other_station);
  EXPECT_EQ(live.feed(live_sample(0, 2, true), Similarity{}, sink).status, LiveStatus::other_station);
  EXPECT_TRUE(sink.calls.empty());
  EXPECT_EQ(live.feed(live_sample(0, 3, true), Similarity{}, sink).status, LiveStatus::stylus);
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"end", "paint"}));
}

TEST(LivePathStrokes, AFailedSampleMakesTheNextOneOpenANewStroke) {
  LivePath live;
  LiveRecordingSink sink;
  sink.accept = false;
  live.feed(live_sample(0, 1, true), Similarity{}, sink);
  EXPECT_FALSE(live.in_stroke());
  sink.accept = true;
  EXPECT_TRUE(live.feed(live_sample(1, 1, true), Similarity{}, sink).started_stroke);
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"end", "paint", "end", "paint"}));
  EXPECT_EQ(live.strokes(), 2u);
}

TEST(LivePathStrokes, AStrokeClosedElsewhereIsReopenedByTheNextHeldSample) {
  LivePath live;
  LiveRecordingSink sink;
  live.feed(live_sample(0, 1, true), Similarity{}, sink);
  live.stroke_closed();  // e.g. an undo in the middle of a stroke
  EXPECT_TRUE(live.feed(live_sample(1, 1, true), Similarity{}, sink).started_stroke);
  EXPECT_EQ(live.strokes(), 2u);
}

TEST(LivePathStrokes, NonFinitePosesAreDroppedButAReleaseStillCloses) {
  LivePath live;
  LiveRecordingSink sink;
  live.feed(live_sample(0, 1, true), Similarity{}, sink);
  for (const Eigen::Vector3d& bad : {Eigen::Vector3d(kLiveNaN, 0, 0), Eigen::Vector3d(0, kLiveInf, 0)}) {
    const PaintStep step = live.feed(live_sample(1, 1, true, bad), Similarity{}, sink);
    EXPECT_EQ(step.status, LiveStatus::not_finite);
    EXPECT_FALSE(step.painted);
    EXPECT_FALSE(step.pose);
    EXPECT_TRUE(live.in_stroke());  // the stroke goes on over a dropped sample
  }
  tracking::PoseSample bad_turn = live_sample(2, 1, true);
  bad_turn.orientation = Eigen::Quaterniond(kLiveNaN, kLiveNaN, 0, 0);
  EXPECT_EQ(live.feed(bad_turn, Similarity{}, sink).status, LiveStatus::not_finite);
  const PaintStep release = live.feed(live_sample(3, 1, false, Eigen::Vector3d(kLiveNaN, 0, 0)), Similarity{}, sink);
  EXPECT_TRUE(release.ended_stroke);
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"end", "paint", "end"}));
  for (const BrushPose& p : sink.poses) EXPECT_TRUE(p.tip.allFinite());
}

TEST(LivePathStrokes, RefusesUnusableStations) {
  const auto config = [](int stylus, std::optional<int> reference, double age = 0.1) {
    LiveConfig c;
    c.stylus_station = stylus;
    c.reference_station = reference;
    c.max_reference_age_s = age;
    return c;
  };
  EXPECT_THROW(LivePath(config(0, std::nullopt)), InvalidInput);
  EXPECT_THROW(LivePath(config(1, 1)), InvalidInput);
  EXPECT_THROW(LivePath(config(1, -2)), InvalidInput);
  EXPECT_THROW(LivePath(config(1, 2, 0.0)), InvalidInput);
  EXPECT_NO_THROW(LivePath(config(2, 1)));
}

// --- the prediction hook ---

struct LiveShiftPredictor final : PosePredictor {
  int resets = 0;
  tracking::PoseSample predict(const tracking::PoseSample& s) override {
    tracking::PoseSample out = s;
    out.position += Eigen::Vector3d(0, 0, 0.5);
    return out;
  }
  void reset() override { ++resets; }
};

TEST(LivePathPrediction, ThePredictorsPoseIsPaintedAndItIsResetOnAPause) {
  LiveConfig config;
  config.reference_station = 2;
  LivePath live(config);
  auto predictor = std::make_shared<LiveShiftPredictor>();
  live.set_predictor(predictor);
  LiveRecordingSink sink;
  live.feed(live_sample(0, 2, false, Eigen::Vector3d::Zero()), Similarity{}, sink);  // reference at the origin
  const PaintStep step = live.feed(live_sample(0, 1, true, Eigen::Vector3d(1, 2, 3)), Similarity{}, sink);
  ASSERT_TRUE(step.pose);
  EXPECT_EQ(step.pose->tip, Vec3f(1, 2, 3.5f));
  EXPECT_EQ(predictor->resets, 0);
  live.feed(live_sample(5, 1, true), Similarity{}, sink);  // the reference is 5 s old: a pause
  live.feed(live_sample(6, 1, true), Similarity{}, sink);
  EXPECT_EQ(predictor->resets, 1);  // once per pause
}

// --- the object's reference sensor ---

struct LivePainted {
  std::vector<Rgba8> colors;
  std::vector<PaintStep> steps;  // one per stylus sample
  std::size_t painted_samples = 0;
};

// Paints a session on the unit icosphere through a canvas (a red sphere of radius 0.15).
LivePainted live_paint_session(const std::vector<tracking::PoseSample>& samples, std::optional<int> reference_station,
                               double max_age_s = 0.1) {
  Mesh mesh = scanpaint::test::icosphere(4);
  Brush brush;
  brush.shape.radius = 0.15f;
  Canvas canvas(mesh, brush);
  LiveConfig config;
  config.reference_station = reference_station;
  config.max_reference_age_s = max_age_s;
  LivePath live(config);
  LivePainted out;
  CallbackSink sink(
      [&](const BrushPose& pose) {
        ++out.painted_samples;
        canvas.paint(pose);
      },
      [&] { canvas.end_stroke(); });
  for (const tracking::PoseSample& s : samples) {
    const PaintStep step = live.feed(s, live_test::mesh_from_tracker(), sink);
    if (s.station == 1) out.steps.push_back(step);
  }
  canvas.end_stroke();
  out.colors = mesh.colors;
  return out;
}

std::size_t live_count_painted(const std::vector<Rgba8>& colors) {
  std::size_t n = 0;
  for (const Rgba8& c : colors) n += c == Rgba8{255, 0, 0, 255};
  return n;
}

TEST(LivePathObjectReference, AMovingObjectPaintsBitForBitWhatAStillOnePaints) {
  live_test::SessionOptions still, moving;
  moving.object_moves = true;
  const LivePainted at_rest = live_paint_session(live_test::session(still), 2);
  const LivePainted moved = live_paint_session(live_test::session(moving), 2);
  ASSERT_GT(live_count_painted(at_rest.colors), 100u);  // both strokes painted (138 vertices)
  EXPECT_EQ(at_rest.painted_samples, 50u);
  EXPECT_EQ(moved.painted_samples, 50u);
  ASSERT_EQ(moved.colors.size(), at_rest.colors.size());
  std::size_t differ = 0;
  for (std::size_t v = 0; v < moved.colors.size(); ++v) differ += !(moved.colors[v] == at_rest.colors[v]);
  EXPECT_EQ(differ, 0u);
  // The brush poses agree to the rounding of the re-expression (not to the bit near zero, where a double's
  // 1e-16 is a float's many units): what is painted, a vertex in or out of the brush, does not move.
  ASSERT_EQ(moved.steps.size(), at_rest.steps.size());
  for (std::size_t i = 0; i < moved.steps.size(); ++i) {
    ASSERT_TRUE(moved.steps[i].pose && at_rest.steps[i].pose);
    EXPECT_LT((moved.steps[i].pose->tip - at_rest.steps[i].pose->tip).norm(), 1e-6f) << "sample " << i;
    EXPECT_LT((moved.steps[i].pose->orientation.coeffs() - at_rest.steps[i].pose->orientation.coeffs()).norm(), 1e-6f)
        << "sample " << i;
  }
  // The still session through the reference paints what the bare stylus does.
  live_test::SessionOptions bare;
  bare.with_reference = false;
  EXPECT_EQ(live_paint_session(live_test::session(bare), std::nullopt).colors, at_rest.colors);
}

TEST(LivePathObjectReference, WithoutTheReferenceAMovingObjectPaintsElsewhere) {
  // What the test above guards against: the same moving session taken as the tracker reports it.
  live_test::SessionOptions still, moving;
  moving.object_moves = true;
  const LivePainted at_rest = live_paint_session(live_test::session(still), 2);
  const LivePainted raw = live_paint_session(live_test::session(moving), std::nullopt);
  std::size_t differ = 0;
  for (std::size_t v = 0; v < raw.colors.size(); ++v) differ += !(raw.colors[v] == at_rest.colors[v]);
  EXPECT_GT(differ, 50u);
}

TEST(LivePathObjectReference, NoReferenceYetPausesAndSaysSo) {
  LiveConfig config;
  config.reference_station = 2;
  LivePath live(config);
  LiveRecordingSink sink;
  const PaintStep step = live.feed(live_sample(0, 1, true), Similarity{}, sink);
  EXPECT_EQ(step.status, LiveStatus::no_reference);
  EXPECT_FALSE(step.pose);
  EXPECT_TRUE(sink.calls.empty());
  EXPECT_TRUE(live.paused());
  EXPECT_NE(live.pause_message().find("station 2"), std::string::npos) << live.pause_message();
  EXPECT_NE(live.pause_message().find("no sample"), std::string::npos) << live.pause_message();
  EXPECT_FALSE(live.stylus(live_sample(0, 1, true)).sample);  // nothing for the registration either
  // The session painted with its reference missing from the start paints nothing at all.
  live_test::SessionOptions missing;
  missing.object_moves = true;
  missing.with_reference = false;
  const LivePainted painted = live_paint_session(live_test::session(missing), 2);
  EXPECT_EQ(painted.painted_samples, 0u);
  EXPECT_EQ(live_count_painted(painted.colors), 0u);
  for (const PaintStep& s : painted.steps) EXPECT_EQ(s.status, LiveStatus::no_reference);
}

TEST(LivePathObjectReference, AStaleReferencePausesAndPaintingResumesInTheRightFrame) {
  // The reference is silent for cycles [10, 25) (inside the first stroke). With 0.055 s allowed at 0.01 s a
  // cycle, stylus cycles 15..24 find it stale (0.06 s and more after cycle 9's) and are held back; cycle 25
  // has a fresh one again. The object rests while the last reference is young enough to be used (cycles
  // 10..14) and is moved on while it is stale: painting on from the old reference there would paint in a
  // wrong frame.
  constexpr int kGapFirst = 10, kGapEnd = 25, kFirstStale = 15;
  live_test::SessionOptions gap;
  gap.object_moves = true;
  gap.reference_gap = std::pair{kGapFirst, kGapEnd};
  gap.object_rests = std::pair{kGapFirst, kFirstStale};
  const LivePainted painted = live_paint_session(live_test::session(gap), 2, 0.055);
  ASSERT_EQ(painted.steps.size(), live_test::stylus_path().size());
  for (int k = 0; k < static_cast<int>(painted.steps.size()); ++k) {
    const PaintStep& s = painted.steps[static_cast<std::size_t>(k)];
    if (k >= kFirstStale && k < kGapEnd) {
      EXPECT_EQ(s.status, LiveStatus::reference_stale) << "cycle " << k;
      EXPECT_FALSE(s.painted) << "cycle " << k;
    } else {
      EXPECT_EQ(s.status, LiveStatus::stylus) << "cycle " << k;
    }
  }
  EXPECT_TRUE(painted.steps[kFirstStale].ended_stroke);  // the pause closed the stroke
  EXPECT_TRUE(painted.steps[kGapEnd].started_stroke);    // and the next held sample opened a new one
  // Truth: the still object, with the button lifted over the held-back cycles.
  std::vector<bool> pressed;
  for (const auto& p : live_test::stylus_path()) pressed.push_back(p.pressed);
  for (int k = kFirstStale; k < kGapEnd; ++k) pressed[static_cast<std::size_t>(k)] = false;
  const LivePainted truth = live_paint_session(live_test::session(live_test::SessionOptions{}, &pressed), 2, 0.055);
  EXPECT_EQ(painted.painted_samples, truth.painted_samples);
  EXPECT_EQ(painted.colors, truth.colors);
  // And the pause says so.
  LiveConfig config;
  config.reference_station = 2;
  LivePath live(config);
  LiveRecordingSink sink;
  live.feed(live_sample(0, 2, false), Similarity{}, sink);
  live.feed(live_sample(0.5, 1, true), Similarity{}, sink);
  EXPECT_EQ(live.pause_status(), LiveStatus::reference_stale);
  EXPECT_NE(live.pause_message().find("0.500 s before the stylus"), std::string::npos) << live.pause_message();
  EXPECT_EQ(live.paused_samples(), 1u);
  live.feed(live_sample(0.55, 2, false), Similarity{}, sink);
  live.feed(live_sample(0.56, 1, true), Similarity{}, sink);
  EXPECT_FALSE(live.paused());
  EXPECT_TRUE(live.pause_message().empty());
}

TEST(LivePathObjectReference, AReferenceDeviceErrorPauses) {
  LiveConfig config;
  config.reference_station = 2;
  LivePath live(config);
  LiveRecordingSink sink;
  tracking::PoseSample reference = live_sample(0, 2, false);
  reference.status = 'E';
  live.feed(reference, Similarity{}, sink);
  EXPECT_EQ(live.feed(live_sample(0, 1, true), Similarity{}, sink).status, LiveStatus::reference_error);
  EXPECT_TRUE(sink.calls.empty());
  EXPECT_NE(live.pause_message().find("device error"), std::string::npos);
}

TEST(LivePathObjectReference, AnchoringNowMakesTheCurrentObjectPoseTheFrame) {
  LiveConfig config;
  config.reference_station = 2;
  LivePath live(config);
  EXPECT_FALSE(live.anchor_to_current());  // no reference sample yet
  LiveRecordingSink sink;
  live.feed(live_sample(0, 2, false, Eigen::Vector3d(0, 0, 0)), Similarity{}, sink);
  live.feed(live_sample(1, 2, false, Eigen::Vector3d(5, 0, 0)), Similarity{}, sink);  // the object moved +5 x
  // Anchored at the first pose: a stylus at (6, 0, 0) now is at (1, 0, 0) relative to the object then.
  EXPECT_EQ(live.stylus(live_sample(1, 1, false, Eigen::Vector3d(6, 0, 0))).sample->position, Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(live.anchor_to_current());
  EXPECT_EQ(live.stylus(live_sample(1, 1, false, Eigen::Vector3d(6, 0, 0))).sample->position, Eigen::Vector3d(6, 0, 0));
  EXPECT_FALSE(LivePath().anchor_to_current());  // no reference station
}

}  // namespace
}  // namespace scanpaint::paint
