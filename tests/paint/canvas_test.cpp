#include "paint/canvas.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "core/errors.h"
#include "core/voxel_hash.h"
#include "io/mesh_io.h"
#include "paint_fixtures.h"
#include "support/test_meshes.h"

namespace scanpaint::paint {
namespace {

using test::kWhite;

using test::to_d;
using test::Vec3d;

constexpr Rgba8 kRed{255, 0, 0, 255};

Mesh prepared(Mesh m) {
  if (!m.has_normals()) compute_vertex_normals(m);
  m.colors.assign(m.vertex_count(), kWhite);
  return m;
}

const Mesh& bunny() {
  static const Mesh mesh = prepared(io::read_mesh(scanpaint::test::glmark2_bunny_path()));
  return mesh;
}

float diagonal(const Mesh& m) { return bounds(m).diagonal(); }

Brush sphere_brush(float radius, Fill fill = Fill::volume, Occlusion occlusion = Occlusion::facing) {
  Brush b;
  b.shape.kind = BrushShapeKind::sphere;
  b.shape.radius = radius;
  b.fill = fill;
  b.occlusion = occlusion;
  b.source = std::make_shared<SolidColor>(kRed);
  return b;
}

std::vector<char> changed_from(const Mesh& before, const Mesh& after) {
  std::vector<char> out(before.vertex_count());
  for (std::size_t v = 0; v < out.size(); ++v) out[v] = before.colors[v] != after.colors[v];
  return out;
}

std::size_t count(const std::vector<char>& mask) {
  return static_cast<std::size_t>(std::count(mask.begin(), mask.end(), 1));
}

// A stroke of sample poses: tips from `start` in steps of `step`, the direction turning from d0 to d1.
std::vector<BrushPose> stroke(const Vec3f& start, const Vec3f& step, int samples, const Vec3f& d0, const Vec3f& d1) {
  std::vector<BrushPose> poses;
  const Eigen::Quaternionf q0 = BrushPose::pointing({0, 0, 0}, d0).orientation;
  const Eigen::Quaternionf q1 = BrushPose::pointing({0, 0, 0}, d1).orientation;
  for (int i = 0; i < samples; ++i) {
    BrushPose p;
    p.tip = start + static_cast<float>(i) * step;
    p.orientation = q0.slerp(samples > 1 ? static_cast<float>(i) / static_cast<float>(samples - 1) : 0.0f, q1);
    poses.push_back(p);
  }
  return poses;
}

std::vector<ChangeSet> paint_stroke(Canvas& canvas, const std::vector<BrushPose>& poses) {
  std::vector<ChangeSet> out;
  canvas.begin_stroke();
  for (const BrushPose& p : poses) out.push_back(canvas.paint(p));
  canvas.end_stroke();
  return out;
}

// The brute-force truth for a sphere stroke: a vertex is painted when some sample's sweep (the first sample:
// the ball; later ones: the capsule from the previous tip) holds it and its normal faces the direction of
// that sweep's governing pose (the point of the tip's path nearest the vertex). Ambiguous vertices (on a
// boundary within rounding) are -1.
std::vector<int> brute_sphere_stroke(const Mesh& mesh, const std::vector<BrushPose>& poses, double radius,
                                     bool facing_test) {
  std::vector<int> out(mesh.vertex_count(), 0);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3d p = to_d(mesh.positions[v]);
    const Vec3d n = to_d(mesh.normals[v]);
    bool painted = false, ambiguous = false;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const BrushPose& a = i == 0 ? poses[0] : poses[i - 1];
      const BrushPose& b = poses[i];
      double s = 0;
      const double d = test::segment_distance(p, to_d(a.tip), to_d(b.tip), &s);
      if (std::abs(d - radius) < 1e-5 * radius) ambiguous = true;
      if (d > radius) continue;
      if (!facing_test) {
        painted = true;
        continue;
      }
      const Vec3d dir = a.orientation.cast<double>().slerp(s, b.orientation.cast<double>()) * Vec3d::UnitX();
      const double dot = n.dot(dir);
      if (std::abs(dot) < 1e-4) ambiguous = true;
      if (dot < 0) painted = true;
    }
    out[v] = ambiguous ? -1 : painted ? 1 : 0;
  }
  return out;
}

