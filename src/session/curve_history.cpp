#include "session/curve_history.h"

#include <algorithm>
#include <string>

#include "core/errors.h"
#include "session/binary_io.h"

namespace scanpaint::session {
namespace {

std::uint64_t curve_history_edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t{a} << 32) | b;
}

}  // namespace

void CurveHistory::stroke(std::vector<CurveChain> added) {
  if (added.empty()) return;
  curves.insert(curves.end(), added.begin(), added.end());
  undo.push_back(std::move(added));
  redo.clear();
}

bool CurveHistory::undo_stroke() {
  if (undo.empty() || undo.back().size() > curves.size()) return false;
  curves.resize(curves.size() - undo.back().size());
  redo.push_back(std::move(undo.back()));
  undo.pop_back();
  return true;
}

bool CurveHistory::redo_stroke() {
  if (redo.empty()) return false;
  curves.insert(curves.end(), redo.back().begin(), redo.back().end());
  undo.push_back(std::move(redo.back()));
  redo.pop_back();
  return true;
}

void CurveHistory::replace(std::vector<CurveChain> network) {
  curves = std::move(network);
  undo.clear();
  redo.clear();
}

void validate_curves(std::span<const CurveChain> curves, const Mesh& mesh) {
  if (curves.empty()) return;
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.face_count());
  for (const Triangle& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) edges.push_back(curve_history_edge_key(t[i], t[(i + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const CurveChain& chain = curves[c];
    if (chain.size() < 2)
      throw InvalidInput("curve " + std::to_string(c) + " has " + std::to_string(chain.size()) +
                         " vertices (at least two are needed)");
    for (std::size_t i = 0; i < chain.size(); ++i) {
      if (chain[i] >= mesh.vertex_count())
        throw InvalidInput("curve " + std::to_string(c) + " vertex " + std::to_string(i) + " is " +
                           std::to_string(chain[i]) + ", out of range (" + std::to_string(mesh.vertex_count()) +
                           " vertices)");
      if (i > 0 && !std::binary_search(edges.begin(), edges.end(), curve_history_edge_key(chain[i - 1], chain[i])))
        throw InvalidInput("curve " + std::to_string(c) + " vertices " + std::to_string(i - 1) + " and " +
                           std::to_string(i) + " (" + std::to_string(chain[i - 1]) + ", " + std::to_string(chain[i]) +
                           ") share no mesh edge");
    }
  }
}

void encode_curve_chains(std::span<const CurveChain> curves, ByteWriter& out) {
  out.put<std::uint32_t>(static_cast<std::uint32_t>(curves.size()));
  for (const CurveChain& chain : curves) {
    out.put<std::uint32_t>(static_cast<std::uint32_t>(chain.size()));
    out.put_array(chain);
  }
}

std::vector<CurveChain> decode_curve_chains(ByteReader& in, std::size_t vertex_count) {
  const auto count = in.get<std::uint32_t>("curve count");
  // Each curve takes at least 4 + 2 * 4 bytes.
  if (count > in.remaining() / 12)
    in.fail(std::to_string(count) + " curves do not fit in the " + std::to_string(in.remaining()) + " bytes left");
  std::vector<CurveChain> curves(count);
  for (std::uint32_t c = 0; c < count; ++c) {
    const auto n = in.get<std::uint32_t>("curve vertex count");
    if (n < 2) in.fail("curve " + std::to_string(c) + " has " + std::to_string(n) + " vertices (at least two)");
    in.get_array(n, curves[c], "curve vertices");
    for (std::size_t i = 0; i < curves[c].size(); ++i)
      if (curves[c][i] >= vertex_count)
        in.fail("curve " + std::to_string(c) + " vertex " + std::to_string(i) + " is " + std::to_string(curves[c][i]) +
                ", out of range (" + std::to_string(vertex_count) + " vertices)");
  }
  return curves;
}

}  // namespace scanpaint::session
