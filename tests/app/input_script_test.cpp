#include "app/input_script.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "app/painter.h"
#include "core/errors.h"
#include "registration/registration_file.h"
#include "render/null_renderer.h"
#include "support/temp_dir.h"
#include "support/test_meshes.h"

namespace scanpaint::app {
namespace {

using Kind = ScriptCommand::Kind;

TEST(InputScript, ParsesEveryCommand) {
  const auto c = parse_input_script(
      "# a comment\n"
      "\n"
      "wait 3\n"
      "move 10 20.5\n"
      "press right 1 2 shift ctrl\n"
      "release right 1 2\n"
      "key z ctrl shift\n"
      "key ]\n"
      "scroll -1.5\n"
      "screenshot a.png\n"
      "screenshot-ui b.png\n"
      "save out.ply\n"
      "quit\n",
      "s.txt");
  ASSERT_EQ(c.size(), 11u);
  EXPECT_EQ(c[0].kind, Kind::wait);
  EXPECT_EQ(c[0].frames, 3);
  EXPECT_EQ(c[1].kind, Kind::move);
  EXPECT_FLOAT_EQ(c[1].y, 20.5f);
  EXPECT_EQ(c[2].kind, Kind::press);
  EXPECT_EQ(c[2].button, MouseButton::right);
  EXPECT_EQ(c[2].modifiers, modifier::kShift | modifier::kControl);
  EXPECT_EQ(c[3].kind, Kind::release);
  EXPECT_EQ(c[4].key, Key::z);
  EXPECT_EQ(c[5].key, Key::right_bracket);
  EXPECT_FLOAT_EQ(c[6].steps, -1.5f);
  EXPECT_EQ(c[7].path, "a.png");
  EXPECT_EQ(c[8].kind, Kind::screenshot_ui);
  EXPECT_EQ(c[9].kind, Kind::save);
  EXPECT_EQ(c[10].kind, Kind::quit);
}

TEST(InputScript, DragExpandsIntoPressMovesRelease) {
  const auto c = parse_input_script("drag 0 0 10 20 4\n", "s.txt");
  ASSERT_EQ(c.size(), 7u);
  EXPECT_EQ(c[0].kind, Kind::move);
  EXPECT_EQ(c[1].kind, Kind::press);
  for (int i = 1; i <= 4; ++i) {
    EXPECT_EQ(c[1 + i].kind, Kind::move);
    EXPECT_FLOAT_EQ(c[1 + i].x, 2.5f * i);
    EXPECT_FLOAT_EQ(c[1 + i].y, 5.0f * i);
  }
  EXPECT_EQ(c[6].kind, Kind::release);
}

TEST(InputScript, ParsesTrackerAndRegistration) {
  const auto c = parse_input_script(
      "registration identity\n"
      "registration reg/REG.json\n"
      "tracker 10 20.5 down\n"
      "tracker 11 21 up\n",
      "s.txt");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].kind, Kind::registration);
  EXPECT_TRUE(c[0].path.empty());
  EXPECT_EQ(c[1].kind, Kind::registration);
  EXPECT_EQ(c[1].path, "reg/REG.json");
  EXPECT_EQ(c[2].kind, Kind::tracker);
  EXPECT_FLOAT_EQ(c[2].x, 10.0f);
  EXPECT_FLOAT_EQ(c[2].y, 20.5f);
  EXPECT_TRUE(c[2].pressed);
  EXPECT_EQ(c[3].kind, Kind::tracker);
  EXPECT_FALSE(c[3].pressed);
}

TEST(InputScript, TrackerDragExpandsIntoHeldSamplesThenARelease) {
  const auto c = parse_input_script("tracker_drag 0 0 10 20 4\n", "s.txt");
  ASSERT_EQ(c.size(), 6u);
  for (int i = 0; i <= 4; ++i) {
    EXPECT_EQ(c[i].kind, Kind::tracker);
    EXPECT_TRUE(c[i].pressed) << i;
    EXPECT_FLOAT_EQ(c[i].x, 2.5f * i);
    EXPECT_FLOAT_EQ(c[i].y, 5.0f * i);
  }
  EXPECT_EQ(c[5].kind, Kind::tracker);
  EXPECT_FALSE(c[5].pressed);
  EXPECT_FLOAT_EQ(c[5].x, 10.0f);
  EXPECT_FLOAT_EQ(c[5].y, 20.0f);
}

