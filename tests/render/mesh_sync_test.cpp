#include "render/mesh_sync.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "render/null_renderer.h"
#include "support/test_meshes.h"

namespace scanpaint::render {
namespace {

// Brute force: the ranges cover every given vertex, are sorted and disjoint, and any uncovered run between
// two consecutive ranges is longer than max_gap.
void expect_valid_cover(const std::vector<std::uint32_t>& given, const std::vector<VertexRange>& ranges,
                        std::uint32_t max_gap) {
  std::set<std::uint32_t> covered;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    ASSERT_GT(ranges[i].count, 0u);
    if (i > 0) {
      const std::uint32_t prev_end = ranges[i - 1].first + ranges[i - 1].count;
      ASSERT_GT(ranges[i].first, prev_end + max_gap) << "ranges " << i - 1 << " and " << i << " should be merged";
    }
    for (std::uint32_t v = ranges[i].first; v < ranges[i].first + ranges[i].count; ++v) covered.insert(v);
  }
  const std::set<std::uint32_t> wanted(given.begin(), given.end());
  for (const std::uint32_t v : wanted) EXPECT_TRUE(covered.count(v)) << v;
  // Every range starts and ends on a given vertex (nothing extra at the edges).
  for (const VertexRange& r : ranges) {
    EXPECT_TRUE(wanted.count(r.first));
    EXPECT_TRUE(wanted.count(r.first + r.count - 1));
  }
}

TEST(CoalesceRanges, ExactCoverWithoutGaps) {
  std::vector<std::uint32_t> v = {9, 3, 4, 5, 5, 20, 10, 3};
  const auto ranges = coalesce_ranges(v, 0);
  ASSERT_EQ(ranges.size(), 3u);
  EXPECT_EQ(ranges[0], (VertexRange{3, 3}));
  EXPECT_EQ(ranges[1], (VertexRange{9, 2}));
  EXPECT_EQ(ranges[2], (VertexRange{20, 1}));
  EXPECT_EQ(v, (std::vector<std::uint32_t>{3, 4, 5, 9, 10, 20}));
}

TEST(CoalesceRanges, SmallGapsMerge) {
  std::vector<std::uint32_t> v = {0, 2, 5, 100};
  const auto ranges = coalesce_ranges(v, 2);
  ASSERT_EQ(ranges.size(), 2u);
  EXPECT_EQ(ranges[0], (VertexRange{0, 6}));
  EXPECT_EQ(ranges[1], (VertexRange{100, 1}));
}

TEST(CoalesceRanges, RandomSetsAgainstBruteForce) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const std::uint32_t max_gap = trial % 5;
    std::uniform_int_distribution<std::uint32_t> pick(0, 300);
    std::vector<std::uint32_t> given(1 + trial % 60);
    for (auto& x : given) x = pick(rng);
    std::vector<std::uint32_t> work = given;
    const auto ranges = coalesce_ranges(work, max_gap);
    expect_valid_cover(given, ranges, max_gap);
  }
  std::vector<std::uint32_t> empty;
  EXPECT_TRUE(coalesce_ranges(empty, 3).empty());
  std::vector<std::uint32_t> top = {0xFFFFFFFFu, 0xFFFFFFFEu};
  EXPECT_EQ(coalesce_ranges(top, 0), (std::vector<VertexRange>{{0xFFFFFFFEu, 2}}));
}

TEST(MeshSync, FirstFlushSendsTheWholeMesh) {
  Mesh mesh = test::icosphere(2);
  NullRenderer renderer;
  MeshSync sync;
  EXPECT_TRUE(sync.pending());
  const FrameUpload up = sync.flush(renderer, mesh);
  EXPECT_TRUE(up.full);
  EXPECT_EQ(up.bytes, mesh.vertex_count() * (12 + 12 + 4 + 2) + mesh.face_count() * 12);
  EXPECT_EQ(renderer.counters().full_uploads, 1u);
  EXPECT_FALSE(sync.pending());
  // Nothing changed: nothing is sent.
  EXPECT_EQ(sync.flush(renderer, mesh).bytes, 0u);
  EXPECT_TRUE(renderer.range_uploads().empty());
}

TEST(MeshSync, SamplesOfAFrameCoalesceIntoOneUpload) {
  Mesh mesh = test::icosphere(3);
  NullRenderer renderer;
  MeshSync sync(0);
  sync.flush(renderer, mesh);
  // Three samples touching overlapping vertex sets, in one frame.
  const std::vector<std::uint32_t> a = {10, 11, 12, 13}, b = {12, 13, 14}, c = {200, 201};
  sync.mark_vertices(a, attribute::kColors);
  sync.mark_vertices(b, attribute::kColors);
  sync.mark_vertices(c, attribute::kColors | attribute::kMaterials);
  const FrameUpload up = sync.flush(renderer, mesh);
  EXPECT_FALSE(up.full);
  EXPECT_EQ(up.vertices_touched, 7u);
  EXPECT_EQ(up.ranges, 2u);
  ASSERT_EQ(renderer.range_uploads().size(), 1u) << "one upload per frame, not per sample";
  EXPECT_EQ(renderer.range_uploads()[0].ranges, (std::vector<VertexRange>{{10, 5}, {200, 2}}));
  EXPECT_EQ(up.bytes, 7u * (kColorBytes + kMaterialBytes));
}

TEST(MeshSync, BytesFollowTouchedVerticesNotMeshSize) {
  // The same brush footprint (the vertices near one point) on a small and a 16x larger mesh.
  for (const int level : {3, 5}) {
    Mesh mesh = test::icosphere(level);
    NullRenderer renderer;
    MeshSync sync(0);
    sync.flush(renderer, mesh);
    std::vector<std::uint32_t> touched;
    const Vec3f centre = Vec3f(1, 1, 1).normalized();
    const float radius = 0.2f;
    for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v)
      if ((mesh.positions[v] - centre).norm() < radius) touched.push_back(v);
    sync.mark_vertices(touched, attribute::kColors);
    const FrameUpload up = sync.flush(renderer, mesh);
    EXPECT_EQ(up.bytes, touched.size() * kColorBytes) << "level " << level;
    EXPECT_LT(up.bytes, mesh.vertex_count() * kColorBytes / 10);
  }
}

TEST(MeshSync, TopologyChangeSendsEverythingAgain) {
  Mesh mesh = test::icosphere(1);
  NullRenderer renderer;
  MeshSync sync;
  sync.flush(renderer, mesh);
  const std::vector<std::uint32_t> some = {1, 2};
  sync.mark_vertices(some, attribute::kColors);
  mesh = test::icosphere(2);
  sync.mark_all();
  const FrameUpload up = sync.flush(renderer, mesh);
  EXPECT_TRUE(up.full);
  EXPECT_EQ(renderer.uploaded_vertex_count(), mesh.vertex_count());
  EXPECT_TRUE(renderer.range_uploads().empty());
}

TEST(MeshSync, VerticesBeyondTheMeshAreDropped) {
  Mesh mesh = test::tetrahedron();
  NullRenderer renderer;
  MeshSync sync(0);
  sync.flush(renderer, mesh);
  const std::vector<std::uint32_t> some = {1, 99};
  sync.mark_vertices(some, attribute::kColors);
  const FrameUpload up = sync.flush(renderer, mesh);
  EXPECT_EQ(up.vertices_touched, 1u);
  EXPECT_EQ(up.bytes, kColorBytes);
}

}  // namespace
}  // namespace scanpaint::render
