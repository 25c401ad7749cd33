#pragma once
// A deterministic script of curve-network changes (session/curve_history.h) for the curve tests and the kill
// driver: strokes of one or two chains along mesh edges, undos, redos, and a replace (as after a topology
// change), applied to a Session and to a plain CurveHistory, the model the recovered state is compared with.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "session/curve_history.h"
#include "session/session.h"

namespace scanpaint::session::test {

//! A chain along mesh edges from the first two corners of face `first_face`: each step goes to the next
//! corner of the first face (in index order) that has the chain's end as a corner and whose next corner is
//! not on the chain yet. Made from the triangles alone, independent of the curves module.
inline CurveChain chain_of_faces(const Mesh& mesh, std::uint32_t first_face, std::size_t steps) {
  const Triangle& start = mesh.triangles[first_face % mesh.face_count()];
  CurveChain chain{start[0], start[1]};
  for (std::size_t k = 0; k < steps; ++k) {
    bool moved = false;
    for (const Triangle& t : mesh.triangles) {
      for (int i = 0; i < 3 && !moved; ++i)
        if (t[i] == chain.back() && std::find(chain.begin(), chain.end(), t[(i + 1) % 3]) == chain.end()) {
          chain.push_back(t[(i + 1) % 3]);
          moved = true;
        }
      if (moved) break;
    }
    if (!moved) break;
  }
  return chain;
}

//! Curve operation `op` of the script: a replace at op 11 (and every 40 after), a redo when op % 5 == 4, an
//! undo when op % 3 == 2, else a stroke adding one chain (two for odd ops) of 1 to 4 edges.
inline void curve_op(Session& session, CurveHistory& model, int op) {
  const Mesh& mesh = session.mesh();
  if (op % 40 == 11) {
    std::vector<CurveChain> network = {chain_of_faces(mesh, static_cast<std::uint32_t>(500 + op), 2)};
    model.replace(network);
    session.curves_replace(network);
  } else if (op % 5 == 4) {
    model.redo_stroke();
    session.curves_redo();
  } else if (op % 3 == 2) {
    model.undo_stroke();
    session.curves_undo();
  } else {
    const auto steps = static_cast<std::size_t>(op % 4);
    std::vector<CurveChain> added = {chain_of_faces(mesh, static_cast<std::uint32_t>(37 * op), steps)};
    if (op % 2 == 1) added.push_back(chain_of_faces(mesh, static_cast<std::uint32_t>(91 * op + 5), steps + 1));
    model.stroke(added);
    session.curves_stroke(added);
  }
}

}  // namespace scanpaint::session::test
