// Chains after a topology change (curves/network.h rethread_chains): an edge split by hand puts its midpoint
// into the chains that ran along it; taking the split away again gives the original chains back.
#include <gtest/gtest.h>

#include "core/errors.h"
#include "curves/network.h"
#include "support/test_meshes.h"

namespace scanpaint::curves {
namespace {

// Splits edge (a, b) of `mesh` at its midpoint the plain way: one new vertex, each face on the edge cut in
// two (independent of core/remesh).
std::uint32_t split_by_hand(Mesh& mesh, std::uint32_t a, std::uint32_t b) {
  const auto m = static_cast<std::uint32_t>(mesh.vertex_count());
  mesh.positions.push_back(0.5f * (mesh.positions[a] + mesh.positions[b]));
  const std::size_t faces = mesh.face_count();
  for (std::size_t f = 0; f < faces; ++f) {
    Triangle& t = mesh.triangles[f];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t p = t[i], q = t[(i + 1) % 3], r = t[(i + 2) % 3];
      if ((p == a && q == b) || (p == b && q == a)) {
        t = {p, m, r};
        mesh.triangles.push_back({m, q, r});
        break;
      }
    }
  }
  return m;
}

TEST(Rethread, ASplitEdgeGetsItsMidpointAndUndoingItGivesTheChainBack) {
  const Mesh original = test::grid_plane(6, 6, 0.1f);  // 7 x 7 vertices, row-major
  const auto at = [](std::uint32_t i, std::uint32_t j) { return j * 7 + i; };
  const std::vector<std::vector<std::uint32_t>> chains = {{at(1, 1), at(2, 1), at(3, 1), at(3, 2)},
                                                          {at(0, 5), at(1, 5)}};
  Mesh split = original;
  const std::uint32_t m1 = split_by_hand(split, at(2, 1), at(3, 1));
  const std::uint32_t m2 = split_by_hand(split, at(0, 5), at(1, 5));
  const Topology topology = build_topology(split);
  const auto rethreaded = rethread_chains(chains, split, topology.vertex_vertices, 0.25);
  const std::vector<std::vector<std::uint32_t>> expected = {{at(1, 1), at(2, 1), m1, at(3, 1), at(3, 2)},
                                                            {at(0, 5), m2, at(1, 5)}};
  EXPECT_EQ(rethreaded, expected);
  // Unchanged topology: unchanged chains.
  EXPECT_EQ(rethread_chains(expected, split, topology.vertex_vertices, 0.25), expected);
  // The splits undone (the vertices past the count gone): the original chains.
  const Topology before = build_topology(original);
  EXPECT_EQ(rethread_chains(expected, original, before.vertex_vertices, 0.25), chains);
}

TEST(Rethread, AGapTooLongToBridgeCutsTheChain) {
  const Mesh mesh = test::grid_plane(6, 6, 0.1f);
  const Topology topology = build_topology(mesh);
  const auto at = [](std::uint32_t i, std::uint32_t j) { return j * 7 + i; };
  // 0 -> 1 share an edge; 1 -> 5 do not (0.4 apart); 5 -> 6 do.
  const std::vector<std::vector<std::uint32_t>> chain = {{at(0, 0), at(1, 0), at(5, 0), at(6, 0)}};
  const std::vector<std::vector<std::uint32_t>> cut = {{at(0, 0), at(1, 0)}, {at(5, 0), at(6, 0)}};
  EXPECT_EQ(rethread_chains(chain, mesh, topology.vertex_vertices, 0.2), cut);
  const auto bridged = rethread_chains(chain, mesh, topology.vertex_vertices, 0.45);
  ASSERT_EQ(bridged.size(), 1u);
  EXPECT_EQ(bridged[0].size(), 7u);  // 0..6 along the row: the shortest edge path
  EXPECT_THROW(rethread_chains(chain, mesh, topology.vertex_vertices, -1), InvalidInput);
}

}  // namespace
}  // namespace scanpaint::curves
