#include "boundary_loops.hpp"

#include <algorithm>
#include <unordered_map>

#include "autogdm/formats/error.hpp"

namespace autogdm {

std::vector<BoundaryLoop> trace_boundary_loops(const OccupancyGrid& mask) {
  const int64_t stride = int64_t(mask.width) + 1;
  auto id = [stride](int64_t x, int64_t y) { return y * stride + x; };
  // Each boundary edge is stored at its start corner; without pinches a corner starts at most one.
  std::unordered_map<int64_t, int64_t> next;
  std::vector<int64_t> starts;
  auto add = [&](int64_t x0, int64_t y0, int64_t x1, int64_t y1) {
    auto [it, inserted] = next.emplace(id(x0, y0), id(x1, y1));
    if (!inserted) {
      throw Error("occupancy has a pinch at corner (" + std::to_string(x0) + ", " +
                  std::to_string(y0) + "): two free cells meet only at a corner");
    }
    starts.push_back(id(x0, y0));
  };
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      if (!mask.is_free(x, y)) continue;
      if (!mask.is_free(x, y - 1)) add(x, y, x + 1, y);
      if (!mask.is_free(x + 1, y)) add(x + 1, y, x + 1, y + 1);
      if (!mask.is_free(x, y + 1)) add(x + 1, y + 1, x, y + 1);
      if (!mask.is_free(x - 1, y)) add(x, y + 1, x, y);
    }
  }
  std::sort(starts.begin(), starts.end());

  std::vector<BoundaryLoop> loops;
  std::unordered_map<int64_t, bool> visited;
  for (int64_t start : starts) {
    if (visited.count(start)) continue;
    std::vector<int64_t> corners;
    int64_t at = start;
    do {
      visited[at] = true;
      corners.push_back(at);
      auto it = next.find(at);
      if (it == next.end())
        throw Error("internal: open boundary at corner id " + std::to_string(at));
      at = it->second;
    } while (at != start);

    auto point = [stride](int64_t v) { return LatticePoint{v % stride, v / stride}; };
    size_t n = corners.size();
    BoundaryLoop loop;
    for (size_t i = 0; i < n; ++i) {
      LatticePoint prev = point(corners[(i + n - 1) % n]), here = point(corners[i]),
                   after = point(corners[(i + 1) % n]);
      int64_t cross =
          (here.x - prev.x) * (after.y - here.y) - (here.y - prev.y) * (after.x - here.x);
      if (cross != 0) loop.push_back(here);
    }
    // Start at the corner with the smallest id, so wall numbering does not depend on the scan.
    auto first = std::min_element(
        loop.begin(), loop.end(),
        [&](const LatticePoint& a, const LatticePoint& b) { return id(a.x, a.y) < id(b.x, b.y); });
    std::rotate(loop.begin(), first, loop.end());
    loops.push_back(std::move(loop));
  }
  return loops;
}

int64_t twice_signed_area(const BoundaryLoop& loop) {
  int64_t sum = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const LatticePoint& a = loop[i];
    const LatticePoint& b = loop[(i + 1) % loop.size()];
    sum += a.x * b.y - b.x * a.y;
  }
  return sum;
}

}  // namespace autogdm
