// Tracing strokes over known curves: a latitude and a great circle on a sphere, a helix on a cylinder. The
// chain must be connected edge to edge, stay within one edge length of the true curve, and cover it.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "curves/edge_path.h"
#include "curves/trace.h"
#include "support/test_meshes.h"

namespace scanpaint::curves {
namespace {

double longest_edge(const Mesh& mesh) {
  double longest = 0;
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, static_cast<double>((mesh.positions[t[static_cast<std::size_t>(k)]] -
                                                       mesh.positions[t[static_cast<std::size_t>((k + 1) % 3)]]).norm()));
  return longest;
}

void expect_connected(const Topology& topology, const std::vector<std::uint32_t>& chain) {
  ASSERT_GE(chain.size(), 2u);
  for (std::size_t i = 1; i < chain.size(); ++i)
    EXPECT_TRUE(are_neighbours(topology.vertex_vertices, chain[i - 1], chain[i])) << "at " << i;
}

// Distance from p to a curve given densely: brute force over its points.
double distance_to(const std::vector<Vec3d>& curve, const Vec3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vec3d& q : curve) best = std::min(best, (q - p).norm());
  return best;
}

struct Traced {
  Mesh mesh;
  Topology topology;
  std::vector<TracedChain> chains;
};

// Traces `truth` sampled every `stride` points (the stylus samples, at `lift` times the true point: slightly
// above or below the surface).
void trace_truth(Traced& t, const std::vector<Vec3d>& truth, std::size_t stride, double lift, TraceOptions options) {
  t.topology = build_topology(t.mesh);
  const spatial::SurfaceQuery query(t.mesh);
  std::vector<Vec3f> samples;
  for (std::size_t i = 0; i < truth.size(); i += stride) samples.push_back((lift * truth[i]).cast<float>());
  t.chains = trace_stroke(t.mesh, t.topology, query, samples, options);
}

void expect_follows(const Traced& t, const std::vector<Vec3d>& truth) {
  ASSERT_EQ(t.chains.size(), 1u);
  const std::vector<std::uint32_t>& chain = t.chains[0].vertices;
  expect_connected(t.topology, chain);
  const double edge = longest_edge(t.mesh);
  for (const std::uint32_t v : chain)
    EXPECT_LE(distance_to(truth, t.mesh.positions[v].cast<double>()), edge) << "vertex " << v;
  // Covered: every point of the true curve is within one edge of the chain.
  std::vector<Vec3d> chain_points;
  for (const std::uint32_t v : chain) chain_points.push_back(t.mesh.positions[v].cast<double>());
  for (std::size_t i = 0; i < truth.size(); i += 7) EXPECT_LE(distance_to(chain_points, truth[i]), edge) << "at " << i;
}

TEST(Trace, LatitudeOnASphere) {
  Traced t{test::icosphere(4), {}, {}};
  std::vector<Vec3d> truth;
  const double z = std::sin(0.5), r = std::cos(0.5);
  for (int i = 0; i <= 2000; ++i) {
    const double a = 2 * std::numbers::pi * i / 2000;
    truth.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  TraceOptions options;
  options.max_distance = 0.05f;
  trace_truth(t, truth, 20, 1.01, options);
  expect_follows(t, truth);
  // All the way round: the chain comes back to where it started.
  const std::vector<std::uint32_t>& chain = t.chains[0].vertices;
  EXPECT_LE((t.mesh.positions[chain.front()] - t.mesh.positions[chain.back()]).norm(), longest_edge(t.mesh));
  EXPECT_GT(chain_length(t.mesh, chain), 2 * std::numbers::pi * r * 0.95);
}

TEST(Trace, GreatCircleArcFromSamplesBelowTheSurface) {
  Traced t{test::icosphere(4), {}, {}};
  std::vector<Vec3d> truth;
  const Vec3d a = Vec3d(1, 0.2, -0.3).normalized(), b = Vec3d(-0.2, 0.9, 0.5).normalized();
  const Vec3d n = a.cross(b).normalized(), c = n.cross(a);
  for (int i = 0; i <= 1500; ++i) {
    const double angle = 2.5 * i / 1500;  // most of a half circle
    truth.push_back(std::cos(angle) * a + std::sin(angle) * c);
  }
  TraceOptions options;
  options.max_distance = 0.05f;
  trace_truth(t, truth, 50, 0.99, options);  // sparse samples: the corridor keeps the path on the stroke
  expect_follows(t, truth);
}

TEST(Trace, HelixOnACylinder) {
  Traced t{test::closed_cylinder(), {}, {}};
  std::vector<Vec3d> truth;
  for (int i = 0; i <= 4000; ++i) {
    const double s = 4 * std::numbers::pi * i / 4000;
    truth.emplace_back(std::cos(s), std::sin(s), -1.2 + 0.15 * s);
  }
  TraceOptions options;
  options.max_distance = 0.05f;
  t.topology = build_topology(t.mesh);
  const spatial::SurfaceQuery query(t.mesh);
  std::vector<Vec3f> samples;
  for (std::size_t i = 0; i < truth.size(); i += 25)
    samples.push_back(Vec3f(1.01f * static_cast<float>(truth[i].x()), 1.01f * static_cast<float>(truth[i].y()),
                            static_cast<float>(truth[i].z())));
  t.chains = trace_stroke(t.mesh, t.topology, query, samples, options);
  expect_follows(t, truth);
}

TEST(Trace, SamplesOffTheSurfaceEndTheChain) {
  Traced t{test::icosphere(3), {}, {}};
  t.topology = build_topology(t.mesh);
  const spatial::SurfaceQuery query(t.mesh);
  std::vector<Vec3f> samples;
  for (int i = 0; i < 30; ++i) {
    const double a = 0.05 * i;
    const float lift = (i >= 12 && i < 16) ? 1.5f : 1.0f;  // the stylus lifted off for four samples
    samples.push_back(lift * Vec3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f));
  }
  TraceOptions options;
  options.max_distance = 0.1f;
  t.chains = trace_stroke(t.mesh, t.topology, query, samples, options);
  ASSERT_EQ(t.chains.size(), 2u);
  EXPECT_EQ(t.chains[0].first_sample, 0u);
  EXPECT_EQ(t.chains[0].last_sample, 11u);
  EXPECT_EQ(t.chains[1].first_sample, 16u);
  EXPECT_EQ(t.chains[1].last_sample, 29u);
  for (const TracedChain& c : t.chains) expect_connected(t.topology, c.vertices);
}

