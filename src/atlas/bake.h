#pragma once
// Baking between the two representations of paint: vertex colours (and lighting coefficients) to a
// texture through the mesh's UVs, and a texture back to vertex colours, so that a project can move between
// vertex paint and texel paint without loss.

#include <vector>

#include "core/mesh.h"

namespace scanpaint::atlas {

struct BakeOptions {
  //! Rings of empty texels around the charts filled from their neighbours (the mean of the covered or
  //! already filled texels among the eight), so that bilinear filtering and mipmaps do not pull in the
  //! background. Texels farther out stay transparent black.
  int dilate = 2;
};

//! A width x height texture in which every texel whose centre lies in a face's UV triangle
//! (atlas/texel_raster.h) gets the barycentric interpolation of that face's vertex colours (rounded), for the
//! faces that use texture texture_index (Mesh::face_texture). Vertices without colours count as white.
//! Throws InvalidInput when the mesh has no UVs or the size is not positive.
Texture bake_vertex_colors(const Mesh& mesh, int width, int height, const BakeOptions& options = {},
                           std::size_t texture_index = 0);

//! The same for the lighting coefficients: red = specular, green = shininess (Material's bytes), blue 0,
//! alpha 255. Vertices without coefficients count as kDefaultMaterial.
Texture bake_vertex_materials(const Mesh& mesh, int width, int height, const BakeOptions& options = {},
                              std::size_t texture_index = 0);

enum class TextureToVertexRule {
  //! The vertex values whose barycentric interpolation best fits the texture in the least-squares sense
  //! over every covered texel (a sparse solve): a texture baked from vertex colours gives them back.
  least_squares,
  //! The texture's average over the vertex's one-ring, each texel weighted by the vertex's barycentric
  //! weight there (its hat function): smooths, does not invert the bake.
  one_ring_average,
};

//! One value per vertex from the mesh's textures (mesh.textures through face_textures). A vertex whose
//! one-ring covers no texel centre (faces smaller than a texel) takes the texture sampled bilinearly at its
//! corners' UVs (averaged over its corners); least_squares leans lightly on that sample everywhere (a ridge of
//! weight 1e-3 against at least one texel's weight) so that it is always well posed. Vertices in no face keep
//! their colour (white when the mesh has none). Throws InvalidInput when the mesh has no UVs or no textures.
std::vector<Rgba8> vertex_colors_from_texture(const Mesh& mesh,
                                              TextureToVertexRule rule = TextureToVertexRule::least_squares);

//! Lighting coefficients from a texture made by bake_vertex_materials (red = specular, green = shininess),
//! mapped by the mesh's UVs (all faces). Vertices in no face keep theirs (kDefaultMaterial when none).
std::vector<Material> vertex_materials_from_texture(const Mesh& mesh, const Texture& materials,
                                                    TextureToVertexRule rule = TextureToVertexRule::least_squares);

//! Moves a texture from one parameterization of a mesh to another (same faces, new UVs): each texel of the
//! target's width x height image whose centre lies in a face of target's UVs gets source's texture sampled
//! bilinearly at the same barycentric point of that face in source's UVs (source.textures through
//! face_textures). For re-atlasing a textured scan. Throws InvalidInput when either mesh has no UVs, source
//! has no texture, or the faces differ.
Texture transfer_texture(const Mesh& source, const Mesh& target, int width, int height,
                         const BakeOptions& options = {});

//! Bilinear sample of the texture at (u, v) (v up, clamped at the edges), per channel in [0, 255].
Eigen::Vector4d sample_bilinear(const Texture& texture, const Vec2f& uv);

}  // namespace scanpaint::atlas
