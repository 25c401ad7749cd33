#pragma once
// PAIRS.csv: correspondence pairs for Horn's method. A header line, then one pair per line in one of two
// forms, chosen by the header:
//
//   vertex,tx,ty,tz          a mesh vertex index and the tracker point the stylus touched there
//   mx,my,mz,tx,ty,tz        a mesh point and the tracker point
//
// Blank lines and lines starting with '#' are ignored; fields may carry spaces around them.

#include <filesystem>
#include <string_view>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::registration {

struct CorrespondencePair {
  Vec3d mesh = Vec3d::Zero();
  Vec3d tracker = Vec3d::Zero();
};

//! Throws IoError naming the file and line: unreadable file, missing or unknown header, a wrong field count,
//! a malformed or non-finite number, a vertex index out of range for `mesh`.
std::vector<CorrespondencePair> read_pairs_csv(const std::filesystem::path& path, const Mesh& mesh);
//! As read_pairs_csv, from text; `name` is used in messages only.
std::vector<CorrespondencePair> parse_pairs_csv(std::string_view text, const Mesh& mesh,
                                                const std::filesystem::path& name);

}  // namespace scanpaint::registration
