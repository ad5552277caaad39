#pragma once

#include <cstdint>
#include <vector>

#include "sim/vec2.hpp"

namespace autogdm {

// An axis-aligned wall segment: the boundary between a free and a solid cell, merged along runs.
struct WallSegment {
  Vec2 a, b;  // a.x <= b.x and a.y <= b.y
};

// The walls of one flight-height slice as line segments taken exactly from the cell edges between
// free and solid cells (outside the raster counts as solid), merged into maximal straight runs, as
// Swarmulator describes its walls. Rays and moves are intersected with them through a bucket grid,
// so a ray tests only the segments near its path.
class WallMap {
 public:
  WallMap() = default;
  // solid: nx * ny cells, index j * nx + i; cell (i, j) covers origin + cell * [i, i+1] x [j, j+1].
  WallMap(const std::vector<uint8_t>& solid, int nx, int ny, double cell, Vec2 origin);
  // Given axis-aligned segments (Swarmulator's walls.txt). With a margin > 0, rays see a segment
  // as Swarmulator's getIntersect/onSegment do: an intersection counts when it lies within
  // `margin` of the segment's and of the ray's bounding boxes (so up to `margin` behind the
  // sensor too, read as its distance). Moves (first_hit) always use the exact segments.
  WallMap(std::vector<WallSegment> segments, double margin);

  // Distance along the unit direction `dir` from `from` to the first wall, or max_range.
  double ray(Vec2 from, Vec2 dir, double max_range) const;
  // The fraction in [0, 1] of the move from -> to at which it first touches a wall, or -1.
  double first_hit(Vec2 from, Vec2 to) const;
  // Same as ray() by testing every segment: the reference for tests and benchmarks.
  double ray_brute_force(Vec2 from, Vec2 dir, double max_range) const;

  const std::vector<WallSegment>& segments() const { return segments_; }

 private:
  // Parameter t >= 0 along from + t * d where it meets segment s, or a negative number.
  static double intersect(const WallSegment& s, Vec2 from, Vec2 d, double t_max);
  void bucket_range(double lo, double hi, int axis, int& first, int& last) const;

  void build_buckets(double bucket, Vec2 origin, int bx, int by);

  std::vector<WallSegment> segments_;
  double margin_ = 0;
  Vec2 origin_;
  double bucket_ = 1;
  int bx_ = 0, by_ = 0;
  std::vector<uint32_t> start_;  // CSR: bucket b holds ids_[start_[b] .. start_[b+1])
  std::vector<uint32_t> ids_;
};

}  // namespace autogdm