void expect_matches(const std::vector<char>& painted, const std::vector<int>& truth, std::size_t min_painted) {
  std::size_t mismatches = 0, truly_painted = 0, ambiguous = 0;
  for (std::size_t v = 0; v < truth.size(); ++v) {
    if (truth[v] < 0) {
      ++ambiguous;
      continue;
    }
    truly_painted += truth[v];
    if ((painted[v] != 0) != (truth[v] == 1)) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GE(truly_painted, min_painted);
  EXPECT_LT(ambiguous, truth.size() / 100 + 5);
}

// A start point just off the bunny's surface and the inward direction there.
void bunny_start(Vec3f& start, Vec3f& inward, float lift) {
  const Mesh& m = bunny();
  const std::uint32_t v = static_cast<std::uint32_t>(m.vertex_count() / 3);
  inward = -m.normals[v];
  start = m.positions[v] - inward * lift;
}

TEST(Canvas, VolumeFacingMatchesBruteForceForSlowStrokes) {
  Mesh mesh = bunny();
  const float radius = 0.03f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.3f * radius);
  const Vec3f across = inward.unitOrthogonal();
  const auto poses = stroke(start, across * (0.25f * radius), 40, inward, inward);
  Canvas canvas(mesh, sphere_brush(radius));
  std::set<std::uint32_t> reported;
  for (const ChangeSet& c : paint_stroke(canvas, poses)) reported.insert(c.vertices.begin(), c.vertices.end());
  const auto painted = changed_from(bunny(), mesh);
  expect_matches(painted, brute_sphere_stroke(bunny(), poses, radius, true), 200);
  EXPECT_EQ(reported.size(), count(painted));  // every painted vertex was reported, once per change
}

TEST(Canvas, VolumeFacingMatchesBruteForceForFastTurningStrokes) {
  Mesh mesh = bunny();
  const float radius = 0.02f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.2f * radius);
  const Vec3f across = inward.unitOrthogonal();
  // Samples four radii apart, the brush turning by 60 degrees over the stroke.
  const Vec3f turned = Eigen::AngleAxisf(1.05f, across.cross(inward).normalized()) * inward;
  const auto poses = stroke(start, across * (4.0f * radius), 7, inward, turned);
  Canvas canvas(mesh, sphere_brush(radius));
  paint_stroke(canvas, poses);
  expect_matches(changed_from(bunny(), mesh), brute_sphere_stroke(bunny(), poses, radius, true), 100);
}

TEST(Canvas, VolumeWithoutOcclusionPaintsTheWholeSweptVolume) {
  Mesh mesh = bunny();
  const float radius = 0.04f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.0f);
  const auto poses = stroke(start, inward.unitOrthogonal() * (3.0f * radius), 5, inward, -inward);
  Canvas canvas(mesh, sphere_brush(radius, Fill::volume, Occlusion::none));
  paint_stroke(canvas, poses);
  expect_matches(changed_from(bunny(), mesh), brute_sphere_stroke(bunny(), poses, radius, false), 300);
}

TEST(Canvas, FloodIsASubsetOfVolume) {
  const float radius = 0.05f * diagonal(bunny());
  Vec3f start, inward;
  bunny_start(start, inward, 0.2f * radius);
  for (const float step : {0.2f, 3.0f}) {
    const auto poses = stroke(start, inward.unitOrthogonal() * (step * radius), 12, inward, inward);
    Mesh by_volume = bunny(), by_flood = bunny();
    Canvas volume_canvas(by_volume, sphere_brush(radius, Fill::volume));
    Canvas flood_canvas(by_flood, sphere_brush(radius, Fill::flood));
    paint_stroke(volume_canvas, poses);
    paint_stroke(flood_canvas, poses);
    const auto volume = changed_from(bunny(), by_volume), flood = changed_from(bunny(), by_flood);
    for (std::size_t v = 0; v < volume.size(); ++v)
      if (flood[v]) {
        ASSERT_TRUE(volume[v]) << "flood painted vertex " << v << " outside the volume fill";
      }
    EXPECT_GT(count(flood), count(volume) / 2);
  }
}

TEST(Canvas, FloodEqualsVolumeOnAConvexPatch) {
  const Mesh sphere = prepared(scanpaint::test::icosphere(5));
  for (const float step : {0.03f, 0.45f}) {  // a fifth of the radius, and three radii
    // A stroke along a great circle, the tip just above the surface, the brush pointing at the centre.
    std::vector<BrushPose> poses;
    for (int i = 0; i < 10; ++i) {
      const float a = static_cast<float>(i) * step;
      const Vec3f on(std::cos(a), std::sin(a), 0.0f);
      poses.push_back(BrushPose::pointing(1.02f * on, -on));
    }
    Mesh by_volume = sphere, by_flood = sphere;
    Canvas volume_canvas(by_volume, sphere_brush(0.15f, Fill::volume));
    Canvas flood_canvas(by_flood, sphere_brush(0.15f, Fill::flood));
    paint_stroke(volume_canvas, poses);
    paint_stroke(flood_canvas, poses);
    const auto volume = changed_from(sphere, by_volume);
    EXPECT_EQ(volume, changed_from(sphere, by_flood));
    EXPECT_GT(count(volume), 100u);
  }
}

