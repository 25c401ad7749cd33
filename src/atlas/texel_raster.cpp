#include "atlas/texel_raster.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace scanpaint::atlas {
namespace {

constexpr std::int64_t kSubTexel = 256;

struct FixedPoint {
  std::int64_t x, y;  // in 1/256 texel, y up from the image's bottom edge
};

// Twice the signed area of (a, b, p): positive when p is left of a -> b.
std::int64_t edge_function(const FixedPoint& a, const FixedPoint& b, const FixedPoint& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// Top-left rule for a counter-clockwise triangle with y up: a point exactly on an edge belongs to the
// triangle when the edge is a left edge (going down) or a top edge (horizontal, going left). The edge of a
// neighbour runs the other way, so exactly one of two triangles sharing an edge owns a point on it.
bool owns_edge(const FixedPoint& a, const FixedPoint& b) { return b.y < a.y || (b.y == a.y && b.x < a.x); }

}  // namespace

void for_each_texel(const Mesh& mesh, int width, int height, const std::function<void(const TexelHit&)>& visit,
                    const std::function<bool(std::uint32_t)>& face_filter) {
  if (!mesh.has_uvs()) throw InvalidInput("texel rasterization: the mesh has no texture coordinates");
  if (width <= 0 || height <= 0)
    throw InvalidInput("texel rasterization: image size " + std::to_string(width) + " x " + std::to_string(height) +
                       " is not positive");
  const double sx = static_cast<double>(width) * kSubTexel;
  const double sy = static_cast<double>(height) * kSubTexel;
  const double limit = 4.0 * static_cast<double>(std::max(width, height)) * kSubTexel;
  for (std::uint32_t f = 0; f < mesh.uv_triangles.size(); ++f) {
    if (face_filter && !face_filter(f)) continue;
    const Triangle& t = mesh.uv_triangles[f];
    FixedPoint p[3];
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      const Vec2f& uv = mesh.uvs[t[k]];
      const double x = std::round(static_cast<double>(uv.x()) * sx);
      const double y = std::round(static_cast<double>(uv.y()) * sy);
      // UVs far outside [0, 1] (tiling) are clamped to a few image sizes so the integers cannot overflow.
      if (!std::isfinite(x) || !std::isfinite(y)) finite = false;
      p[k] = {static_cast<std::int64_t>(std::clamp(x, -limit, limit)),
              static_cast<std::int64_t>(std::clamp(y, -limit, limit))};
    }
    if (!finite) continue;
    int order[3] = {0, 1, 2};
    std::int64_t area2 = edge_function(p[0], p[1], p[2]);
    if (area2 == 0) continue;
    if (area2 < 0) {  // mirrored chart: walk it counter-clockwise, report weights in the face's own order
      std::swap(order[1], order[2]);
      area2 = -area2;
    }
    const FixedPoint& a = p[order[0]];
    const FixedPoint& b = p[order[1]];
    const FixedPoint& c = p[order[2]];
    const bool own_bc = owns_edge(b, c), own_ca = owns_edge(c, a), own_ab = owns_edge(a, b);
    const std::int64_t min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
    const std::int64_t min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
    // Texel column x has its centre at x * 256 + 128; likewise texel j counted from the bottom.
    auto first_index = [](std::int64_t lo) {
      const std::int64_t n = lo - kSubTexel / 2;
      return n <= 0 ? -((-n) / kSubTexel) : (n + kSubTexel - 1) / kSubTexel;
    };
    auto last_index = [](std::int64_t hi) {
      const std::int64_t n = hi - kSubTexel / 2;
      return n >= 0 ? n / kSubTexel : -((-n + kSubTexel - 1) / kSubTexel);
    };
    const std::int64_t x0 = std::max<std::int64_t>(0, first_index(min_x));
    const std::int64_t x1 = std::min<std::int64_t>(width - 1, last_index(max_x));
    const std::int64_t j0 = std::max<std::int64_t>(0, first_index(min_y));
    const std::int64_t j1 = std::min<std::int64_t>(height - 1, last_index(max_y));
    const double inv_area = 1.0 / static_cast<double>(area2);
    TexelHit hit;
    hit.face = f;
    for (std::int64_t j = j0; j <= j1; ++j) {
      for (std::int64_t x = x0; x <= x1; ++x) {
        const FixedPoint q{x * kSubTexel + kSubTexel / 2, j * kSubTexel + kSubTexel / 2};
        const std::int64_t wa = edge_function(b, c, q);
        const std::int64_t wb = edge_function(c, a, q);
        const std::int64_t wc = edge_function(a, b, q);
        if (wa < 0 || wb < 0 || wc < 0) continue;
        if ((wa == 0 && !own_bc) || (wb == 0 && !own_ca) || (wc == 0 && !own_ab)) continue;
        hit.x = static_cast<int>(x);
        hit.row = static_cast<int>(height - 1 - j);
        hit.weight[order[0]] = static_cast<float>(static_cast<double>(wa) * inv_area);
        hit.weight[order[1]] = static_cast<float>(static_cast<double>(wb) * inv_area);
        hit.weight[order[2]] = static_cast<float>(static_cast<double>(wc) * inv_area);
        visit(hit);
      }
    }
  }
}

}  // namespace scanpaint::atlas
