#pragma once
// The painter's curve network as the project and the journal keep it: the curves (chains of mesh vertex
// indices, each sharing a mesh edge with the next, as curves/network.h makes them) in the order they were
// added, and the undo and redo steps of the curve tool, one step per stroke (the curves that stroke added).
// Plain data, so that the session does not need the curves module; the painter's curves::CurveTool is
// rebuilt from it after recovery.
//
// Journal records of curves (journal.h, type 6) are self-contained, so that replay needs no history from
// before the last save: a stroke lists the curves it added, an undo how many curves it removed from the end,
// a redo the curves it put back, a replace the whole network (after a topology change rethreaded it).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::session {

class ByteReader;
class ByteWriter;

using CurveChain = std::vector<std::uint32_t>;

//! What one journal record of curves did.
enum class CurveOp : std::uint8_t { stroke = 1, undo = 2, redo = 3, replace = 4 };

struct CurveHistory {
  std::vector<CurveChain> curves;
  //! One entry per stroke: the curves it added, as stored, in order.
  std::vector<std::vector<CurveChain>> undo, redo;

  //! A stroke added `added` (not empty): appended, one undo step, the redo steps dropped.
  void stroke(std::vector<CurveChain> added);
  //! Removes the last stroke's curves; false (nothing changes) when there is no undo step.
  bool undo_stroke();
  bool redo_stroke();
  //! The network is replaced (a topology change rethreaded it); undo and redo start afresh.
  void replace(std::vector<CurveChain> curves);
  friend bool operator==(const CurveHistory&, const CurveHistory&) = default;
};

//! Throws InvalidInput unless every chain has at least two vertices, each below the mesh's vertex count,
//! each sharing an edge of the mesh's triangles with the next (naming the curve and vertex).
void validate_curves(std::span<const CurveChain> curves, const Mesh& mesh);

//! u32 count, then per chain u32 n and n u32 vertices.
void encode_curve_chains(std::span<const CurveChain> curves, ByteWriter& out);
//! Reads what encode_curve_chains wrote, each vertex below vertex_count; throws IoError naming the byte
//! (counts are checked against the bytes left before anything is allocated).
std::vector<CurveChain> decode_curve_chains(ByteReader& in, std::size_t vertex_count);

}  // namespace scanpaint::session