TEST(Canvas, Fig5AFloodMissesTheFarSideOfAnIndentationVolumeDoesNot) {
  const float half_gap = 0.1f;
  const Mesh mesh = prepared(test::indentation(half_gap, 1.0f, 0.02f));
  // Directly above the indentation, slightly towards its left side, pointing down.
  const BrushPose pose = BrushPose::pointing({-0.03f, 0.0f, 0.1f}, {0, 0, -1});
  for (const Occlusion occlusion : {Occlusion::none, Occlusion::facing}) {
    Mesh by_volume = mesh, by_flood = mesh;
    paint_sample(by_volume, sphere_brush(0.35f, Fill::volume, occlusion), pose);
    paint_sample(by_flood, sphere_brush(0.35f, Fill::flood, occlusion), pose);
    const auto volume = changed_from(mesh, by_volume), flood = changed_from(mesh, by_flood);
    std::size_t far_by_volume = 0, far_by_flood = 0, near_by_flood = 0;
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      const bool far_side = mesh.positions[v].x() >= half_gap - 1e-6f;
      const bool near_side = mesh.positions[v].x() <= -half_gap + 1e-6f;
      far_by_volume += far_side && volume[v];
      far_by_flood += far_side && flood[v];
      near_by_flood += near_side && flood[v];
      if (flood[v]) {
        EXPECT_TRUE(volume[v]);
      }
    }
    EXPECT_GT(far_by_volume, 50u);
    EXPECT_EQ(far_by_flood, 0u);
    EXPECT_GT(near_by_flood, 50u);
    if (occlusion == Occlusion::none) {
      // The far wall (x = +half_gap, below the rim) is in the brush: volume paints it, flood cannot reach it.
      std::size_t far_wall = 0;
      for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        far_wall += volume[v] && std::abs(mesh.positions[v].x() - half_gap) < 1e-6f && mesh.positions[v].z() < -0.05f;
      EXPECT_GT(far_wall, 20u);
    }
  }
}

TEST(Canvas, Fig5BFacingPaintsTheOccludedSideVisibleDoesNot) {
  const float spacing = 0.06f;
  const Mesh mesh = prepared(test::two_peaks(spacing));
  // Up and to the left of peak A, aimed past it at the left flank of peak B.
  const Vec3f tip(-1.6f, 0.0f, 2.6f);
  const BrushPose pose = BrushPose::pointing(tip, Vec3f(0.6f, 0.0f, 0.6f) - tip);
  Brush cone;
  cone.shape.kind = BrushShapeKind::cone;
  cone.shape.angle_deg = 20;
  cone.shape.height = 4.5f;
  cone.source = std::make_shared<SolidColor>(kRed);
  Mesh by_facing = mesh, by_visible = mesh;
  cone.occlusion = Occlusion::facing;
  paint_sample(by_facing, cone, pose);
  cone.occlusion = Occlusion::visible;
  paint_sample(by_visible, cone, pose);
  const auto facing = changed_from(mesh, by_facing), visible = changed_from(mesh, by_visible);

  std::size_t occluded_but_painted = 0, clear = 0;
  const double eps = 0.25 * spacing;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (visible[v]) {
      ASSERT_TRUE(facing[v]) << "visible must be a subset of facing";
    }
    if (!facing[v]) continue;
    const test::Sight sight = test::brute_sight(mesh, to_d(tip), to_d(mesh.positions[v]), eps);
    if (sight == test::Sight::blocked) {
      ++occluded_but_painted;
      EXPECT_FALSE(visible[v]) << "vertex " << v << " is hidden behind the other peak";
    } else if (sight == test::Sight::clear) {
      ++clear;
      EXPECT_TRUE(visible[v]) << "vertex " << v << " is in plain sight";
    }
  }
  EXPECT_GT(occluded_but_painted, 30u);  // facing really does paint the hidden flank of peak B
  EXPECT_GT(clear, 100u);
}