TEST(InputScript, ErrorsNameFileAndLine) {
  for (const char* bad :
       {"jump 1 2", "move 1", "move a b", "press up 1 2", "key q", "press left 1 2 meta", "wait -1", "drag 0 0 1 1 0",
        "quit now", "tracker 1 2", "tracker 1 2 sideways", "tracker 1 2 down now", "tracker_drag 0 0 1 1 0",
        "tracker_drag 0 0 1 1", "registration", "registration identity now", "stats", "stats a.json b.json"}) {
    try {
      parse_input_script(std::string("wait 1\n") + bad + "\n", "s.txt");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const IoError& e) {
      EXPECT_EQ(e.where().line, 2u) << bad;
      EXPECT_NE(std::string(e.what()).find("s.txt"), std::string::npos);
    }
  }
  EXPECT_THROW(read_input_script("/nonexistent/script.txt"), IoError);
}

// Playing tracker commands on the null renderer: a 2 x 2 grid in z = 0 facing the camera (looking down -z).
class ScriptPlayTest : public ::testing::Test {
 protected:
  static constexpr int kSize = 300;
  static constexpr Rgba8 kRed{255, 0, 0, 255};

  void open(Painter& painter) {
    painter.document().session_options.journal.sync = false;
    painter.view().set_viewport(kSize, kSize);
    ASSERT_TRUE(painter.document().set_mesh(test::grid_plane(60, 60, 2.0f / 60, Vec3f(-1, -1, 0)),
                                 dir_ / ("grid" + std::to_string(++opened_) + ".ply")));
    painter.view().camera.elevation_deg = 0;
    painter.view().camera.azimuth_deg = 0;
    paint::Brush brush = painter.brushes().brush();
    brush.shape.radius = 0.1f;
    brush.source = std::make_shared<paint::SolidColor>(kRed);
    ASSERT_TRUE(painter.brushes().set_brush(brush));
  }

  void play(Painter& painter, const std::string& script) {
    for (const ScriptCommand& c : parse_input_script(script, "s.txt")) EXPECT_TRUE(play_command(painter, c));
  }

  // Where the ray through pixel (x, y) meets the plane z = 0, solved directly.
  static Vec3d plane_hit(const Painter& painter, float x, float y) {
    const render::Ray ray = painter.view().camera.pick_ray(x, y, kSize, kSize);
    const float t = -ray.origin.z() / ray.direction.z();
    return (ray.origin + t * ray.direction).cast<double>();
  }

  static std::vector<bool> red_vertices(const Painter& painter) {
    std::vector<bool> red;
    for (const Rgba8& c : painter.document().mesh().colors) red.push_back(c == kRed);
    return red;
  }

  test::TempDir dir_;
  int opened_ = 0;
  render::NullRenderer renderer_a_, renderer_b_;
};

TEST_F(ScriptPlayTest, TrackerDragPaintsWhatTheSamplesSentDirectlyPaint) {
  // A known similarity (scale 2, a turn about a skew axis, an offset), so that the samples really are in
  // a tracker frame other than the mesh's.
  Similarity mesh_from_tracker;
  mesh_from_tracker.scale = 2;
  mesh_from_tracker.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()));
  mesh_from_tracker.translation = Vec3d(0.3, -0.2, 5);
  registration::RegistrationRecord record;
  record.mesh_from_tracker = mesh_from_tracker;
  record.method = "test";
  registration::write_registration(record, dir_ / "REG.json");

  Painter scripted(renderer_a_);
  open(scripted);
  play(scripted, "registration " + (dir_ / "REG.json").string() + "\ntracker_drag 100 150 200 170 12\n");

  // The same stroke as samples made here: the tip where the pixel's ray meets the plane, pointing along the
  // ray, in the tracker frame.
  Painter direct(renderer_b_);
  open(direct);
  direct.document().wizard()->set_mesh_from_tracker(mesh_from_tracker);
  direct.document().wizard()->go_to(WizardStep::done);
  const Similarity tracker_from_mesh = mesh_from_tracker.inverse();
  std::vector<tracking::PoseSample> samples;
  for (int i = 0; i <= 12; ++i) {
    const float x = 100 + 100.0f * i / 12, y = 150 + 20.0f * i / 12;
    const render::Ray ray = direct.view().camera.pick_ray(x, y, kSize, kSize);
    tracking::PoseSample s;
    s.position = tracker_from_mesh.apply(plane_hit(direct, x, y));
    s.orientation =
        tracker_from_mesh.rotation * Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitX(), ray.direction.cast<double>());
    s.pressed = true;
    samples.push_back(s);
  }
  samples.push_back(samples.back());
  samples.back().pressed = false;
  direct.stylus().tracker_samples(samples);

  const std::vector<bool> red = red_vertices(scripted);
  EXPECT_EQ(red, red_vertices(direct));
  EXPECT_GT(std::count(red.begin(), red.end(), true), 100);
  // Near the start painted, far from the stroke not.
  const Mesh& mesh = scripted.document().mesh();
  const Vec3d start = plane_hit(scripted, 100, 150);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const double d = (mesh.positions[v].cast<double>() - start).norm();
    if (d < 0.08) {
      EXPECT_TRUE(red[v]) << v;
    }
  }
  EXPECT_FALSE(red[0]);  // the corner (-1, -1)
  // One stroke, ended by the release; the stylus points into the grid.
  EXPECT_EQ(scripted.document().undo_depth(), 1u);
  ASSERT_TRUE(scripted.stylus().stylus_pose());
  EXPECT_LT((scripted.stylus().stylus_pose()->tip.cast<double>() - plane_hit(scripted, 200, 170)).norm(), 1e-4);
  EXPECT_LT(scripted.stylus().stylus_pose()->direction().z(), -0.9f);
  // The mouse over the same pixels paints the same vertices (the two paths meet in paint_pose).
  render::NullRenderer renderer_c;
  Painter mouse(renderer_c);
  open(mouse);
  play(mouse, "drag 100 150 200 170 12\n");
  EXPECT_EQ(red_vertices(mouse), red);
}

