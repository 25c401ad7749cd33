#include "curves/network.h"

#include <string>

#include "core/errors.h"
#include "curves/edge_path.h"

namespace scanpaint::curves {

std::vector<std::vector<std::uint32_t>> rethread_chains(const std::vector<std::vector<std::uint32_t>>& chains,
                                                        const Mesh& mesh, const Csr& vertex_vertices,
                                                        double max_bridge) {
  if (vertex_vertices.rows() != mesh.vertex_count())
    throw InvalidInput("rethread: topology of " + std::to_string(vertex_vertices.rows()) + " vertices for a mesh of " +
                       std::to_string(mesh.vertex_count()));
  if (!(max_bridge >= 0)) throw InvalidInput("rethread: the longest bridge must not be negative");
  EdgePathFinder finder(mesh, vertex_vertices);
  const std::size_t n = mesh.vertex_count();
  std::vector<std::vector<std::uint32_t>> out;
  for (const std::vector<std::uint32_t>& chain : chains) {
    std::vector<std::uint32_t> piece;
    const auto finish = [&] {
      if (piece.size() >= 2) out.push_back(std::move(piece));
      piece.clear();
    };
    for (const std::uint32_t v : chain) {
      if (v >= n) continue;  // a vertex the mesh no longer has: its neighbours along the chain are joined
      if (piece.empty()) {
        piece.push_back(v);
        continue;
      }
      if (v == piece.back()) continue;
      if (are_neighbours(vertex_vertices, piece.back(), v)) {
        piece.push_back(v);
        continue;
      }
      const std::vector<std::uint32_t> bridge = finder.path(piece.back(), v, nullptr, max_bridge);
      if (bridge.empty()) {
        finish();
        piece.push_back(v);
        continue;
      }
      piece.insert(piece.end(), bridge.begin() + 1, bridge.end());
    }
    finish();
  }
  return out;
}

}  // namespace scanpaint::curves