TEST(Canvas, GluePutsTheTipOnTheSurfaceAndPaintsWithABrushSmallerThanTheError) {
  const Mesh plane = prepared(scanpaint::test::grid_plane(200, 200, 0.01f));
  const float radius = 0.02f, error = 0.05f;  // the sensor floats above the surface by the registration error
  const BrushPose sensor = BrushPose::pointing({1.003f, 0.997f, error}, {0, 0, -1});

  Mesh unglued = plane;
  const ChangeSet none = paint_sample(unglued, sphere_brush(radius), sensor);
  EXPECT_TRUE(none.empty());

  Mesh glued = plane;
  Brush brush = sphere_brush(radius);
  brush.glue = true;
  Canvas canvas(glued, brush);
  canvas.paint(sensor);
  ASSERT_TRUE(canvas.last_pose());
  const Vec3f tip = canvas.last_pose()->tip;
  EXPECT_NEAR(tip.z(), 0.0f, 1e-6f);
  EXPECT_NEAR(tip.x(), 1.003f, 1e-5f);
  EXPECT_NEAR(tip.y(), 0.997f, 1e-5f);
  // A stroke: each sample glued, the sweep runs between the glued tips.
  std::vector<BrushPose> sensors{sensor};
  for (int i = 1; i <= 8; ++i)
    sensors.push_back(BrushPose::pointing({1.003f + 0.013f * i, 0.997f, error * (1 + 0.1f * i)}, {0, 0, -1}));
  for (std::size_t i = 1; i < sensors.size(); ++i) canvas.paint(sensors[i]);
  canvas.end_stroke();
  std::vector<BrushPose> glued_poses = sensors;
  for (BrushPose& p : glued_poses) p.tip.z() = 0;
  expect_matches(changed_from(plane, glued), brute_sphere_stroke(plane, glued_poses, radius, true), 20);

  // On a curved surface the glued tip lies on the mesh.
  Mesh sphere = prepared(scanpaint::test::icosphere(5));
  brush.shape.radius = 0.06f;  // still below the error of 0.1
  Canvas on_sphere(sphere, brush);
  const Vec3f out = Vec3f(0.3f, 0.5f, 0.8f).normalized();
  on_sphere.paint(BrushPose::pointing(1.1f * out, -out));
  const float r = on_sphere.last_pose()->tip.norm();
  EXPECT_GT(r, 0.999f);  // icosphere(5) facets sag less than 1e-3 below the unit sphere
  EXPECT_LE(r, 1.0f + 1e-5f);
  EXPECT_GE(on_sphere.last_stats().changed, 5u);
  for (std::size_t v = 0; v < sphere.vertex_count(); ++v)
    if (sphere.colors[v] == kRed) {
      EXPECT_LE((sphere.positions[v] - on_sphere.last_pose()->tip).norm(), 0.06f);
    }
}

// Cylinder and cone sweeps on a plane, against a fine brute-force sampling of the continuous motion.
void expect_swept_shape(const Brush& brush, const BrushVolume& volume, std::uint32_t seed) {
  const Mesh plane = prepared(scanpaint::test::grid_plane(120, 120, 0.01f));
  std::mt19937 rng(seed);
  const Vec3f down_tilted = Vec3f(0.8f, 0.1f, -0.6f).normalized();
  const Vec3f other = Vec3f(-0.3f, 0.7f, -0.65f).normalized();
  const std::vector<BrushPose> poses{BrushPose::pointing({0.3f, 0.3f, 0.03f}, down_tilted),
                                     BrushPose::pointing({0.7f, 0.5f, 0.02f}, other),
                                     BrushPose::pointing({0.8f, 0.9f, 0.05f}, down_tilted)};
  Mesh mesh = plane;
  Canvas canvas(mesh, brush);
  paint_stroke(canvas, poses);
  const auto painted = changed_from(plane, mesh);
  const float margin = 0.1f * volume.size();
  std::size_t deep = 0;
  for (std::size_t v = 0; v < plane.vertex_count(); ++v) {
    const Vec3f p = plane.positions[v];
    float best = std::numeric_limits<float>::infinity();
    // Vertices beyond reach of the tip's path cannot be inside; skip their fine sampling.
    double path_distance = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < poses.size(); ++i)
      path_distance =
          std::min(path_distance, test::segment_distance(to_d(p), to_d(poses[i - 1].tip), to_d(poses[i].tip)));
    if (path_distance > volume.reach() + 0.01) {
      EXPECT_FALSE(painted[v]) << "vertex " << v << " painted beyond the brush's reach";
      continue;
    }
    for (std::size_t i = 1; i < poses.size(); ++i)
      for (int j = 0; j <= 1000; ++j) {
        const double s = j / 1000.0;
        BrushPose pose;
        pose.tip = (to_d(poses[i - 1].tip) + s * (to_d(poses[i].tip) - to_d(poses[i - 1].tip))).cast<float>();
        pose.orientation =
            poses[i - 1].orientation.cast<double>().slerp(s, poses[i].orientation.cast<double>()).cast<float>();
        best = std::min(best, volume.signed_distance(p, pose));
      }
    if (painted[v]) {
      EXPECT_LE(best, 2e-3f) << "vertex " << v << " painted outside the swept volume";
    }
    if (best <= -margin) {
      ++deep;
      EXPECT_TRUE(painted[v]) << "vertex " << v << " deep inside the swept volume left unpainted";
    }
  }
  EXPECT_GT(deep, 100u);
}

TEST(Canvas, CylinderStrokeFillsItsSweptVolume) {
  Brush brush;
  brush.shape.kind = BrushShapeKind::cylinder;
  brush.shape.radius = 0.04f;
  brush.shape.length = 0.2f;
  brush.occlusion = Occlusion::none;
  expect_swept_shape(brush, CylinderVolume(0.04f, 0.2f), 21);
}