TEST_F(ScriptPlayTest, CursorPredictionMovesTheCursorAheadButNotThePaint) {
  // A stroke across the grid at constant velocity, identity registration, 120 Hz: with prediction the cursor
  // is the newest tip plus velocity x horizon; the paint is the same as without it.
  Painter plain(renderer_a_), predicted(renderer_b_);
  const Vec3d velocity(0.6, 0.15, 0.0);  // mesh units per second
  const double horizon = 0.025;
  std::vector<tracking::PoseSample> samples;
  for (int i = 0; i <= 40; ++i) {
    tracking::PoseSample s;
    s.t_s = i / 120.0;
    s.position = Vec3d(-0.5, -0.2, 0.0) + velocity * s.t_s;
    s.orientation = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitX(), -Vec3d::UnitZ());
    s.pressed = true;
    samples.push_back(s);
  }
  for (Painter* p : {&plain, &predicted}) {
    open(*p);
    p->document().wizard()->set_mesh_from_tracker(Similarity{});
    p->document().wizard()->go_to(WizardStep::done);
  }
  predicted.stylus().set_cursor_prediction(tracking::PredictionConfig{horizon, 0.0, 0.1, 0.25});
  EXPECT_TRUE(predicted.stylus().cursor_prediction());
  plain.stylus().tracker_samples(samples);
  predicted.stylus().tracker_samples(samples);
  ASSERT_TRUE(plain.stylus().stylus_pose());
  ASSERT_TRUE(predicted.stylus().stylus_pose());
  const Vec3d newest = samples.back().position;
  EXPECT_LT((plain.stylus().stylus_pose()->tip.cast<double>() - newest).norm(), 1e-5);
  EXPECT_LT((predicted.stylus().stylus_pose()->tip.cast<double>() - (newest + velocity * horizon)).norm(), 1e-5);
  const std::vector<bool> red = red_vertices(plain);
  EXPECT_EQ(red_vertices(predicted), red) << "paint lands where the stylus was measured";
  EXPECT_GT(std::count(red.begin(), red.end(), true), 50);
  EXPECT_THROW(predicted.stylus().set_cursor_prediction(tracking::PredictionConfig{-1.0, 0.0, 0.1, 0.25}), InvalidInput);
}

TEST_F(ScriptPlayTest, ReleasedTrackerSamplesDoNotPaint) {
  Painter painter(renderer_a_);
  open(painter);
  play(painter, "registration identity\ntracker 150 150 up\ntracker 160 150 up\ntracker 170 150 up\n");
  const std::vector<bool> red = red_vertices(painter);
  EXPECT_EQ(std::count(red.begin(), red.end(), true), 0);
  EXPECT_EQ(painter.document().undo_depth(), 0u);
  // The stylus did move (identity: its tip is the surface point in mesh coordinates).
  ASSERT_TRUE(painter.stylus().stylus_pose());
  EXPECT_LT((painter.stylus().stylus_pose()->tip.cast<double>() - plane_hit(painter, 170, 150)).norm(), 1e-4);
  // The registration is the project's, journaled.
  ASSERT_TRUE(painter.document().session()->project().registration);
  EXPECT_EQ(painter.document().session()->project().registration->method, "set");
  // One held sample paints.
  play(painter, "tracker 150 150 down\ntracker 150 150 up\n");
  const std::vector<bool> after = red_vertices(painter);
  EXPECT_GT(std::count(after.begin(), after.end(), true), 10);
  EXPECT_EQ(painter.document().undo_depth(), 1u);
}

TEST_F(ScriptPlayTest, OffTheMeshAHeldSampleIsNotSentAndAReleaseKeepsTheStylus) {
  Painter painter(renderer_a_);
  open(painter);
  play(painter, "registration identity\ntracker 150 150 up\n");
  EXPECT_FALSE(painter.tracker_sample_at(2, 2, true));
  const auto up = painter.tracker_sample_at(2, 2, false);
  ASSERT_TRUE(up);
  EXPECT_FALSE(up->pressed);
  EXPECT_LT((up->position - plane_hit(painter, 150, 150)).norm(), 1e-4);
}

