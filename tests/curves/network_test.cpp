// Curve networks on a grid: four strokes snapped into a square bound one patch; crossings, overshoots,
// loops; patch labels by flood fill checked face by face; CURVES.json round trips and its bad files.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "core/errors.h"
#include "curves/network.h"
#include "curves/network_file.h"
#include "curves/patches.h"
#include "curves/trace.h"
#include "support/test_meshes.h"

namespace scanpaint::curves {
namespace {

using ::testing::HasSubstr;

// A 3 x 3 grid of spacing 0.1 in z = 0: vertex (i, j) is at (0.1 i, 0.1 j).
struct GridScene {
  Mesh mesh = test::grid_plane(30, 30, 0.1f);
  Topology topology = build_topology(mesh);
  spatial::SurfaceQuery query{mesh};
  CurveNetwork network{mesh.vertex_count()};

  static std::uint32_t at(int i, int j) { return static_cast<std::uint32_t>(j * 31 + i); }

  // A stroke from a to b (x, y), sampled every 0.03, just above the surface.
  AddedCurve stroke(Eigen::Vector2f a, Eigen::Vector2f b, float snap = 0.15f) {
    std::vector<Vec3f> samples;
    const int n = std::max(2, static_cast<int>(std::ceil((b - a).norm() / 0.03f)) + 1);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2f p = a + (b - a) * (static_cast<float>(k) / static_cast<float>(n - 1));
      samples.emplace_back(p.x(), p.y(), 0.01f);
    }
    return add(samples, snap);
  }
  AddedCurve add(const std::vector<Vec3f>& samples, float snap) {
    TraceOptions options;
    options.max_distance = 0.05f;
    std::vector<TracedChain> chains = trace_stroke(mesh, topology, query, samples, options);
    EXPECT_EQ(chains.size(), 1u);
    return network.add_curve(std::move(chains.at(0).vertices), mesh, topology.vertex_vertices, snap).value();
  }
  Vec3f centroid(std::size_t f) const {
    const Triangle& t = mesh.triangles[f];
    return (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f;
  }
};

// The square [1, 2]^2 drawn as four strokes whose ends miss the corners a little.
void draw_square(GridScene& s) {
  const AddedCurve a = s.stroke({1.0f, 1.0f}, {2.0f, 1.0f});
  EXPECT_EQ(a.start.target, SnapTarget::none);
  const AddedCurve b = s.stroke({2.0f, 1.06f}, {2.0f, 2.0f});  // starts 0.1 short of a's end
  EXPECT_EQ(b.start.target, SnapTarget::curve_end);
  EXPECT_EQ(b.start.vertex, GridScene::at(20, 10));
  const AddedCurve c = s.stroke({2.04f, 2.0f}, {1.0f, 2.0f});
  EXPECT_EQ(c.start.target, SnapTarget::curve_end);
  const AddedCurve d = s.stroke({1.0f, 2.0f}, {1.0f, 0.9f});  // overshoots a's start by 0.1
  EXPECT_EQ(d.start.target, SnapTarget::curve_end);
  EXPECT_EQ(d.end.target, SnapTarget::curve_end);
  EXPECT_EQ(d.end.vertex, GridScene::at(10, 10));
}

TEST(CurveNetwork, FourStrokesSnapIntoASquareOfFourArcs) {
  GridScene s;
  draw_square(s);
  ASSERT_EQ(s.network.curves().size(), 4u);
  const NetworkGraph g = s.network.graph();
  EXPECT_THAT(g.nodes, ::testing::ElementsAre(GridScene::at(10, 10), GridScene::at(20, 10), GridScene::at(10, 20),
                                              GridScene::at(20, 20)));
  ASSERT_EQ(g.arcs.size(), 4u);
  std::vector<int> degree(4, 0);
  for (const NetworkArc& arc : g.arcs) {
    EXPECT_EQ(arc.vertices.size(), 11u);  // one side: ten edges
    ++degree[arc.from];
    ++degree[arc.to];
  }
  EXPECT_THAT(degree, ::testing::Each(2));
  EXPECT_EQ(s.network.edges().size(), 40u);
}

TEST(CurveNetwork, TheSquareCutsOnePatchInsideAndOneOutside) {
  GridScene s;
  draw_square(s);
  const PatchLabels labels = label_patches(s.mesh, s.topology, s.network);
  ASSERT_EQ(labels.count, 2u);
  const auto inside = [&](std::size_t f) {
    const Vec3f c = s.centroid(f);
    return c.x() > 1 && c.x() < 2 && c.y() > 1 && c.y() < 2;
  };
  std::uint32_t inner = 0;
  for (std::size_t f = 0; f < s.mesh.face_count(); ++f)
    if (inside(f)) inner = labels.face_patch[f];
  for (std::size_t f = 0; f < s.mesh.face_count(); ++f)
    EXPECT_EQ(labels.face_patch[f] == inner, inside(f)) << "face " << f;
  // Labels change exactly across curve edges.
  const std::vector<std::uint64_t> edges = s.network.edges();
  const std::set<std::uint64_t> cut(edges.begin(), edges.end());
  std::map<std::uint64_t, std::vector<std::size_t>> faces_of_edge;
  for (std::size_t f = 0; f < s.mesh.face_count(); ++f)
    for (int k = 0; k < 3; ++k)
      faces_of_edge[edge_key(s.mesh.triangles[f][static_cast<std::size_t>(k)],
                             s.mesh.triangles[f][static_cast<std::size_t>((k + 1) % 3)])]
          .push_back(f);
  for (const auto& [edge, faces] : faces_of_edge)
    if (faces.size() == 2) {
      EXPECT_EQ(labels.face_patch[faces[0]] != labels.face_patch[faces[1]], cut.count(edge) == 1) << edge;
    }

  const NetworkGraph g = s.network.graph();
  const std::vector<PatchBoundary> b = patch_boundaries(s.mesh, s.topology, s.network, g, labels);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_TRUE(b[inner].quadrilateral());
  EXPECT_EQ(b[inner].faces, 200u);
  EXPECT_EQ(b[inner].loop.size(), 40u);
  EXPECT_THAT(b[inner].arcs, ::testing::ElementsAre(0, 1, 2, 3));
  std::vector<std::uint32_t> corners;
  for (const std::size_t c : b[inner].corners) corners.push_back(b[inner].loop[c]);
  EXPECT_THAT(corners, ::testing::UnorderedElementsAre(GridScene::at(10, 10), GridScene::at(20, 10),
                                                       GridScene::at(10, 20), GridScene::at(20, 20)));
  EXPECT_FALSE(b[1 - inner].disk);  // the outside is an annulus
  EXPECT_FALSE(b[1 - inner].quadrilateral());
}

TEST(CurveNetwork, ACrossingSplitsBothCurves) {
  GridScene s;
  s.stroke({1.5f, 0.5f}, {1.5f, 2.5f});
  s.stroke({0.5f, 1.5f}, {2.5f, 1.5f});
  const NetworkGraph g = s.network.graph();
  EXPECT_EQ(g.nodes.size(), 5u);
  EXPECT_EQ(g.arcs.size(), 4u);
  ASSERT_TRUE(g.node_of_vertex.count(GridScene::at(15, 15)));
  const std::uint32_t centre = g.node_of_vertex.at(GridScene::at(15, 15));
  for (const NetworkArc& arc : g.arcs) {
    EXPECT_TRUE(arc.from == centre || arc.to == centre);
    EXPECT_EQ(arc.vertices.size(), 11u);
  }
}

TEST(CurveNetwork, AnOvershootIsCutAtTheCrossingAndAShortfallBridged) {
  GridScene s;
  s.stroke({1.5f, 0.5f}, {1.5f, 2.5f});
  const AddedCurve over = s.stroke({0.5f, 1.5f}, {1.6f, 1.5f});
  EXPECT_EQ(over.end.target, SnapTarget::crossing);
  EXPECT_EQ(s.network.curves().back().vertices.back(), GridScene::at(15, 15));
  const AddedCurve shortfall = s.stroke({2.5f, 1.2f}, {1.6f, 1.2f});
  EXPECT_EQ(shortfall.end.target, SnapTarget::curve_vertex);
  EXPECT_EQ(s.network.curves().back().vertices.back(), GridScene::at(15, 12));
  const NetworkGraph g = s.network.graph();
  EXPECT_EQ(g.nodes.size(), 6u);  // four ends, the crossing, the T
  EXPECT_EQ(g.arcs.size(), 5u);
}

TEST(CurveNetwork, ALoopInOneStrokeClosesOnItsStart) {
  GridScene s;
  std::vector<Vec3f> samples;
  for (int k = 0; k <= 100; ++k) {
    const double a = (2 * std::numbers::pi - 0.25) * k / 100;
    samples.emplace_back(1.5f + 0.6f * static_cast<float>(std::cos(a)), 1.5f + 0.6f * static_cast<float>(std::sin(a)), 0.0f);
  }
  const AddedCurve loop = s.add(samples, 0.2f);
  EXPECT_EQ(loop.end.target, SnapTarget::own_start);
  EXPECT_TRUE(s.network.curves()[0].closed());
  const NetworkGraph g = s.network.graph();
  ASSERT_EQ(g.arcs.size(), 1u);
  EXPECT_EQ(g.arcs[0].from, g.arcs[0].to);
  const PatchLabels labels = label_patches(s.mesh, s.topology, s.network);
  EXPECT_EQ(labels.count, 2u);
  EXPECT_NE(labels.face_patch[0], labels.face_patch[static_cast<std::size_t>(2 * (15 * 30 + 15))]);
  EXPECT_TRUE(s.network.remove_last());
  EXPECT_TRUE(s.network.empty());
  EXPECT_FALSE(s.network.on_curve(s.network.vertex_count() / 2));
  EXPECT_EQ(label_patches(s.mesh, s.topology, s.network).count, 1u);
}

TEST(CurveNetwork, AStrokeSnappedToASinglePointIsDropped) {
  GridScene s;
  s.stroke({1.0f, 1.0f}, {2.0f, 1.0f});
  // Two vertices, both within the snap radius of the same curve end.
  const std::optional<AddedCurve> dot =
      s.network.add_curve({GridScene::at(21, 10), GridScene::at(21, 11)}, s.mesh, s.topology.vertex_vertices, 0.15f);
  EXPECT_FALSE(dot.has_value());
  EXPECT_EQ(s.network.curves().size(), 1u);
  EXPECT_FALSE(s.network.on_curve(GridScene::at(21, 11)));
}

TEST(CurveNetwork, BadChainsAreRefused) {
  GridScene s;
  const Csr& vv = s.topology.vertex_vertices;
  EXPECT_THROW(s.network.add_curve({1}, s.mesh, vv, 0.1f), InvalidInput);
  EXPECT_THROW(s.network.add_curve({1, 5}, s.mesh, vv, 0.1f), InvalidInput);       // no shared edge
  EXPECT_THROW(s.network.add_curve({1, 100000}, s.mesh, vv, 0.1f), InvalidInput);  // out of range
  EXPECT_THROW(s.network.add_curve({1, 2}, s.mesh, vv, std::nanf("")), InvalidInput);
  EXPECT_TRUE(s.network.empty());
}

TEST(CurvesFile, RoundTripKeepsTheCurves) {
  GridScene s;
  draw_square(s);
  const NetworkGraph g = s.network.graph();
  const std::string text = curves_json(s.network, s.mesh, g);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["format"], "scanpaint-curves");
  EXPECT_EQ(j["nodes"].size(), 4u);
  EXPECT_EQ(j["arcs"].size(), 4u);
  EXPECT_NEAR(j["arcs"][0]["length"].get<double>(), 1.0, 1e-5);
  const CurveNetwork back = parse_curves_json(text, "CURVES.json", s.mesh, s.topology);
  ASSERT_EQ(back.curves().size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) EXPECT_EQ(back.curves()[c].vertices, s.network.curves()[c].vertices);
  EXPECT_EQ(back.edges(), s.network.edges());
}

void expect_bad(const GridScene& s, const std::string& text, const std::string& message) {
  try {
    parse_curves_json(text, "bad.json", s.mesh, s.topology);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.json"));
    EXPECT_THAT(e.what(), HasSubstr(message)) << text;
  }
}

TEST(CurvesFile, BadFilesNameTheFileAndThePlace) {
  GridScene s;
  const std::string head = R"({"format": "scanpaint-curves", "version": 1, "mesh": {"vertices": 961, "faces": 1800}, )";
  expect_bad(s, "{\n\"format\": ]\n}", "line 2");
  expect_bad(s, "[1, 2]", "expected a JSON object");
  expect_bad(s, R"({"format": "other", "version": 1})", "not a curve network");
  expect_bad(s, R"({"format": "scanpaint-curves", "version": 2})", "version");
  expect_bad(s, R"({"format": "scanpaint-curves", "version": 1, "mesh": {"vertices": 962, "faces": 1800}, "curves": []})",
             "made for a mesh of 962 vertices");
  expect_bad(s, head + R"("curves": {}})", "curves: expected an array");
  expect_bad(s, head + R"("curves": [{"vertices": [1]}]})", "curves[0].vertices: 1 vertices");
  expect_bad(s, head + R"("curves": [{"vertices": [1, 2]}, {"vertices": [1, 2, -3]}]})", "curves[1].vertices[2]");
  expect_bad(s, head + R"("curves": [{"vertices": [1, 2.5]}]})", "curves[0].vertices[1]: expected a non-negative integer");
  expect_bad(s, head + R"("curves": [{"vertices": [1, 2000]}]})", "vertex 2000 out of range (961 vertices)");
  expect_bad(s, head + R"("curves": [{"vertices": [1, 2, 40]}]})", "curves[0].vertices[2]: vertex 40 shares no mesh edge");
  expect_bad(s, head + R"("curves": [{"points": [1, 2]}]})", "curves[0]: expected an object");
  EXPECT_THROW(read_curves_file("/nonexistent/CURVES.json", s.mesh, s.topology), IoError);
}

}  // namespace
}  // namespace scanpaint::curves