TEST(Canvas, ConeStrokeFillsItsSweptVolume) {
  Brush brush;
  brush.shape.kind = BrushShapeKind::cone;
  brush.shape.angle_deg = 25;
  brush.shape.height = 0.15f;
  brush.occlusion = Occlusion::none;
  expect_swept_shape(brush, ConeVolume(25.0f * std::numbers::pi_v<float> / 180.0f, 0.15f), 22);
}

TEST(Canvas, BlendCoverageDoesNotDarkenWhereSamplesOverlap) {
  const Mesh plane = prepared(scanpaint::test::grid_plane(100, 100, 0.01f));
  Mesh mesh = plane;
  Brush brush = sphere_brush(0.05f);
  brush.filter = {FilterKind::blend, 0.5f, Falloff::linear};
  Canvas canvas(mesh, brush);
  // Slow (heavy overlap), then one long sample whose capsule needs several covering boxes.
  auto poses = stroke({0.2f, 0.5f, 0.01f}, {0.005f, 0, 0}, 30, {0, 0, -1}, {0, 0, -1});
  poses.push_back(BrushPose::pointing({0.9f, 0.6f, 0.01f}, {0, 0, -1}));
  paint_stroke(canvas, poses);
  const Rgba8 once = composite(kWhite, kRed, 0.5f);
  std::size_t painted = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (mesh.colors[v] == kWhite) continue;
    ++painted;
    ASSERT_EQ(mesh.colors[v], once) << "vertex " << v;
  }
  EXPECT_GT(painted, 500u);
  // A second stroke composites over the first.
  paint_stroke(canvas, {poses[5]});
  const BrushPose& p = poses[5];
  const Rgba8 twice = composite(once, kRed, 0.5f);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if ((mesh.positions[v] - p.tip).norm() < 0.045f) {
      ASSERT_EQ(mesh.colors[v], twice);
    }
}

TEST(Canvas, DistanceFilterFollowsTheTipDistance) {
  const Mesh plane = prepared(scanpaint::test::grid_plane(60, 60, 0.01f));
  for (const Falloff falloff : {Falloff::linear, Falloff::smooth, Falloff::proportional}) {
    Mesh mesh = plane;
    Brush brush = sphere_brush(0.1f);
    brush.filter = {FilterKind::distance, 0.9f, falloff};
    const Vec3f tip(0.3f, 0.3f, 0.02f);
    paint_sample(mesh, brush, BrushPose::pointing(tip, {0, 0, -1}));
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      const double d = (to_d(mesh.positions[v]) - to_d(tip)).norm();
      if (d > 0.1 - 1e-5) {
        if (d > 0.1 + 1e-5) {
          ASSERT_EQ(mesh.colors[v], kWhite);
        }
        continue;
      }
      const double t = d / 0.1;
      const double alpha = 0.9 * (falloff == Falloff::linear   ? 1 - t
                                  : falloff == Falloff::smooth ? 1 - t * t * (3 - 2 * t)
                                                               : t);
      ASSERT_NEAR(mesh.colors[v].g, 255 * (1 - alpha), 0.51 + 1e-3) << "vertex " << v;
      ASSERT_EQ(mesh.colors[v].r, 255);
    }
  }
}

TEST(Canvas, ChangedTrianglesAreThoseTouchingChangedVertices) {
  Mesh mesh = bunny();
  const float radius = 0.03f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.0f);
  Canvas canvas(mesh, sphere_brush(radius));
  canvas.begin_stroke();
  for (const BrushPose& pose : stroke(start, inward.unitOrthogonal() * (0.5f * radius), 6, inward, inward)) {
    const ChangeSet& c = canvas.paint(pose);
    std::set<std::uint32_t> vertices(c.vertices.begin(), c.vertices.end());
    ASSERT_EQ(vertices.size(), c.vertices.size());
    std::set<std::uint32_t> expected;
    for (std::uint32_t f = 0; f < mesh.face_count(); ++f)
      for (const std::uint32_t v : mesh.triangles[f])
        if (vertices.count(v)) expected.insert(f);
    const std::set<std::uint32_t> got(c.triangles.begin(), c.triangles.end());
    ASSERT_EQ(got.size(), c.triangles.size());
    EXPECT_EQ(got, expected);
    EXPECT_EQ(canvas.last_stats().changed, c.vertices.size());
  }
}

struct Recorded {
  std::vector<Rgba8> colors;
  std::vector<Material> materials;
  std::vector<std::vector<std::uint32_t>> changes;
};

