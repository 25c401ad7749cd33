#pragma once
// Automatic UV atlases for meshes that have none (scans without a texture): the faces cut into planar-ish
// disc-shaped charts (atlas/charts.h), each flattened conformally (atlas/flatten.h, LSCM), charts with
// flipped triangles or a self-crossing boundary split and flattened again, then packed into one texture at
// a chosen texel size with gutters (atlas/pack.h).

#include <cstdint>
#include <vector>

#include "atlas/charts.h"
#include "core/mesh.h"
#include "core/progress.h"

namespace scanpaint::atlas {

struct AtlasOptions {
  //! Mesh units per texel edge: a square of surface 1 x 1 gets 1 / texel_size^2 texels. Required (> 0).
  double texel_size = 0;
  //! Empty texels kept between charts and along the texture's edges (room to dilate the paint into).
  int gutter = 2;
  SegmentOptions segment;
  //! The largest texture side allowed; a texel size needing more is refused before any work.
  int max_texture_size = 16384;
  const Progress* progress = nullptr;
};

struct ChartReport {
  std::uint32_t faces = 0;
  double area = 0;        //!< surface area, mesh units squared
  double l2_stretch = 1;  //!< Sander's L2 stretch (1 is an isometry)
  double linf_stretch = 1;
};

struct Atlas {
  //! Chart index of each face.
  std::vector<std::uint32_t> face_chart;
  //! Texture coordinates in [0, 1] (v up) and the corners' indices into them, as Mesh::uvs / uv_triangles.
  std::vector<Vec2f> uvs;
  std::vector<Triangle> uv_triangles;
  std::vector<ChartReport> charts;
  //! Texture size in texels for the chosen texel size.
  int width = 0;
  int height = 0;
  //! Sander's L2 stretch of the whole atlas (all charts share one texel size) and the worst triangle's
  //! L-infinity stretch.
  double l2_stretch = 1;
  double linf_stretch = 1;
  //! Texels covered by charts (their UV area) over width x height.
  double area_fraction = 0;
  //! Charts split because they were not discs, had flipped triangles, or crossed their own boundary.
  std::size_t splits_not_disc = 0;
  std::size_t splits_flipped = 0;
  std::size_t splits_crossing = 0;
  //! Charts whose sparse solve failed and that were projected onto their plane (flip-checked all the same).
  std::size_t projected_charts = 0;
};

//! Builds an atlas for the mesh (its own UVs, if any, are ignored). Throws InvalidInput when the mesh has no
//! faces, fails Mesh::validate, the texel size is not positive and finite, or the texture would exceed
//! max_texture_size on a side.
Atlas compute_atlas(const Mesh& mesh, const AtlasOptions& options);

//! Gives the mesh the atlas's UVs (mesh.uvs, mesh.uv_triangles) and drops its textures and face_textures,
//! which mapped the old UVs. Vertices are unchanged.
void apply_atlas(Mesh& mesh, const Atlas& atlas);

}  // namespace scanpaint::atlas
