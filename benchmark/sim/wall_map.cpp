#include "sim/wall_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {

WallMap::WallMap(const std::vector<uint8_t>& solid, int nx, int ny, double cell, Vec2 origin) {
  auto is_solid = [&](int i, int j) {
    return i < 0 || j < 0 || i >= nx || j >= ny || solid[size_t(j) * nx + i] != 0;
  };
  // Horizontal edges on the line y = j, between rows j - 1 and j.
  for (int j = 0; j <= ny; ++j) {
    int run = -1;
    for (int i = 0; i <= nx; ++i) {
      bool edge = i < nx && is_solid(i, j - 1) != is_solid(i, j);
      if (edge && run < 0) run = i;
      if (!edge && run >= 0) {
        segments_.push_back(
            {origin + Vec2{run * cell, j * cell}, origin + Vec2{i * cell, j * cell}});
        run = -1;
      }
    }
  }
  // Vertical edges on the line x = i, between columns i - 1 and i.
  for (int i = 0; i <= nx; ++i) {
    int run = -1;
    for (int j = 0; j <= ny; ++j) {
      bool edge = j < ny && is_solid(i - 1, j) != is_solid(i, j);
      if (edge && run < 0) run = j;
      if (!edge && run >= 0) {
        segments_.push_back(
            {origin + Vec2{i * cell, run * cell}, origin + Vec2{i * cell, j * cell}});
        run = -1;
      }
    }
  }

  // Buckets of about ten cells: few segments each, few buckets per ray.
  build_buckets(cell * 10, origin, nx / 10 + 2, ny / 10 + 2);
}

WallMap::WallMap(std::vector<WallSegment> segments, double margin)
    : segments_(std::move(segments)), margin_(margin) {
  Vec2 lo{1e300, 1e300}, hi{-1e300, -1e300};
  for (WallSegment& s : segments_) {
    if (s.a.x != s.b.x && s.a.y != s.b.y)
      throw Error("a wall segment from (" + format_number(s.a.x) + ", " + format_number(s.a.y) +
                  ") to (" + format_number(s.b.x) + ", " + format_number(s.b.y) +
                  ") is neither horizontal nor vertical");
    if (s.b.x < s.a.x || s.b.y < s.a.y) std::swap(s.a, s.b);
    lo = {std::min(lo.x, s.a.x), std::min(lo.y, s.a.y)};
    hi = {std::max(hi.x, s.b.x), std::max(hi.y, s.b.y)};
  }
  if (segments_.empty()) lo = hi = {};
  Vec2 origin = lo - Vec2{1, 1};
  build_buckets(1.0, origin, int(std::ceil(hi.x - origin.x)) + 2,
                int(std::ceil(hi.y - origin.y)) + 2);
}

void WallMap::build_buckets(double bucket, Vec2 origin, int bx, int by) {
  bucket_ = bucket;
  origin_ = origin;
  bx_ = bx;
  by_ = by;
  std::vector<std::vector<uint32_t>> lists(size_t(bx_) * by_);
  for (uint32_t id = 0; id < segments_.size(); ++id) {
    const WallSegment& s = segments_[id];
    int i0, i1, j0, j1;
    bucket_range(s.a.x - margin_, s.b.x + margin_, 0, i0, i1);
    bucket_range(s.a.y - margin_, s.b.y + margin_, 1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) lists[size_t(j) * bx_ + i].push_back(id);
  }
  start_.assign(lists.size() + 1, 0);
  for (size_t b = 0; b < lists.size(); ++b) {
    start_[b + 1] = start_[b] + uint32_t(lists[b].size());
    ids_.insert(ids_.end(), lists[b].begin(), lists[b].end());
  }
}

void WallMap::bucket_range(double lo, double hi, int axis, int& first, int& last) const {
  double o = axis == 0 ? origin_.x : origin_.y;
  int n = axis == 0 ? bx_ : by_;
  // A segment on a bucket boundary belongs to both buckets it touches.
  first = std::clamp(int(std::floor((lo - o) / bucket_ - 1e-9)), 0, n - 1);
  last = std::clamp(int(std::floor((hi - o) / bucket_ + 1e-9)), 0, n - 1);
}

double WallMap::intersect(const WallSegment& s, Vec2 p, Vec2 d, double t_max) {
  if (s.a.y == s.b.y) {  // horizontal
    if (d.y == 0) return -1;
    double t = (s.a.y - p.y) / d.y;
    if (t < 0 || t > t_max) return -1;
    double x = p.x + t * d.x;
    return (x >= s.a.x && x <= s.b.x) ? t : -1;
  }
  if (d.x == 0) return -1;
  double t = (s.a.x - p.x) / d.x;
  if (t < 0 || t > t_max) return -1;
  double y = p.y + t * d.y;
  return (y >= s.a.y && y <= s.b.y) ? t : -1;
}