Recorded run_session(Occlusion occlusion) {
  Mesh mesh = bunny();
  scanpaint::test::randomize_colors(mesh, 5);
  const float radius = 0.04f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.1f * radius);
  Brush brush = sphere_brush(radius, Fill::flood, occlusion);
  brush.filter = {FilterKind::distance, 0.7f, Falloff::smooth};
  Canvas canvas(mesh, brush);
  Recorded r;
  for (const ChangeSet& c : paint_stroke(canvas, stroke(start, inward.unitOrthogonal() * radius, 8, inward, -inward)))
    r.changes.push_back(c.vertices);
  brush.shape.kind = BrushShapeKind::cone;
  brush.shape.height = 3 * radius;
  brush.fill = Fill::volume;
  brush.channels.specular = true;
  canvas.set_brush(brush);
  for (const ChangeSet& c : paint_stroke(
           canvas, stroke(start - inward * radius, inward.unitOrthogonal() * (0.3f * radius), 8, inward, inward)))
    r.changes.push_back(c.vertices);
  r.colors = mesh.colors;
  r.materials = mesh.materials;
  return r;
}

TEST(Canvas, PaintingIsDeterministicWhateverTheThreadCount) {
  for (const Occlusion occlusion : {Occlusion::facing, Occlusion::visible}) {
    const Recorded a = run_session(occlusion);
    const Recorded b = run_session(occlusion);
    Recorded c;
    tbb::task_arena single(1);
    single.execute([&] { c = run_session(occlusion); });
    EXPECT_TRUE(a.colors == b.colors && a.colors == c.colors);
    EXPECT_TRUE(a.materials == b.materials && a.materials == c.materials);
    EXPECT_EQ(a.changes, b.changes);
    EXPECT_EQ(a.changes, c.changes);
    std::size_t changed = 0;
    for (const auto& s : a.changes) changed += s.size();
    EXPECT_GT(changed, 200u);
  }
}

TEST(Canvas, OneShotEqualsACanvasSample) {
  Mesh a = bunny(), b = bunny();
  const float radius = 0.05f * diagonal(a);
  Vec3f start, inward;
  bunny_start(start, inward, 0.0f);
  const BrushPose from = BrushPose::pointing(start, inward);
  const BrushPose to = BrushPose::pointing(start + inward.unitOrthogonal() * (2 * radius), inward);
  const ChangeSet one_shot = paint_sample(a, sphere_brush(radius), to, from);
  Canvas canvas(b, sphere_brush(radius));
  paint_stroke(canvas, {from, to});
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(one_shot.vertices.size(), count(changed_from(bunny(), a)));
}

TEST(Canvas, LightingCoefficientChannels) {
  Mesh mesh = prepared(scanpaint::test::grid_plane(40, 40, 0.01f));
  Brush brush = sphere_brush(0.08f);
  brush.channels = {false, true, false};
  brush.source = std::make_shared<SolidColor>(Rgba8{200, 200, 200, 255});
  const BrushPose pose = BrushPose::pointing({0.2f, 0.2f, 0.0f}, {0, 0, -1});
  Canvas canvas(mesh, brush);
  ASSERT_TRUE(mesh.has_materials());
  canvas.paint(pose);
  canvas.end_stroke();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    EXPECT_EQ(mesh.colors[v], kWhite);
    const bool inside = (mesh.positions[v] - pose.tip).norm() < 0.0799f;
    if (inside) {
      EXPECT_EQ(mesh.materials[v], (Material{200, kDefaultMaterial.shininess}));
    }
    if ((mesh.positions[v] - pose.tip).norm() > 0.0801f) {
      EXPECT_EQ(mesh.materials[v], kDefaultMaterial);
    }
  }
  canvas.undo();
  for (const Material& m : mesh.materials) {
    ASSERT_EQ(m, kDefaultMaterial);
  }
}

