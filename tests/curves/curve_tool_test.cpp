// The curve tool as a stroke sink: strokes fed through the live path become curves; undo and redo go stroke
// by stroke and give back exactly the network there was.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/errors.h"
#include "curves/curve_tool.h"
#include "curves/patches.h"
#include "support/test_meshes.h"

namespace scanpaint::curves {
namespace {

struct ToolScene {
  Mesh mesh = test::grid_plane(30, 30, 0.1f);
  Topology topology = build_topology(mesh);
  spatial::SurfaceQuery query{mesh};
  static std::uint32_t at(int i, int j) { return static_cast<std::uint32_t>(j * 31 + i); }
  CurveTool tool{mesh, topology, query, [] {
                   CurveToolOptions o;
                   o.trace.max_distance = 0.05f;
                   o.snap_radius = 0.15f;
                   return o;
                 }()};

  // One stroke through the live path: pressed samples from a to b, then a release far above.
  void stroke(Eigen::Vector2f a, Eigen::Vector2f b) {
    paint::LivePath live;
    const auto sample = [&](Vec3f p, bool pressed) {
      tracking::PoseSample s;
      s.station = 1;
      s.position = p.cast<double>();
      s.pressed = pressed;
      live.feed(s, Similarity{}, tool);
    };
    for (int k = 0; k <= 40; ++k) {
      const Eigen::Vector2f p = a + (b - a) * (static_cast<float>(k) / 40.0f);
      sample(Vec3f(p.x(), p.y(), 0.01f), true);
    }
    sample(Vec3f(b.x(), b.y(), 1.0f), false);
  }
};

std::vector<std::vector<std::uint32_t>> chains(const CurveNetwork& n) {
  std::vector<std::vector<std::uint32_t>> out;
  for (const Curve& c : n.curves()) out.push_back(c.vertices);
  return out;
}

TEST(CurveTool, StrokesBecomeCurvesAndUndoRedoGoStrokeByStroke) {
  ToolScene s;
  s.stroke({1.0f, 1.0f}, {2.0f, 1.0f});
  s.stroke({2.0f, 1.06f}, {2.0f, 2.0f});
  EXPECT_EQ(s.tool.strokes(), 2u);
  ASSERT_EQ(s.tool.network().curves().size(), 2u);
  EXPECT_EQ(s.tool.last_stroke().curves.at(0).start.target, SnapTarget::curve_end);
  EXPECT_TRUE(s.tool.current_stroke().empty());
  const auto two = chains(s.tool.network());
  s.stroke({2.04f, 2.0f}, {1.0f, 2.0f});
  const auto three = chains(s.tool.network());
  ASSERT_EQ(three.size(), 3u);

  EXPECT_TRUE(s.tool.undo());
  EXPECT_EQ(chains(s.tool.network()), two);
  EXPECT_TRUE(s.tool.redo());
  EXPECT_EQ(chains(s.tool.network()), three);
  EXPECT_FALSE(s.tool.redo());
  EXPECT_TRUE(s.tool.undo());
  EXPECT_TRUE(s.tool.undo());
  EXPECT_TRUE(s.tool.undo());
  EXPECT_FALSE(s.tool.undo());
  EXPECT_TRUE(s.tool.network().empty());
  // A new stroke after undo forgets what could have been redone.
  EXPECT_TRUE(s.tool.redo());
  s.stroke({0.5f, 0.5f}, {0.5f, 2.5f});
  EXPECT_FALSE(s.tool.can_redo());
  EXPECT_EQ(s.tool.network().curves().size(), 2u);
}

TEST(CurveTool, AnOutlineInOneStrokeIsCutAtItsCornersIntoAFourSidedPatch) {
  for (const bool cut : {false, true}) {
    ToolScene s;
    CurveToolOptions options;
    options.trace.max_distance = 0.05f;
    options.snap_radius = 0.15f;
    options.corner_angle = cut ? 1.0 : 0.0;  // about 57 degrees
    CurveTool tool(s.mesh, s.topology, s.query, options);
    // Round the square [1, 2]^2 from the middle of its lower side, ending a little short of the start.
    const Eigen::Vector2f path[6] = {{1.5f, 1.0f}, {2.0f, 1.0f}, {2.0f, 2.0f}, {1.0f, 2.0f}, {1.0f, 1.0f}, {1.44f, 1.0f}};
    for (int side = 0; side < 5; ++side)
      for (int k = 0; k < 20; ++k) {
        const Eigen::Vector2f p = path[side] + (path[side + 1] - path[side]) * (static_cast<float>(k) / 20.0f);
        paint::BrushPose pose;
        pose.tip = Vec3f(p.x(), p.y(), 0.01f);
        tool.paint(pose);
      }
    tool.end_stroke();
    const NetworkGraph g = tool.network().graph();
    const PatchLabels labels = label_patches(s.mesh, s.topology, tool.network());
    ASSERT_EQ(labels.count, 2u) << cut;
    const std::vector<PatchBoundary> b = patch_boundaries(s.mesh, s.topology, tool.network(), g, labels);
    const bool quad = b[0].quadrilateral() || b[1].quadrilateral();
    if (!cut) {
      EXPECT_EQ(tool.network().curves().size(), 1u);
      EXPECT_TRUE(tool.network().curves()[0].closed());
      EXPECT_EQ(g.nodes.size(), 1u);
      EXPECT_FALSE(quad);
      continue;
    }
    EXPECT_EQ(tool.network().curves().size(), 4u);
    EXPECT_THAT(g.nodes, ::testing::ElementsAre(ToolScene::at(10, 10), ToolScene::at(20, 10), ToolScene::at(10, 20),
                                                ToolScene::at(20, 20)));
    EXPECT_TRUE(quad);
    // One stroke: one undo takes all four back.
    EXPECT_TRUE(tool.undo());
    EXPECT_TRUE(tool.network().empty());
  }
}

TEST(ChainCorners, AStaircaseAlongMeshEdgesHasNoCornersAnLHasOne) {
  const Mesh mesh = test::grid_plane(30, 30, 0.1f);
  std::vector<std::uint32_t> stairs, ell;
  for (int k = 0; k < 10; ++k) {
    stairs.push_back(ToolScene::at(k, k));
    stairs.push_back(ToolScene::at(k + 1, k));  // every vertex turns by 90 degrees
  }
  EXPECT_TRUE(chain_corners(mesh, stairs, 0.4, 1.0).empty());
  for (int k = 0; k <= 10; ++k) ell.push_back(ToolScene::at(k, 5));
  for (int k = 6; k <= 15; ++k) ell.push_back(ToolScene::at(10, k));
  const std::vector<std::size_t> corners = chain_corners(mesh, ell, 0.4, 1.0);
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_EQ(ell[corners[0]], ToolScene::at(10, 5));
  EXPECT_THROW(chain_corners(mesh, ell, 0.0, 1.0), InvalidInput);
}

TEST(CurveTool, AStrokeOffTheSurfaceAddsNothing) {
  ToolScene s;
  paint::BrushPose pose;
  pose.tip = Vec3f(1, 1, 2);  // far above the grid
  EXPECT_TRUE(s.tool.paint(pose));
  pose.tip = Vec3f(1.5f, 1, 2);
  s.tool.paint(pose);
  pose.tip = Vec3f(std::nanf(""), 0, 0);
  EXPECT_FALSE(s.tool.paint(pose));
  s.tool.end_stroke();
  EXPECT_TRUE(s.tool.network().empty());
  EXPECT_FALSE(s.tool.can_undo());
  EXPECT_EQ(s.tool.last_stroke().samples, 2u);
}

TEST(CurveTool, BadOptionsAndNetworksAreRefused) {
  const Mesh mesh = test::grid_plane(4, 4, 1.0f);
  const Topology topology = build_topology(mesh);
  const spatial::SurfaceQuery query(mesh);
  CurveToolOptions options;
  EXPECT_THROW(CurveTool(mesh, topology, query, options), InvalidInput);  // no surface tolerance
  options.trace.max_distance = 0.1f;
  EXPECT_THROW(CurveTool(mesh, topology, query, options, CurveNetwork(7)), InvalidInput);
  options.snap_radius = -1;
  EXPECT_THROW(CurveTool(mesh, topology, query, options), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::curves
