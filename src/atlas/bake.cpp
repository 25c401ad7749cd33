#include "atlas/bake.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <functional>

#include "atlas/texel_raster.h"
#include "core/errors.h"

namespace scanpaint::atlas {
namespace {

using Vec4d = Eigen::Vector4d;

std::uint8_t to_byte(double x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x), 0l, 255l)); }

void check_uvs(const Mesh& mesh, const char* what) {
  if (!mesh.has_uvs()) throw InvalidInput(std::string(what) + ": the mesh has no texture coordinates");
  mesh.validate();
}

// Fills up to `rings` rings of uncovered texels around the covered ones with the mean of their covered (or
// already filled) eight neighbours.
void dilate(Texture& texture, std::vector<char>& covered, int rings) {
  const int w = texture.width, h = texture.height;
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<std::pair<std::size_t, Rgba8>> filled;
    for (int row = 0; row < h; ++row)
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(row) * w + x;
        if (covered[i]) continue;
        int sum[4] = {0, 0, 0, 0}, n = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = row + dy;
            if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            const std::size_t j = static_cast<std::size_t>(yy) * w + xx;
            if (!covered[j]) continue;
            const Rgba8& c = texture.texels[j];
            sum[0] += c.r, sum[1] += c.g, sum[2] += c.b, sum[3] += c.a;
            ++n;
          }
        if (n == 0) continue;
        auto mean = [&](int s) { return static_cast<std::uint8_t>((s + n / 2) / n); };
        filled.push_back({i, Rgba8{mean(sum[0]), mean(sum[1]), mean(sum[2]), mean(sum[3])}});
      }
    if (filled.empty()) break;
    for (const auto& [i, c] : filled) {
      texture.texels[i] = c;
      covered[i] = 1;
    }
  }
}

Texture bake(const Mesh& mesh, int width, int height, const BakeOptions& options, std::size_t texture_index,
             const std::function<Vec4d(std::uint32_t)>& value) {
  if (width <= 0 || height <= 0 || static_cast<double>(width) * height > 1.0 * (1u << 30))
    throw InvalidInput("bake: texture size " + std::to_string(width) + " x " + std::to_string(height) +
                       " is out of range");
  Texture texture;
  texture.width = width;
  texture.height = height;
  texture.texels.assign(texture.texel_count(), Rgba8{0, 0, 0, 0});
  std::vector<char> covered(texture.texel_count(), 0);
  std::uint32_t current = ~0u;
  Vec4d corner[3];
  for_each_texel(
      mesh, width, height,
      [&](const TexelHit& hit) {
        if (hit.face != current) {
          current = hit.face;
          for (int k = 0; k < 3; ++k) corner[k] = value(mesh.triangles[hit.face][k]);
        }
        const Vec4d c = hit.weight[0] * corner[0] + hit.weight[1] * corner[1] + hit.weight[2] * corner[2];
        const std::size_t i = static_cast<std::size_t>(hit.row) * width + hit.x;
        texture.texels[i] = {to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), to_byte(c[3])};
        covered[i] = 1;
      },
      [&](std::uint32_t f) { return mesh.face_texture(f) == texture_index; });
  dilate(texture, covered, std::max(0, options.dilate));
  return texture;
}