TEST(Canvas, UndoRestoresTheMeshBitForBit) {
  Mesh mesh = bunny();
  scanpaint::test::randomize_colors(mesh, 9);
  mesh.materials.resize(mesh.vertex_count());
  std::mt19937 rng(3);
  for (Material& m : mesh.materials) m = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng())};
  const float radius = 0.04f * diagonal(mesh);
  Vec3f start, inward;
  bunny_start(start, inward, 0.1f * radius);
  const Vec3f across = inward.unitOrthogonal();

  std::vector<Brush> brushes;
  brushes.push_back(sphere_brush(radius));
  brushes.back().filter = {FilterKind::blend, 0.35f, Falloff::linear};
  brushes.push_back(brushes.back());
  brushes.back().shape = {BrushShapeKind::cone, 0, 0, 30.0f, 3 * radius};
  brushes.back().filter = {FilterKind::distance, 1.0f, Falloff::proportional};
  brushes.push_back(sphere_brush(radius, Fill::flood, Occlusion::visible));
  brushes.back().channels = {true, true, true};
  brushes.back().source = std::make_shared<SolidColor>(Rgba8{10, 200, 90, 128});
  brushes.push_back(brushes.front());
  brushes.back().shape = {BrushShapeKind::cylinder, 0.5f * radius, 2 * radius, 0, 0};
  brushes.back().filter.kind = FilterKind::over;

  Canvas canvas(mesh, brushes.front());
  std::vector<Mesh> states{mesh};
  for (std::size_t i = 0; i < brushes.size(); ++i) {
    canvas.set_brush(brushes[i]);
    paint_stroke(canvas, stroke(start + across * (0.4f * radius * static_cast<float>(i)), across * (0.7f * radius), 6,
                                inward, inward));
    states.push_back(mesh);
    ASSERT_NE(states[i].colors, states[i + 1].colors) << "stroke " << i << " changed nothing";
  }
  for (std::size_t i = brushes.size(); i-- > 0;) {
    ASSERT_TRUE(canvas.can_undo());
    const ChangeSet& c = canvas.undo();
    EXPECT_FALSE(c.empty());
    EXPECT_EQ(mesh.colors, states[i].colors) << "after undoing stroke " << i;
    EXPECT_EQ(mesh.materials, states[i].materials);
    EXPECT_EQ(mesh.positions, states[i].positions);
  }
  EXPECT_FALSE(canvas.can_undo());
  EXPECT_TRUE(canvas.undo().empty());
  for (std::size_t i = 1; i <= brushes.size(); ++i) {
    ASSERT_TRUE(canvas.can_redo());
    canvas.redo();
    EXPECT_EQ(mesh.colors, states[i].colors) << "after redoing stroke " << i - 1;
    EXPECT_EQ(mesh.materials, states[i].materials);
  }
  // A new stroke after an undo discards the redo branch.
  canvas.undo();
  paint_stroke(canvas, stroke(start, across * radius, 3, inward, inward));
  EXPECT_FALSE(canvas.can_redo());
  canvas.undo();
  EXPECT_EQ(mesh.colors, states[brushes.size() - 1].colors);
}

TEST(Canvas, UndoHistoryStaysWithinItsBudget) {
  const Mesh plane = prepared(scanpaint::test::grid_plane(100, 100, 0.01f));
  const auto one_stroke = [](int i) {
    return stroke({0.1f + 0.15f * static_cast<float>(i), 0.5f, 0.0f}, {0, 0.02f, 0}, 5, {0, 0, -1}, {0, 0, -1});
  };
  std::size_t stroke_bytes = 0;
  {
    Mesh mesh = plane;
    Canvas canvas(mesh, sphere_brush(0.05f));
    paint_stroke(canvas, one_stroke(0));
    stroke_bytes = canvas.history().memory_bytes();
  }
  ASSERT_GT(stroke_bytes, 0u);
  Mesh mesh = plane;
  CanvasOptions options;
  options.undo_budget_bytes = stroke_bytes * 5 / 2;
  Canvas canvas(mesh, sphere_brush(0.05f), options);
  std::vector<std::vector<Rgba8>> states{mesh.colors};
  for (int i = 0; i < 5; ++i) {
    paint_stroke(canvas, one_stroke(i));
    states.push_back(mesh.colors);
    EXPECT_LE(canvas.history().memory_bytes(), options.undo_budget_bytes);
  }
  EXPECT_EQ(canvas.history().undo_depth(), 2u);
  EXPECT_EQ(canvas.history().dropped(), 3u);
  canvas.undo();
  canvas.undo();
  EXPECT_EQ(mesh.colors, states[3]);
  EXPECT_FALSE(canvas.can_undo());
}