TEST_F(ScriptPlayTest, TrackerWithoutRegistrationIsAnError) {
  Painter painter(renderer_a_);
  open(painter);
  const auto c = parse_input_script("tracker 150 150 down\n", "s.txt");
  EXPECT_FALSE(play_command(painter, c[0]));
  EXPECT_FALSE(painter.messages().messages().empty());
  EXPECT_FALSE(painter.tracker_sample_at(150, 150, true));
  const auto bad = parse_input_script("registration /nonexistent/REG.json\n", "s.txt");
  EXPECT_FALSE(play_command(painter, bad[0]));
  Similarity zero;
  zero.scale = 0;
  EXPECT_FALSE(painter.document().set_registration(zero));
  EXPECT_FALSE(painter.document().wizard()->has_alignment());
}

// `stats PATH`: the frames since the last stats, each full or lazy with the triangles it drew, decided by the
// null renderer as the GL one decides.
TEST_F(ScriptPlayTest, StatsWritesTheFramesSinceTheLastStats) {
  EXPECT_EQ(parse_input_script("stats out/s.json\n", "s.txt").at(0).kind, Kind::stats);
  Painter painter(renderer_a_);
  open(painter);
  const std::size_t faces = painter.document().mesh().face_count();
  play(painter, "registration identity\n");
  painter.draw_frame();  // the whole mesh goes up: full
  painter.draw_frame();  // nothing changed: lazy, no triangles
  const std::vector<Rgba8> before = painter.document().mesh().colors;
  play(painter, "tracker 150 150 down\ntracker 150 150 up\n");
  painter.draw_frame();  // the painted spot: lazy
  std::vector<std::uint32_t> painted;
  for (std::uint32_t v = 0; v < before.size(); ++v)
    if (painter.document().mesh().colors[v] != before[v]) painted.push_back(v);
  ASSERT_GT(painted.size(), 5u);
  const std::set<std::uint32_t> set(painted.begin(), painted.end());
  const auto touching = static_cast<std::uint64_t>(
      std::count_if(painter.document().mesh().triangles.begin(), painter.document().mesh().triangles.end(),
                    [&](const Triangle& t) { return set.count(t[0]) || set.count(t[1]) || set.count(t[2]); }));
  painter.view().camera.azimuth_deg += 10;
  painter.draw_frame();  // the camera moved: full

  const std::filesystem::path path = dir_ / "stats1.json";
  play(painter, "stats " + path.string() + "\n");
  std::ifstream in(path);
  const nlohmann::json stats = nlohmann::json::parse(in);
  ASSERT_EQ(stats.at("count"), 4);
  EXPECT_EQ(stats.at("full"), 2);
  EXPECT_EQ(stats.at("lazy"), 2);
  EXPECT_EQ(stats.at("dropped"), 0);
  const nlohmann::json& frames = stats.at("frames");
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].at("kind"), "full");
  EXPECT_EQ(frames[0].at("triangles"), faces);
  EXPECT_EQ(frames[1].at("kind"), "lazy");
  EXPECT_EQ(frames[1].at("triangles"), 0);
  EXPECT_EQ(frames[2].at("kind"), "lazy");
  // The painter sends vertex ranges that may bridge small gaps: at least the painted vertices' faces.
  EXPECT_GE(frames[2].at("triangles").get<std::uint64_t>(), touching);
  EXPECT_LT(frames[2].at("triangles").get<std::uint64_t>(), 2 * touching);
  EXPECT_EQ(frames[3].at("kind"), "full");
  EXPECT_EQ(frames[3].at("triangles"), faces);
  for (const auto& f : frames) {
    EXPECT_GE(f.at("ms").get<double>(), f.at("draw_ms").get<double>());
    EXPECT_GE(f.at("draw_ms").get<double>(), 0.0);
  }

  // Only the frames since: two still frames, both lazy.
  painter.draw_frame();
  painter.draw_frame();
  const std::filesystem::path second = dir_ / "stats2.json";
  play(painter, "stats " + second.string() + "\n");
  std::ifstream in2(second);
  const nlohmann::json stats2 = nlohmann::json::parse(in2);
  EXPECT_EQ(stats2.at("count"), 2);
  EXPECT_EQ(stats2.at("lazy"), 2);
  EXPECT_EQ(painter.frame_records().size(), 0u);

  // A path that cannot be written: an error, no file, and the frames are kept for the next stats.
  painter.draw_frame();
  const auto bad = parse_input_script("stats " + (dir_ / "missing" / "s.json").string() + "\n", "s.txt");
  EXPECT_FALSE(play_command(painter, bad[0]));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "missing"));
  EXPECT_EQ(painter.frame_records().size(), 1u);
}

}  // namespace
}  // namespace scanpaint::app