// Per vertex, the value of the texture(s) by the chosen rule; texture_of(f) is face f's texture or null.
std::vector<Vec4d> fit_vertices(const Mesh& mesh, const std::function<const Texture*(std::uint32_t)>& texture_of,
                                const std::function<Vec4d(const Rgba8&)>& channels, TextureToVertexRule rule) {
  const std::size_t nv = mesh.vertex_count();
  // The bilinear sample at each vertex's corners: the fallback, and the ridge's target.
  std::vector<Vec4d> sample(nv, Vec4d::Zero());
  std::vector<int> corners(nv, 0);
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f) {
    const Texture* t = texture_of(f);
    if (!t) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[f][k];
      const Eigen::Vector4d s = sample_bilinear(*t, mesh.uvs[mesh.uv_triangles[f][k]]);
      sample[v] += channels(Rgba8{to_byte(s[0]), to_byte(s[1]), to_byte(s[2]), to_byte(s[3])});
      ++corners[v];
    }
  }
  for (std::size_t v = 0; v < nv; ++v)
    if (corners[v] > 0) sample[v] /= corners[v];

  // Texel sums per face: sum w_i w_j (least squares) and sum w_i * value.
  std::vector<Vec4d> weighted(nv, Vec4d::Zero());
  std::vector<double> weight(nv, 0.0);
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<const Texture*> textures;
  for (std::uint32_t f = 0; f < mesh.face_count(); ++f)
    if (const Texture* t = texture_of(f); t && std::find(textures.begin(), textures.end(), t) == textures.end())
      textures.push_back(t);
  for (const Texture* texture : textures) {
    std::uint32_t current = ~0u;
    Eigen::Matrix3d local = Eigen::Matrix3d::Zero();
    auto flush = [&] {
      if (current == ~0u) return;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (local(i, j) != 0)
            entries.emplace_back(mesh.triangles[current][i], mesh.triangles[current][j], local(i, j));
      local.setZero();
    };
    for_each_texel(
        mesh, texture->width, texture->height,
        [&](const TexelHit& hit) {
          if (hit.face != current) {
            flush();
            current = hit.face;
          }
          const Vec4d value = channels(texture->texels[static_cast<std::size_t>(hit.row) * texture->width + hit.x]);
          for (int i = 0; i < 3; ++i) {
            const std::uint32_t v = mesh.triangles[hit.face][i];
            weighted[v] += hit.weight[i] * value;
            weight[v] += hit.weight[i];
            if (rule == TextureToVertexRule::least_squares)
              for (int j = 0; j < 3; ++j) local(i, j) += static_cast<double>(hit.weight[i]) * hit.weight[j];
          }
        },
        [&](std::uint32_t f) { return texture_of(f) == texture; });
    flush();
  }

  std::vector<Vec4d> result(nv, Vec4d::Zero());
  if (rule == TextureToVertexRule::one_ring_average) {
    for (std::size_t v = 0; v < nv; ++v) result[v] = weight[v] > 0 ? Vec4d(weighted[v] / weight[v]) : sample[v];
    return result;
  }
  constexpr double kRidge = 1e-3;
  for (std::uint32_t v = 0; v < nv; ++v) entries.emplace_back(v, v, kRidge);
  Eigen::SparseMatrix<double> normal(static_cast<Eigen::Index>(nv), static_cast<Eigen::Index>(nv));
  normal.setFromTriplets(entries.begin(), entries.end());
  entries = {};
  Eigen::MatrixXd rhs(nv, 4);
  for (std::size_t v = 0; v < nv; ++v) rhs.row(static_cast<Eigen::Index>(v)) = (weighted[v] + kRidge * sample[v]).transpose();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  SCANPAINT_CHECK(solver.info() == Eigen::Success, "the texture fit's normal equations did not factor");
  const Eigen::MatrixXd x = solver.solve(rhs);
  for (std::size_t v = 0; v < nv; ++v) result[v] = x.row(static_cast<Eigen::Index>(v)).transpose();
  return result;
}

std::vector<bool> referenced_vertices(const Mesh& mesh) {
  std::vector<bool> used(mesh.vertex_count(), false);
  for (const Triangle& t : mesh.triangles)
    for (const std::uint32_t v : t) used[v] = true;
  return used;
}

}  // namespace

Texture bake_vertex_colors(const Mesh& mesh, int width, int height, const BakeOptions& options,
                           std::size_t texture_index) {
  check_uvs(mesh, "bake vertex colours");
  return bake(mesh, width, height, options, texture_index, [&](std::uint32_t v) {
    const Rgba8 c = mesh.has_colors() ? mesh.colors[v] : kDefaultColor;
    return Vec4d(c.r, c.g, c.b, c.a);
  });
}

Texture bake_vertex_materials(const Mesh& mesh, int width, int height, const BakeOptions& options,
                              std::size_t texture_index) {
  check_uvs(mesh, "bake lighting coefficients");
  return bake(mesh, width, height, options, texture_index, [&](std::uint32_t v) {
    const Material m = mesh.has_materials() ? mesh.materials[v] : kDefaultMaterial;
    return Vec4d(m.specular, m.shininess, 0, 255);
  });
}

