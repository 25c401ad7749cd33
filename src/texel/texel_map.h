#pragma once
// Texel rasterization (issue 15): which surface point every texel of a mesh's textures shows.
//
// build_texel_map() rasterizes each face's texture coordinates (Mesh::uvs / uv_triangles) into the image of
// its texture (Mesh::face_texture). A texel is `covered` when its centre lies in a face's UV triangle
// (inclusive of the edges; where UV triangles overlap the lowest face index wins); it then knows that face,
// the barycentrics of its centre and the surface point and normal they interpolate. A texel whose centre is
// outside every UV triangle but within `gutter` texels of one is a `gutter` texel (conservative coverage): it
// gets the point of its nearest UV triangle (the closest point of the triangle in texture space, mapped to
// the surface), and names its nearest covered texel (the `source` that gutter dilation copies, so that
// bilinear filtering and mipmaps never blend in texels outside the charts).
//
// Coordinates: texel (x, y) is column x and row y of Texture::texels (row 0 at the top); its centre is
// u = (x + 0.5) / width, v = 1 - (y + 0.5) / height (Mesh's v-up convention).
//
// Texels are kept in tiles of kTileSize² (only tiles holding a covered or gutter texel are stored), dense
// within a tile. A bounding-volume hierarchy over blocks of kBlockSize² texels (the boxes of their surface
// points) answers "which texels may be inside this box" in time that follows the texels near the box, not
// the texture size. The map is read-only once built and refers to nothing: it stays valid while the mesh's
// positions, normals, triangles and UVs stay as they were.
//
// Memory: 26 bytes per texel of a stored tile (face 4, barycentrics 8, point 12, kind 1, own 1), 8 per gutter
// texel (its source), plus about 60 bytes per 8×8 block for the index (memory_bytes()).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/mesh.h"

namespace scanpaint::texel {

inline constexpr int kTileSize = 32;
inline constexpr int kTileTexels = kTileSize * kTileSize;
inline constexpr int kBlockSize = 8;
inline constexpr std::uint32_t kNoFace = std::numeric_limits<std::uint32_t>::max();
inline constexpr std::uint32_t kNoTexel = std::numeric_limits<std::uint32_t>::max();

enum class TexelKind : std::uint8_t { empty = 0, covered = 1, gutter = 2 };

struct TexelMapOptions {
  //! Width of the gutter around each chart, texels (0..kTileSize - 2; 0: no gutter texels).
  int gutter = 4;
};

//! kTileSize² texels of one texture; texel (x0 + c, y0 + r) is entry r * kTileSize + c of each array (rows
//! and columns past the texture's edge, in the last tiles of a row or column, stay empty).
struct TexelTile {
  std::uint32_t texture = 0;
  int x0 = 0, y0 = 0;
  //! The face whose point the texel shows, kNoFace for an empty texel.
  std::vector<std::uint32_t> face;
  //! (w1, w2): the point is (1 - w1 - w2) corner 0 + w1 corner 1 + w2 corner 2 of face.
  std::vector<Vec2f> barycentric;
  std::vector<Vec3f> point;
  std::vector<TexelKind> kind;
  //! 1 for the texels painted by their own point: covered texels and gutter texels without a source.
  std::vector<std::uint8_t> own;
  //! Gutter texels: entry index in this tile and their nearest covered texel in the same texture, as
  //! y * width + x (kNoTexel when no covered texel lies within the gutter's reach: a UV triangle too small to
  //! cover any texel centre; such a texel is painted by its own point).
  struct GutterSource {
    std::uint16_t entry;
    std::uint32_t source;
  };
  std::vector<GutterSource> gutter_sources;
  std::uint32_t covered = 0, gutter = 0;
  //! Of the points of the texels painted by their own point (covered, and gutter texels without a source).
  Aabb bounds;
};

//! A block of kBlockSize² texels of a tile, with the box of the points of its texels painted by their own
//! point; what the index holds.
struct TexelBlock {
  std::uint32_t tile;
  std::uint16_t first_entry;  //!< entry of its top-left texel in the tile
  Aabb bounds;
};

class TexelMap {
 public:
  std::size_t texture_count() const { return textures_.size(); }
  int width(std::size_t texture) const { return textures_[texture].width; }
  int height(std::size_t texture) const { return textures_[texture].height; }
  //! Tiles per row of a texture.
  int tiles_x(std::size_t texture) const { return textures_[texture].tiles_x; }
  int tiles_y(std::size_t texture) const { return textures_[texture].tiles_y; }
  int gutter() const { return gutter_; }

