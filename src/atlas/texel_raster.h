#pragma once
// Which texel centres each triangle covers in UV space, with barycentrics: the rasterizer that baking (and
// the atlas tests' overlap count) use. Texel (x, row) of a width x height image has its centre at
// u = (x + 0.5) / width, v = 1 - (row + 0.5) / height (core/mesh.h: row 0 at the top, v up).

#include <cstdint>
#include <functional>

#include "core/mesh.h"

namespace scanpaint::atlas {

//! One covered texel: the face, its column and row, and the barycentric weights of the face's three
//! corners at the texel centre (each in [0, 1], summing to 1).
struct TexelHit {
  std::uint32_t face = 0;
  int x = 0;
  int row = 0;
  float weight[3] = {0, 0, 0};
};

//! Calls visit for every texel centre of a width x height image inside a face's UV triangle, face by face
//! in increasing order, for the faces with face_filter(f) true (all faces when face_filter is empty).
//! Positions are snapped to 1/256 of a texel and edges follow the top-left rule in exact integer
//! arithmetic, so a texel centre on an edge that two faces share belongs to exactly one of them: the faces of
//! a chart with no overlaps cover each texel at most once. Clockwise (mirrored) UV triangles are covered like
//! counter-clockwise ones; triangles of zero UV area cover nothing. Throws InvalidInput when the mesh has no
//! UVs or the size is not positive.
void for_each_texel(const Mesh& mesh, int width, int height, const std::function<void(const TexelHit&)>& visit,
                    const std::function<bool(std::uint32_t)>& face_filter = {});

//! Texture coordinates of the centre of texel (x, row).
inline Vec2f texel_centre_uv(int x, int row, int width, int height) {
  return {(static_cast<float>(x) + 0.5f) / static_cast<float>(width),
          1.0f - (static_cast<float>(row) + 0.5f) / static_cast<float>(height)};
}

}  // namespace scanpaint::atlas
