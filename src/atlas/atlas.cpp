#include "atlas/atlas.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "atlas/flatten.h"
#include "atlas/pack.h"
#include "core/errors.h"

namespace scanpaint::atlas {
namespace {

using Vec2d = Eigen::Vector2d;

struct DoneChart {
  ChartMesh mesh;
  std::vector<Vec2d> uv;
  ChartStretch stretch;
};

enum class Outcome { done, not_disc, flipped, crossing };

struct Work {
  std::vector<std::uint32_t> faces;
  Outcome outcome = Outcome::done;
  DoneChart done;
  std::array<std::vector<std::uint32_t>, 2> halves;
  bool projected = false;
};

double surface_area(const Mesh& mesh) {
  double area = 0;
  for (const Triangle& t : mesh.triangles) area += 0.5 * static_cast<double>(face_normal_weighted(mesh, t).norm());
  return area;
}

}  // namespace

Atlas compute_atlas(const Mesh& mesh, const AtlasOptions& options) {
  if (!(options.texel_size > 0) || !std::isfinite(options.texel_size))
    throw InvalidInput("atlas: the texel size must be a positive number, not " + std::to_string(options.texel_size));
  if (options.gutter < 0 || options.gutter > 64)
    throw InvalidInput("atlas: the gutter must be 0 to 64 texels, not " + std::to_string(options.gutter));
  if (mesh.face_count() == 0) throw InvalidInput("atlas: the mesh has no faces");
  mesh.validate();
  // Refuse a texel size that would need too large a texture before doing any work: the charts cover at
  // least their surface area in texels.
  const double texels_per_unit = 1.0 / options.texel_size;
  const double area = surface_area(mesh);
  const double min_texels = area * texels_per_unit * texels_per_unit;
  const double max_side = options.max_texture_size;
  if (min_texels > max_side * max_side)
    throw InvalidInput("atlas: texel size " + std::to_string(options.texel_size) + " needs at least " +
                       std::to_string(static_cast<long long>(std::ceil(std::sqrt(min_texels)))) +
                       " texels on a side (the surface area is " + std::to_string(area) +
                       " square units); the largest texture allowed is " + std::to_string(options.max_texture_size));

  report(options.progress, "atlas: charts", 0.0);
  const FaceAdjacency adjacency = build_face_adjacency(mesh);
  const std::vector<std::uint32_t> initial = segment_charts(mesh, adjacency, options.segment);
  std::vector<std::vector<std::uint32_t>> pending;
  for (std::uint32_t f = 0; f < initial.size(); ++f) {
    if (initial[f] >= pending.size()) pending.resize(initial[f] + 1);
    pending[initial[f]].push_back(f);
  }

  Atlas atlas;
  std::vector<DoneChart> done;
  // Rounds: flatten every pending chart in parallel; charts that are not discs, flip or cross their own
  // boundary are split in two and go to the next round. A single face is always a valid chart.
  for (int round = 0; !pending.empty(); ++round) {
    report(options.progress, "atlas: flattening", std::min(0.9, 0.1 * round));
    std::vector<Work> work(pending.size());
    for (std::size_t i = 0; i < pending.size(); ++i) work[i].faces = std::move(pending[i]);
    pending.clear();
    tbb::parallel_for(std::size_t{0}, work.size(), [&](std::size_t i) {
      Work& w = work[i];
      ChartMesh chart = build_chart_mesh(mesh, adjacency, std::move(w.faces));
      if (chart.faces.size() > 1 && !chart.is_disc()) {
        w.outcome = Outcome::not_disc;
      } else {
        Flattening flat = flatten_chart(mesh, chart);
        w.projected = !flat.solved;
        if (chart.faces.size() > 1 && flat.flipped > 0) {
          w.outcome = Outcome::flipped;
        } else if (chart.faces.size() > 1 && flat.boundary_crosses) {
          w.outcome = Outcome::crossing;
        } else {
          w.done.stretch = chart_stretch(mesh, chart, flat.uv);
          w.done.uv = std::move(flat.uv);
          w.done.mesh = std::move(chart);
          return;
        }
      }
      w.halves = split_chart(adjacency, chart.faces);
    });
    for (Work& w : work) {
      switch (w.outcome) {
        case Outcome::done:
          atlas.projected_charts += w.projected ? 1 : 0;
          done.push_back(std::move(w.done));
          continue;
        case Outcome::not_disc: ++atlas.splits_not_disc; break;
        case Outcome::flipped: ++atlas.splits_flipped; break;
        case Outcome::crossing: ++atlas.splits_crossing; break;
      }
      pending.push_back(std::move(w.halves[0]));
      pending.push_back(std::move(w.halves[1]));
    }
  }

  // Turn each chart to its least-area box, lying flat, and size it in texels.
  report(options.progress, "atlas: packing", 0.9);
  const int g = options.gutter;
  std::vector<PackRect> rects(done.size());
  tbb::parallel_for(std::size_t{0}, done.size(), [&](std::size_t c) {
    std::vector<Vec2d>& uv = done[c].uv;
    const double angle = minimal_box_angle(uv);
    const double cs = std::cos(angle), sn = std::sin(angle);
    Vec2d lo = Vec2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (Vec2d& p : uv) {
      p = Vec2d(cs * p.x() - sn * p.y(), sn * p.x() + cs * p.y());
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const bool stand = (hi.y() - lo.y()) > (hi.x() - lo.x());
    for (Vec2d& p : uv) {
      p = (p - lo) * texels_per_unit;  // texels, from the box's lower-left corner
      if (stand) p = Vec2d(p.y(), (hi.x() - lo.x()) * texels_per_unit - p.x());  // a quarter turn: lie flat
    }
    const Vec2d extent = (stand ? Vec2d(hi.y() - lo.y(), hi.x() - lo.x()) : Vec2d(hi - lo)) * texels_per_unit;
    rects[c] = {static_cast<int>(std::ceil(extent.x())) + g, static_cast<int>(std::ceil(extent.y())) + g};
  });
  const PackResult packing = pack_rectangles(rects);
  atlas.width = packing.width + g;
  atlas.height = packing.height + g;
  if (atlas.width > options.max_texture_size || atlas.height > options.max_texture_size)
    throw InvalidInput("atlas: texel size " + std::to_string(options.texel_size) + " needs a " +
                       std::to_string(atlas.width) + " x " + std::to_string(atlas.height) +
                       " texture; the largest allowed is " + std::to_string(options.max_texture_size) + " on a side");

  // UVs: one per chart vertex, charts in order.
  const std::size_t nf = mesh.face_count();
  atlas.face_chart.assign(nf, 0);
  atlas.uv_triangles.assign(nf, {0, 0, 0});
  atlas.charts.resize(done.size());
  double area_sum = 0, l2_sum = 0, uv_texels = 0;
  for (std::size_t c = 0; c < done.size(); ++c) {
    const DoneChart& chart = done[c];
    const PackPlacement& place = packing.placements[c];
    const auto base = static_cast<std::uint32_t>(atlas.uvs.size());
    for (const Vec2d& p : chart.uv) {
      // The packer may turn the rectangle a quarter: (x, y) -> (h - y, x) keeps the orientation.
      const Vec2d local = place.rotated ? Vec2d(rects[c].height - g - p.y(), p.x()) : p;
      const double x = place.x + g + local.x(), y = place.y + g + local.y();
      atlas.uvs.emplace_back(static_cast<float>(x / atlas.width), static_cast<float>(y / atlas.height));
    }
    for (std::size_t i = 0; i < chart.mesh.faces.size(); ++i) {
      const std::uint32_t f = chart.mesh.faces[i];
      atlas.face_chart[f] = static_cast<std::uint32_t>(c);
      const Triangle& t = chart.mesh.triangles[i];
      atlas.uv_triangles[f] = {base + t[0], base + t[1], base + t[2]};
    }
    ChartReport& r = atlas.charts[c];
    r.faces = static_cast<std::uint32_t>(chart.mesh.faces.size());
    r.area = chart.stretch.area;
    r.l2_stretch = chart.stretch.l2;
    r.linf_stretch = chart.stretch.linf;
    area_sum += chart.stretch.area;
    l2_sum += chart.stretch.l2_squared_area;
    uv_texels += chart.stretch.area * texels_per_unit * texels_per_unit;
    atlas.linf_stretch = c == 0 ? r.linf_stretch : std::max(atlas.linf_stretch, r.linf_stretch);
  }
  atlas.l2_stretch = area_sum > 0 ? std::sqrt(l2_sum / area_sum) : 1.0;
  atlas.area_fraction = uv_texels / (static_cast<double>(atlas.width) * atlas.height);
  report(options.progress, "atlas: packing", 1.0);
  return atlas;
}

void apply_atlas(Mesh& mesh, const Atlas& atlas) {
  SCANPAINT_CHECK(atlas.uv_triangles.size() == mesh.face_count(), "the atlas was made for another mesh");
  mesh.uvs = atlas.uvs;
  mesh.uv_triangles = atlas.uv_triangles;
  mesh.textures.clear();
  mesh.face_textures.clear();
}

}  // namespace scanpaint::atlas