  const std::vector<TexelTile>& tiles() const { return tiles_; }
  const std::vector<TexelBlock>& blocks() const { return blocks_; }
  //! The stored tile at tile column tx, row ty of a texture, or nullptr when none of its texels is covered
  //! or in the gutter.
  const TexelTile* tile_at(std::size_t texture, int tx, int ty) const;
  //! Index into tiles() of that tile, or kNoTexel.
  std::uint32_t tile_index(std::size_t texture, int tx, int ty) const;
  //! The kind of texel (x, y) of a texture (empty outside the image).
  TexelKind kind(std::size_t texture, int x, int y) const;

  //! Calls fn(block index) for every block whose box meets `box` (each once, in no particular order).
  template <class Fn>
  void for_each_block(const Aabb& box, Fn&& fn) const;

  std::size_t covered_texels() const { return covered_; }
  std::size_t gutter_texels() const { return gutter_count_; }
  std::size_t memory_bytes() const;

 private:
  friend TexelMap build_texel_map(const Mesh&, const TexelMapOptions&);
  struct TextureInfo {
    int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
    std::uint32_t first_slot = 0;  // into tile_slots_
  };
  struct Node {
    Aabb bounds;
    std::uint32_t first;  // leaf: first block; inner: left child (right = first + 1)
    std::uint32_t count;  // leaf: block count; 0 for an inner node
  };
  void build_index();

  std::vector<TextureInfo> textures_;
  std::vector<std::uint32_t> tile_slots_;  // per texture, tiles_y * tiles_x tile indices or kNoTexel
  std::vector<TexelTile> tiles_;
  std::vector<TexelBlock> blocks_;
  std::vector<Node> nodes_;
  int gutter_ = 0;
  std::size_t covered_ = 0, gutter_count_ = 0;
};

//! Rasterizes every face's UVs into its texture's image (texels outside the image are not kept: UVs outside
//! [0, 1] do not wrap). Faces with a degenerate UV triangle (zero area) cover nothing and give no gutter
//! texel. Runs in parallel (TBB); the result does not depend on the thread count. Throws InvalidInput when the mesh has no UVs or no textures, a texture has no
//! texels, the mesh is invalid (Mesh::validate), or the gutter is out of range. The mesh needs vertex normals
//! only for texel_normal().
TexelMap build_texel_map(const Mesh& mesh, const TexelMapOptions& options = {});

//! The interpolated (not normalized) vertex normal at barycentrics (w1, w2) of face f: exactly the vertex's
//! normal at a corner. mesh.normals must be present.
inline Vec3f interpolated_normal(const Mesh& mesh, std::uint32_t f, const Vec2f& w) {
  const Triangle& t = mesh.triangles[f];
  return (1.0f - w[0] - w[1]) * mesh.normals[t[0]] + w[0] * mesh.normals[t[1]] + w[1] * mesh.normals[t[2]];
}
//! The surface point at barycentrics (w1, w2) of face f (what TexelTile::point holds).
inline Vec3f interpolated_point(const Mesh& mesh, std::uint32_t f, const Vec2f& w) {
  const Triangle& t = mesh.triangles[f];
  return (1.0f - w[0] - w[1]) * mesh.positions[t[0]] + w[0] * mesh.positions[t[1]] + w[1] * mesh.positions[t[2]];
}

template <class Fn>
void TexelMap::for_each_block(const Aabb& box, Fn&& fn) const {
  if (nodes_.empty()) return;
  const auto meets = [&](const Aabb& b) {
    return !((b.min.array() > box.max.array()).any() || (b.max.array() < box.min.array()).any());
  };
  std::uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (!meets(n.bounds)) continue;
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i)
        if (meets(blocks_[i].bounds)) fn(i);
    } else {
      stack[top++] = n.first;
      stack[top++] = n.first + 1;
    }
  }
}

}  // namespace scanpaint::texel