// Swarmulator's reading of a ray against one segment (sw/math/auxiliary.h, getIntersect and
// onSegment with their 0.05 m margin): the intersection of the two lines counts when it lies within
// `margin` of both bounding boxes; the reading is its distance, also when it lies behind.
static double swarmulator_intersect(const WallSegment& s, Vec2 p, Vec2 d, double range,
                                    double margin) {
  double t;
  if (s.a.y == s.b.y) {
    if (d.y == 0) return -1;  // parallel lines never meet in getIntersect
    t = (s.a.y - p.y) / d.y;
  } else {
    if (d.x == 0) return -1;
    t = (s.a.x - p.x) / d.x;
  }
  Vec2 hit = p + d * t, end = p + d * range;
  auto inside = [&](Vec2 q, Vec2 a, Vec2 b) {
    return q.x <= std::max(a.x, b.x) + margin && q.x >= std::min(a.x, b.x) - margin &&
           q.y <= std::max(a.y, b.y) + margin && q.y >= std::min(a.y, b.y) - margin;
  };
  if (!inside(hit, s.a, s.b) || !inside(hit, p, end)) return -1;
  return std::abs(t);
}

double WallMap::ray(Vec2 from, Vec2 dir, double max_range) const {
  if (margin_ > 0) {
    double best = max_range;
    for (const WallSegment& s : segments_) {
      double t = swarmulator_intersect(s, from, dir, max_range, margin_);
      if (t >= 0 && t < best) best = t;
    }
    return best;
  }
  // Walk the buckets along the ray (Amanatides & Woo) and stop once the nearest hit found lies
  // within the buckets already walked.
  double best = max_range;
  double gx = (from.x - origin_.x) / bucket_, gy = (from.y - origin_.y) / bucket_;
  int i = int(std::floor(gx)), j = int(std::floor(gy));
  int step_i = dir.x > 0 ? 1 : -1, step_j = dir.y > 0 ? 1 : -1;
  constexpr double inf = std::numeric_limits<double>::infinity();
  double next_x =
      dir.x != 0 ? ((step_i > 0 ? i + 1 - gx : gx - i) * bucket_) / std::abs(dir.x) : inf;
  double next_y =
      dir.y != 0 ? ((step_j > 0 ? j + 1 - gy : gy - j) * bucket_) / std::abs(dir.y) : inf;
  double delta_x = dir.x != 0 ? bucket_ / std::abs(dir.x) : inf;
  double delta_y = dir.y != 0 ? bucket_ / std::abs(dir.y) : inf;
  double t_enter = 0;
  while (t_enter <= best) {
    if (i >= 0 && j >= 0 && i < bx_ && j < by_) {
      size_t b = size_t(j) * bx_ + i;
      for (uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
        double t = intersect(segments_[ids_[k]], from, dir, best);
        if (t >= 0 && t < best) best = t;
      }
    } else if ((i < 0 && step_i < 0) || (j < 0 && step_j < 0) || (i >= bx_ && step_i > 0) ||
               (j >= by_ && step_j > 0)) {
      break;  // left the map for good
    }
    if (next_x < next_y) {
      t_enter = next_x;
      next_x += delta_x;
      i += step_i;
    } else {
      t_enter = next_y;
      next_y += delta_y;
      j += step_j;
    }
  }
  return best;
}

double WallMap::ray_brute_force(Vec2 from, Vec2 dir, double max_range) const {
  if (margin_ > 0) return ray(from, dir, max_range);
  double best = max_range;
  for (const WallSegment& s : segments_) {
    double t = intersect(s, from, dir, best);
    if (t >= 0 && t < best) best = t;
  }
  return best;
}

double WallMap::first_hit(Vec2 from, Vec2 to) const {
  Vec2 d = to - from;
  int i0, i1, j0, j1;
  bucket_range(std::min(from.x, to.x), std::max(from.x, to.x), 0, i0, i1);
  bucket_range(std::min(from.y, to.y), std::max(from.y, to.y), 1, j0, j1);
  double best = 2;
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      size_t b = size_t(j) * bx_ + i;
      for (uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
        double t = intersect(segments_[ids_[k]], from, d, 1.0);
        if (t >= 0 && t < best) best = t;
      }
    }
  }
  return best <= 1 ? best : -1;
}

}  // namespace autogdm