TEST(Trace, AWobbleBackOverThePathLeavesNoLoop) {
  Traced t{test::grid_plane(20, 20, 0.1f), {}, {}};
  t.topology = build_topology(t.mesh);
  const spatial::SurfaceQuery query(t.mesh);
  // Along y = 1 from x = 0.2 to 1.8, stepping back 0.2 once halfway.
  std::vector<Vec3f> samples;
  for (float x = 0.2f; x < 1.01f; x += 0.1f) samples.emplace_back(x, 1.0f, 0.01f);
  samples.emplace_back(0.8f, 1.0f, 0.01f);
  for (float x = 0.9f; x < 1.81f; x += 0.1f) samples.emplace_back(x, 1.0f, 0.01f);
  TraceOptions options;
  options.max_distance = 0.05f;
  t.chains = trace_stroke(t.mesh, t.topology, query, samples, options);
  ASSERT_EQ(t.chains.size(), 1u);
  const std::vector<std::uint32_t>& chain = t.chains[0].vertices;
  EXPECT_EQ(chain.size(), 17u);  // x = 0.2 .. 1.8, each vertex once
  EXPECT_NEAR(chain_length(t.mesh, chain), 1.6, 1e-5);
}

TEST(Trace, BadInputIsRefused) {
  const Mesh mesh = test::icosphere(1);
  const Topology topology = build_topology(mesh);
  const spatial::SurfaceQuery query(mesh);
  const std::vector<Vec3f> samples{Vec3f(1, 0, 0), Vec3f(std::nanf(""), 0, 0)};
  TraceOptions options;
  EXPECT_THROW(trace_stroke(mesh, topology, query, samples, options), InvalidInput);  // no tolerance
  options.max_distance = 0.1f;
  EXPECT_THROW(trace_stroke(mesh, topology, query, samples, options), InvalidInput);  // NaN sample
  options.corridor = -1;
  EXPECT_THROW(trace_stroke(mesh, topology, query, std::span(samples).first(1), options), InvalidInput);
}

TEST(EdgePath, ShortestPathOnAGridIsTheStraightRow) {
  const Mesh mesh = test::grid_plane(10, 10, 1.0f);
  const Topology topology = build_topology(mesh);
  EdgePathFinder finder(mesh, topology.vertex_vertices);
  const std::vector<std::uint32_t> path = finder.path(0, 10);
  ASSERT_EQ(path.size(), 11u);
  for (std::uint32_t i = 0; i <= 10; ++i) EXPECT_EQ(path[i], i);
  // Across the diagonals: length 10 sqrt(2) from corner to corner.
  EXPECT_NEAR(chain_length(mesh, finder.path(0, 120)), 10 * std::sqrt(2.0), 1e-4);
  // A barrier (allowed) forces a detour; a length bound refuses it.
  const auto off_row = [](std::uint32_t v) { return v / 11 != 0 || v == 0 || v == 10; };
  EXPECT_GT(chain_length(mesh, finder.path(0, 10, off_row)), 10.5);
  EXPECT_TRUE(finder.path(0, 10, off_row, 10.2).empty());
  EXPECT_THROW(finder.path(0, 1000), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::curves