TEST(Canvas, RecordedGeometryEditsUndoAndKeepTheIndexCurrent) {
  Mesh mesh = prepared(scanpaint::test::icosphere(4));
  const Mesh original = mesh;
  Canvas canvas(mesh, sphere_brush(0.2f, Fill::volume, Occlusion::none));
  // Pull the northern cap out by 30%, as a displacement brush would, and record it.
  MeshDelta previous = MeshDelta::for_mesh(mesh);
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    if (mesh.positions[v].z() < 0.8f) continue;
    previous.geometry_vertices.push_back(v);
    previous.positions.push_back(mesh.positions[v]);
    previous.normals.push_back(mesh.normals[v]);
    mesh.positions[v] *= 1.3f;
  }
  ASSERT_GT(previous.geometry_vertices.size(), 10u);
  const std::vector<std::uint32_t> moved = previous.geometry_vertices;
  const ChangeSet& edit = canvas.record_edit(std::move(previous));
  EXPECT_TRUE(edit.geometry);
  EXPECT_EQ(std::set<std::uint32_t>(edit.vertices.begin(), edit.vertices.end()),
            std::set<std::uint32_t>(moved.begin(), moved.end()));
  // The index follows the moved vertices: paint where they are now.
  const Vec3f moved_tip = 1.3f * Vec3f(0, 0, 1);
  canvas.paint(BrushPose::pointing(moved_tip, {0, 0, -1}));
  canvas.end_stroke();
  std::size_t near_new = 0;
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
    if ((mesh.positions[v] - moved_tip).norm() < 0.199f) {
      ++near_new;
      EXPECT_EQ(mesh.colors[v], kRed);
    }
  EXPECT_GT(near_new, 3u);
  canvas.undo();
  canvas.undo();
  EXPECT_EQ(mesh.positions, original.positions);
  EXPECT_EQ(mesh.normals, original.normals);
  EXPECT_EQ(mesh.colors, original.colors);
  // ... and follows them back.
  canvas.paint(BrushPose::pointing({0, 0, 1}, {0, 0, -1}));
  canvas.end_stroke();
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
    if ((mesh.positions[v] - Vec3f(0, 0, 1)).norm() < 0.199f) {
      EXPECT_EQ(mesh.colors[v], kRed);
    }

  // Appended vertices and triangles.
  const Mesh before_append = mesh;
  MeshDelta appended = MeshDelta::for_mesh(mesh);
  const auto base = static_cast<std::uint32_t>(mesh.vertex_count());
  for (const Vec3f& p : {Vec3f(2, 0, 0), Vec3f(2, 0.1f, 0), Vec3f(2, 0, 0.1f)}) {
    mesh.positions.push_back(p);
    mesh.normals.push_back({1, 0, 0});
    mesh.colors.push_back(kWhite);
  }
  mesh.triangles.push_back({base, base + 1, base + 2});
  const ChangeSet& grown = canvas.record_edit(std::move(appended));
  EXPECT_TRUE(grown.topology);
  canvas.paint(BrushPose::pointing({2.05f, 0.02f, 0.02f}, {-1, 0, 0}));  // the new triangle is paintable
  canvas.end_stroke();
  EXPECT_EQ(mesh.colors[base], kRed);
  canvas.undo();
  canvas.undo();
  EXPECT_EQ(mesh.positions, before_append.positions);
  EXPECT_EQ(mesh.triangles, before_append.triangles);
  EXPECT_EQ(mesh.colors, before_append.colors);
  canvas.redo();
  EXPECT_EQ(mesh.vertex_count(), before_append.vertex_count() + 3);
  EXPECT_EQ(mesh.triangles.back(), (Triangle{base, base + 1, base + 2}));
}

TEST(Canvas, RejectsBadInput) {
  Mesh mesh = prepared(scanpaint::test::grid_plane(10, 10, 0.1f));
  Brush bad = sphere_brush(-1.0f);
  EXPECT_THROW(Canvas(mesh, bad), InvalidInput);
  Canvas canvas(mesh, sphere_brush(0.2f));
  EXPECT_THROW(canvas.set_brush(bad), InvalidInput);
  EXPECT_EQ(canvas.brush().shape.radius, 0.2f);  // the old brush stays
  Brush no_source = sphere_brush(0.2f);
  no_source.source.reset();
  EXPECT_THROW(canvas.set_brush(no_source), InvalidInput);
  Brush no_channel = sphere_brush(0.2f);
  no_channel.channels = {false, false, false};
  EXPECT_THROW(canvas.set_brush(no_channel), InvalidInput);
  BrushPose nan_pose;
  nan_pose.tip.x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(canvas.paint(nan_pose), InvalidInput);
  BrushPose zero_quaternion;
  zero_quaternion.orientation.coeffs().setZero();
  EXPECT_THROW(canvas.paint(zero_quaternion), InvalidInput);
  Mesh broken = mesh;
  broken.triangles.push_back({0, 1, 999});
  EXPECT_THROW(Canvas(broken, sphere_brush(0.2f)), InvalidInput);
}

TEST(Canvas, VoxelHashFollowsTheBrushSize) {
  Mesh mesh = bunny();
  const float d = diagonal(mesh);
  Canvas canvas(mesh, sphere_brush(0.01f * d));
  const float small = canvas.voxel_size();
  canvas.set_brush(sphere_brush(0.011f * d));
  EXPECT_EQ(canvas.voxel_size(), small);  // small changes keep the index
  canvas.set_brush(sphere_brush(0.2f * d));
  EXPECT_GT(canvas.voxel_size(), 4 * small);
  // Painting is the same whatever voxel size the index has.
  Mesh a = bunny(), b = bunny();
  Vec3f start, inward;
  bunny_start(start, inward, 0.0f);
  const auto poses = stroke(start, inward.unitOrthogonal() * (0.01f * d), 5, inward, inward);
  Canvas ca(a, sphere_brush(0.03f * d));
  paint_stroke(ca, poses);
  Canvas cb(b, sphere_brush(0.05f * d));
  cb.set_brush(sphere_brush(0.03f * d));  // within the hysteresis: keeps the coarser index
  EXPECT_NE(ca.voxel_size(), cb.voxel_size());
  paint_stroke(cb, poses);
  EXPECT_EQ(a.colors, b.colors);
}

}  // namespace
}  // namespace scanpaint::paint
