#include "atlas/pack.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace scanpaint::atlas {
namespace {

using Vec2d = Eigen::Vector2d;

double turn(const Vec2d& o, const Vec2d& a, const Vec2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain, counter-clockwise, without collinear points.
std::vector<Vec2d> convex_hull(std::vector<Vec2d> points) {
  std::sort(points.begin(), points.end(),
            [](const Vec2d& a, const Vec2d& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Vec2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const Vec2d& p : points) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && turn(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

struct Segment {
  int x, y, width;
};

}  // namespace

double minimal_box_angle(const std::vector<Vec2d>& points) {
  const std::vector<Vec2d> hull = convex_hull(points);
  if (hull.size() < 3) {
    if (hull.size() == 2) return -std::atan2(hull[1].y() - hull[0].y(), hull[1].x() - hull[0].x());
    return 0.0;
  }
  double best_area = std::numeric_limits<double>::infinity(), best_angle = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec2d e = hull[(i + 1) % hull.size()] - hull[i];
    if (e.squaredNorm() == 0) continue;
    const double angle = -std::atan2(e.y(), e.x());
    const double c = std::cos(angle), s = std::sin(angle);
    double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x, min_y = min_x, max_y = -min_x;
    for (const Vec2d& p : hull) {
      const double x = c * p.x() - s * p.y(), y = s * p.x() + c * p.y();
      min_x = std::min(min_x, x);
      max_x = std::max(max_x, x);
      min_y = std::min(min_y, y);
      max_y = std::max(max_y, y);
    }
    if (const double area = (max_x - min_x) * (max_y - min_y); area < best_area) {
      best_area = area;
      best_angle = angle;
    }
  }
  return best_angle;
}

PackResult skyline_pack(const std::vector<PackRect>& rects, int strip_width) {
  PackResult result;
  result.placements.resize(rects.size());
  for (const PackRect& r : rects) strip_width = std::max(strip_width, std::min(r.width, r.height));
  std::vector<std::size_t> order(rects.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::max(rects[a].width, rects[a].height) > std::max(rects[b].width, rects[b].height);
  });
  std::vector<Segment> skyline{{0, 0, strip_width}};
  // Lowest top for a w x h rectangle whose left edge is at segment i's start; -1 when it does not fit.
  auto fit = [&](std::size_t i, int w) {
    const int x = skyline[i].x;
    if (x + w > strip_width) return -1;
    int y = 0;
    for (std::size_t j = i; j < skyline.size() && skyline[j].x < x + w; ++j) y = std::max(y, skyline[j].y);
    return y;
  };
  for (const std::size_t r : order) {
    int best_y = std::numeric_limits<int>::max(), best_top = best_y, best_x = 0;
    bool best_rotated = false;
    for (int rotated = 0; rotated < 2; ++rotated) {
      const int w = rotated ? rects[r].height : rects[r].width;
      const int h = rotated ? rects[r].width : rects[r].height;
      for (std::size_t i = 0; i < skyline.size(); ++i) {
        const int y = fit(i, w);
        if (y < 0) continue;
        if (y + h < best_top || (y + h == best_top && skyline[i].x < best_x)) {
          best_top = y + h;
          best_y = y;
          best_x = skyline[i].x;
          best_rotated = rotated != 0;
        }
      }
    }
    const int w = best_rotated ? rects[r].height : rects[r].width;
    result.placements[r] = {best_x, best_y, best_rotated};
    result.height = std::max(result.height, best_top);
    result.width = std::max(result.width, best_x + w);  // the part of the strip used
    // Raise the skyline over [best_x, best_x + w).
    std::vector<Segment> next;
    next.reserve(skyline.size() + 2);
    bool inserted = false;
    for (const Segment& s : skyline) {
      const int s_end = s.x + s.width, r_end = best_x + w;
      if (s_end <= best_x || s.x >= r_end) {
        if (s.x >= r_end && !inserted) {
          next.push_back({best_x, best_top, w});
          inserted = true;
        }
        next.push_back(s);
        continue;
      }
      if (s.x < best_x) next.push_back({s.x, s.y, best_x - s.x});
      if (!inserted) {
        next.push_back({best_x, best_top, w});
        inserted = true;
      }
      if (s_end > r_end) next.push_back({r_end, s.y, s_end - r_end});
    }
    if (!inserted) next.push_back({best_x, best_top, w});
    skyline.clear();
    for (const Segment& s : next) {
      if (s.width <= 0) continue;
      if (!skyline.empty() && skyline.back().y == s.y)
        skyline.back().width += s.width;
      else
        skyline.push_back(s);
    }
  }
  return result;
}

PackResult pack_rectangles(const std::vector<PackRect>& rects) {
  double total = 0;
  int widest = 1;
  for (const PackRect& r : rects) {
    total += static_cast<double>(r.width) * r.height;
    widest = std::max(widest, std::min(r.width, r.height));
  }
  const double side = std::sqrt(std::max(total, 1.0));
  PackResult best;
  double best_area = std::numeric_limits<double>::infinity();
  for (const double factor : {0.9, 1.0, 1.1, 1.25, 1.4}) {
    const int width = std::max(widest, static_cast<int>(std::ceil(side * factor)));
    PackResult r = skyline_pack(rects, width);
    // Prefer squarer textures at equal area: penalize the longer side a little.
    const double area = static_cast<double>(r.width) * r.height * (1.0 + 0.01 * std::abs(std::log(
                                                                                 static_cast<double>(r.width) / std::max(r.height, 1))));
    if (area < best_area) {
      best_area = area;
      best = std::move(r);
    }
  }
  return best;
}

}  // namespace scanpaint::atlas
