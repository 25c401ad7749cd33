#pragma once
// The renderer interface. The application and the headless tools talk only to this; GlRenderer draws with
// OpenGL 3.3 core and NullRenderer records what it was asked to do, so that application logic is tested
// with no window and no GL.
//
// The mesh lives in GPU buffers, one per attribute. upload_mesh() sends everything (on load and after a
// topology change); upload_ranges() sends only the given vertex ranges of the given attributes, which is
// how the painter's lazy redraw (paper §4.2) reaches the GPU. Every byte sent is counted in UploadCounters.
//
// Textured meshes (texture coordinates and at least one texture) are drawn textured: the colour shown is the
// texture's (bilinear, wrapping, sampled per pixel) times the vertex colour, Gouraud-lit like untextured
// meshes (the light and the specular term interpolated from the vertices). Vertex colours start white, so
// an unpainted textured mesh shows its texture; vertex paint tints it (as glTF's COLOR_0 multiplies its
// baseColorTexture); texel paint changes the texture itself and reaches the GPU through upload_texels().
// The texture's alpha is not shown. upload_mesh() sends the textures whole.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "render/image.h"

namespace scanpaint::render {

//! Bits naming the per-vertex attribute buffers.
namespace attribute {
inline constexpr std::uint32_t kPositions = 1u << 0;
inline constexpr std::uint32_t kNormals = 1u << 1;
inline constexpr std::uint32_t kColors = 1u << 2;
inline constexpr std::uint32_t kMaterials = 1u << 3;
inline constexpr std::uint32_t kAll = kPositions | kNormals | kColors | kMaterials;
}  // namespace attribute

//! Bytes one vertex occupies in each attribute buffer (float3, float3, RGBA8, two bytes).
inline constexpr std::size_t kPositionBytes = 3 * sizeof(float);
inline constexpr std::size_t kNormalBytes = 3 * sizeof(float);
inline constexpr std::size_t kColorBytes = 4;
inline constexpr std::size_t kMaterialBytes = 2;
inline constexpr std::size_t kIndexBytesPerTriangle = 3 * sizeof(std::uint32_t);

//! Bytes per vertex of the attributes named by the bits in `attributes`.
std::size_t vertex_bytes(std::uint32_t attributes);

//! Vertices [first, first + count).
struct VertexRange {
  std::uint32_t first = 0;
  std::uint32_t count = 0;
  friend bool operator==(const VertexRange&, const VertexRange&) = default;
};

//! Texels [x, x + width) × [y, y + height) of a texture, row 0 at the top as in core's Texture (the same
//! fields as texel::DirtyRect, without its texture index).
struct TexelRect {
  int x = 0, y = 0, width = 0, height = 0;
  friend bool operator==(const TexelRect&, const TexelRect&) = default;
};

//! Bytes a GPU vertex of a textured mesh holds besides the attributes: its UV (two floats).
inline constexpr std::size_t kUvBytes = 2 * sizeof(float);

//! An unlit coloured vertex of the overlay (brush volume, stylus, sensor crosses, registration pairs).
struct OverlayVertex {
  Vec3f position;
  Rgba8 color;
};

//! Geometry drawn over the mesh each frame, in mesh coordinates. Small, so it is sent whole every frame.
struct Overlay {
  //! Pairs of vertices, one segment each; depth-tested.
  std::vector<OverlayVertex> lines;
  //! Triples of vertices, blended by their alpha and depth-tested without writing depth (the brush volume).
  std::vector<OverlayVertex> triangles;

  void clear() {
    lines.clear();
    triangles.clear();
  }
  bool empty() const { return lines.empty() && triangles.empty(); }
};

//! Everything a frame needs besides the mesh buffers. Matrices are column-major as GL expects; `model`
//! maps mesh coordinates to world coordinates (the display scale), `view` world to eye, `projection` eye to
//! clip. The light is a headlight at the eye.
struct FrameDesc {
  int width = 0;
  int height = 0;
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f projection = Eigen::Matrix4f::Identity();
  Rgba8 background{40, 44, 52, 255};
  bool draw_mesh = true;
  //! The triangle edges drawn over the shaded mesh.
  bool wireframe = false;
  Rgba8 wireframe_color{20, 20, 20, 255};
  //! Ambient term added to the diffuse one: colour * (ambient + (1 - ambient) * max(0, n·l)).
  float ambient = 0.25f;
};

//! How a frame was drawn: the whole mesh, or only the triangles touched since the previous frame over that
//! frame's kept colour and depth (render/lazy_redraw.h).
enum class FrameKind : std::uint8_t { full, lazy };

//! Running totals of what was sent to the GPU. The painter reads them around each frame to show bytes
//! uploaded per frame.
struct UploadCounters {
  std::uint64_t mesh_bytes = 0;      //!< vertex attributes (UVs and seam copies included) and indices
  std::uint64_t texture_bytes = 0;   //!< texels, whole textures by upload_mesh() and rectangles by upload_texels()
  std::uint64_t texel_rects = 0;     //!< rectangles sent by upload_texels()
  std::uint64_t overlay_bytes = 0;   //!< overlay vertices
  std::uint64_t full_uploads = 0;    //!< upload_mesh() calls
  std::uint64_t range_uploads = 0;   //!< individual (range, attribute) buffer updates
  std::uint64_t frames = 0;          //!< draw() calls
  std::uint64_t lazy_frames = 0;     //!< draw() calls that redrew only the touched triangles
  std::uint64_t triangles_drawn = 0; //!< mesh triangles drawn (filled) by all draw() calls
  FrameKind last_kind = FrameKind::full;  //!< the last draw()'s kind
  std::uint64_t last_triangles = 0;       //!< and the mesh triangles it drew
};

class Renderer {
 public:
  virtual ~Renderer() = default;

  //! Replaces the GPU copy of the mesh: every attribute and the triangle indices. Attributes the mesh lacks
  //! are sent as defaults (white, kDefaultMaterial, zero normal, which the shader lights as facing the eye).
  virtual void upload_mesh(const Mesh& mesh) = 0;
  //! Sends the named attributes of the vertices in `ranges` (each within the uploaded vertex count, else
  //! InvalidInput). The mesh must have the same vertex count as the one last uploaded.
  virtual void upload_ranges(const Mesh& mesh, std::span<const VertexRange> ranges, std::uint32_t attributes) = 0;
  //! Sends the texels in `rects` of mesh.textures[texture] (texel painting: only the touched tiles), which
  //! upload_mesh() sent before with the same size. Rectangles of no area are skipped. Throws InvalidInput
  //! for a texture the GPU does not hold at that size or a rectangle outside it, and sends nothing then.
  //! The default does nothing: for backends that draw no textures.
  virtual void upload_texels(const Mesh& mesh, std::uint32_t texture, std::span<const TexelRect> rects) {
    (void)mesh;
    (void)texture;
    (void)rects;
  }
  //! Draws the mesh and the overlay into the current target.
  virtual void draw(const FrameDesc& frame, const Overlay& overlay) = 0;
  //! The pixels of the last frame drawn, top row first.
  virtual RgbaImage read_pixels() = 0;

  virtual const UploadCounters& counters() const = 0;
  //! A line describing the backend ("OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe" or "null").
  virtual std::string description() const = 0;
};

}  // namespace scanpaint::render
