#include "registration/point_index.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "core/errors.h"

namespace scanpaint::registration {

PointIndex::PointIndex(std::span<const Vec3f> points)
    : points_(points.begin(), points.end()), index_(points.size()), axis_(points.size(), 0) {
  std::iota(index_.begin(), index_.end(), 0u);
  build(0, points_.size());
}

void PointIndex::build(std::size_t begin, std::size_t end) {
  if (end - begin <= 1) return;
  // Split along the widest extent of the range: balanced, and well shaped for elongated objects.
  Vec3f lo = points_[begin], hi = points_[begin];
  for (std::size_t i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(points_[i]);
    hi = hi.cwiseMax(points_[i]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const std::size_t mid = begin + (end - begin) / 2;
  // Sort points and indices together through a permutation of the range.
  std::vector<std::uint32_t> order(end - begin);
  std::iota(order.begin(), order.end(), 0u);
  std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(mid - begin), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return points_[begin + a][axis] < points_[begin + b][axis]; });
  std::vector<Vec3f> points(end - begin);
  std::vector<std::uint32_t> index(end - begin);
  for (std::size_t k = 0; k < order.size(); ++k) {
    points[k] = points_[begin + order[k]];
    index[k] = index_[begin + order[k]];
  }
  std::copy(points.begin(), points.end(), points_.begin() + static_cast<std::ptrdiff_t>(begin));
  std::copy(index.begin(), index.end(), index_.begin() + static_cast<std::ptrdiff_t>(begin));
  axis_[mid] = static_cast<std::uint8_t>(axis);
  build(begin, mid);
  build(mid + 1, end);
}

void PointIndex::search(std::size_t begin, std::size_t end, const Vec3f& p, Nearest& best) const {
  while (end > begin) {
    const std::size_t mid = begin + (end - begin) / 2;
    const Vec3f& q = points_[mid];
    const float d2 = (q - p).squaredNorm();
    if (d2 < best.distance_squared) best = {index_[mid], d2};
    if (end - begin == 1) return;
    const int axis = axis_[mid];
    const float delta = p[axis] - q[axis];
    // The near side first; the far side only when the splitting plane is closer than the best so far.
    const std::size_t near_begin = delta < 0 ? begin : mid + 1, near_end = delta < 0 ? mid : end;
    const std::size_t far_begin = delta < 0 ? mid + 1 : begin, far_end = delta < 0 ? end : mid;
    search(near_begin, near_end, p, best);
    if (delta * delta >= best.distance_squared) return;
    begin = far_begin;
    end = far_end;
  }
}

PointIndex::Nearest PointIndex::nearest(const Vec3f& p) const {
  SCANPAINT_CHECK(!points_.empty(), "nearest point in an empty PointIndex");
  Nearest best{0, std::numeric_limits<float>::infinity()};
  search(0, points_.size(), p, best);
  return best;
}

}  // namespace scanpaint::registration