std::vector<Rgba8> vertex_colors_from_texture(const Mesh& mesh, TextureToVertexRule rule) {
  check_uvs(mesh, "texture to vertex colours");
  if (!mesh.has_textures()) throw InvalidInput("texture to vertex colours: the mesh has no texture");
  const std::vector<Vec4d> fit = fit_vertices(
      mesh,
      [&](std::uint32_t f) -> const Texture* {
        const Texture& t = mesh.textures[mesh.face_texture(f)];
        return t.width > 0 && t.height > 0 ? &t : nullptr;
      },
      [](const Rgba8& c) { return Vec4d(c.r, c.g, c.b, c.a); }, rule);
  const std::vector<bool> used = referenced_vertices(mesh);
  std::vector<Rgba8> colors(mesh.vertex_count());
  for (std::size_t v = 0; v < colors.size(); ++v)
    colors[v] = used[v] ? Rgba8{to_byte(fit[v][0]), to_byte(fit[v][1]), to_byte(fit[v][2]), to_byte(fit[v][3])}
                        : (mesh.has_colors() ? mesh.colors[v] : kDefaultColor);
  return colors;
}

std::vector<Material> vertex_materials_from_texture(const Mesh& mesh, const Texture& materials,
                                                    TextureToVertexRule rule) {
  check_uvs(mesh, "texture to lighting coefficients");
  if (materials.width <= 0 || materials.height <= 0 || materials.texels.size() != materials.texel_count())
    throw InvalidInput("texture to lighting coefficients: the texture is empty or its size is wrong");
  const std::vector<Vec4d> fit = fit_vertices(
      mesh, [&](std::uint32_t) { return &materials; }, [](const Rgba8& c) { return Vec4d(c.r, c.g, 0, 0); }, rule);
  const std::vector<bool> used = referenced_vertices(mesh);
  std::vector<Material> result(mesh.vertex_count());
  for (std::size_t v = 0; v < result.size(); ++v)
    result[v] = used[v] ? Material{to_byte(fit[v][0]), to_byte(fit[v][1])}
                        : (mesh.has_materials() ? mesh.materials[v] : kDefaultMaterial);
  return result;
}

Texture transfer_texture(const Mesh& source, const Mesh& target, int width, int height, const BakeOptions& options) {
  check_uvs(source, "texture transfer");
  check_uvs(target, "texture transfer");
  if (!source.has_textures()) throw InvalidInput("texture transfer: the source mesh has no texture");
  if (source.triangles != target.triangles) throw InvalidInput("texture transfer: the meshes' faces differ");
  if (width <= 0 || height <= 0 || static_cast<double>(width) * height > 1.0 * (1u << 30))
    throw InvalidInput("texture transfer: texture size " + std::to_string(width) + " x " + std::to_string(height) +
                       " is out of range");
  Texture texture;
  texture.width = width;
  texture.height = height;
  texture.texels.assign(texture.texel_count(), Rgba8{0, 0, 0, 0});
  std::vector<char> covered(texture.texel_count(), 0);
  for_each_texel(target, width, height, [&](const TexelHit& hit) {
    const Texture& from = source.textures[source.face_texture(hit.face)];
    Vec2f uv = Vec2f::Zero();
    for (int k = 0; k < 3; ++k) uv += hit.weight[k] * source.uvs[source.uv_triangles[hit.face][k]];
    const Vec4d c = sample_bilinear(from, uv);
    const std::size_t i = static_cast<std::size_t>(hit.row) * width + hit.x;
    texture.texels[i] = {to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), to_byte(c[3])};
    covered[i] = 1;
  });
  dilate(texture, covered, std::max(0, options.dilate));
  return texture;
}

Eigen::Vector4d sample_bilinear(const Texture& texture, const Vec2f& uv) {
  const int w = texture.width, h = texture.height;
  if (w <= 0 || h <= 0 || texture.texels.size() != texture.texel_count() || !uv.allFinite()) return Eigen::Vector4d::Zero();
  const double x = static_cast<double>(uv.x()) * w - 0.5;
  const double y = (1.0 - static_cast<double>(uv.y())) * h - 0.5;  // rows from the top
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  auto texel = [&](double xx, double yy) {
    const int cx = std::clamp(static_cast<int>(xx), 0, w - 1), cy = std::clamp(static_cast<int>(yy), 0, h - 1);
    const Rgba8& c = texture.texels[static_cast<std::size_t>(cy) * w + cx];
    return Vec4d(c.r, c.g, c.b, c.a);
  };
  const double cx0 = std::clamp(fx, -1.0, static_cast<double>(w)), cy0 = std::clamp(fy, -1.0, static_cast<double>(h));
  return (1 - ax) * (1 - ay) * texel(cx0, cy0) + ax * (1 - ay) * texel(cx0 + 1, cy0) + (1 - ax) * ay * texel(cx0, cy0 + 1) +
         ax * ay * texel(cx0 + 1, cy0 + 1);
}

}  // namespace scanpaint::atlas
