#include "autogdm/pipeline/occupancy_ops.hpp"

#include <vector>

namespace autogdm {
namespace {

// Labels components of cells whose value equals `value`; returns the label of each cell (-1 for
// other cells) and fills sizes.
std::vector<int> label_components(const OccupancyGrid& grid, uint8_t value, bool eight_connected,
                                  std::vector<int64_t>& sizes, std::vector<bool>* touches_border) {
  std::vector<int> labels(grid.cells.size(), -1);
  std::vector<int> stack;
  sizes.clear();
  if (touches_border) touches_border->clear();
  static const int dx4[] = {1, -1, 0, 0}, dy4[] = {0, 0, 1, -1};
  static const int dx8[] = {1, -1, 0, 0, 1, 1, -1, -1}, dy8[] = {0, 0, 1, -1, 1, -1, 1, -1};
  const int* dx = eight_connected ? dx8 : dx4;
  const int* dy = eight_connected ? dy8 : dy4;
  int neighbours = eight_connected ? 8 : 4;
  for (int start = 0; start < int(grid.cells.size()); ++start) {
    if (labels[start] >= 0 || (grid.cells[start] != 0) != (value != 0)) continue;
    int label = int(sizes.size());
    sizes.push_back(0);
    if (touches_border) touches_border->push_back(false);
    labels[start] = label;
    stack.push_back(start);
    while (!stack.empty()) {
      int index = stack.back();
      stack.pop_back();
      ++sizes[label];
      int x = index % grid.width, y = index / grid.width;
      if (touches_border && (x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1)) {
        (*touches_border)[label] = true;
      }
      for (int k = 0; k < neighbours; ++k) {
        int nx = x + dx[k], ny = y + dy[k];
        if (!grid.inside(nx, ny)) continue;
        int n = ny * grid.width + nx;
        if (labels[n] >= 0 || (grid.cells[n] != 0) != (value != 0)) continue;
        labels[n] = label;
        stack.push_back(n);
      }
    }
  }
  return labels;
}

}  // namespace

RegionStats keep_largest_free_region(OccupancyGrid& grid) {
  std::vector<int64_t> sizes;
  std::vector<int> labels = label_components(grid, 1, false, sizes, nullptr);
  RegionStats stats;
  stats.components = int(sizes.size());
  int best = -1;
  for (int label = 0; label < int(sizes.size()); ++label) {
    if (best < 0 || sizes[label] > sizes[best]) best = label;
  }
  for (size_t i = 0; i < grid.cells.size(); ++i) grid.cells[i] = (labels[i] == best && best >= 0);
  stats.region_cells = best >= 0 ? sizes[best] : 0;
  return stats;
}

int64_t close_border(OccupancyGrid& grid) {
  int64_t closed = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      bool border = x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1;
      if (border && grid.at(x, y)) {
        grid.at(x, y) = 0;
        ++closed;
      }
    }
  }
  return closed;
}

int64_t close_pinches(OccupancyGrid& grid) {
  int64_t closed = 0;
  keep_largest_free_region(grid);
  for (;;) {
    int64_t closed_now = 0;
    for (int y = 0; y + 1 < grid.height; ++y) {
      for (int x = 0; x + 1 < grid.width; ++x) {
        uint8_t a = grid.at(x, y), b = grid.at(x + 1, y), c = grid.at(x, y + 1),
                d = grid.at(x + 1, y + 1);
        if (a == d && b == c && a != b) {
          // The free pair is (x, y), (x+1, y+1) when a is free, else (x+1, y), (x, y+1).
          if (a) {
            grid.at(x, y) = 0;
          } else {
            grid.at(x + 1, y) = 0;
          }
          ++closed_now;
        }
      }
    }
    if (closed_now == 0) break;
    closed += closed_now;
    keep_largest_free_region(grid);
  }
  return closed;
}

int64_t remove_specks(OccupancyGrid& grid, int64_t min_cells) {
  if (min_cells <= 1) return 0;
  int64_t flipped = 0;
  std::vector<int64_t> sizes;
  std::vector<bool> border;
  std::vector<int> free_labels = label_components(grid, 1, false, sizes, nullptr);
  std::vector<int64_t> free_sizes = sizes;
  std::vector<int> solid_labels = label_components(grid, 0, true, sizes, &border);
  for (int64_t s : free_sizes) flipped += s < min_cells;
  for (size_t label = 0; label < sizes.size(); ++label)
    flipped += sizes[label] < min_cells && !border[label];
  for (size_t i = 0; i < grid.cells.size(); ++i) {
    if (free_labels[i] >= 0 && free_sizes[free_labels[i]] < min_cells) {
      grid.cells[i] = 0;
    } else if (solid_labels[i] >= 0 && sizes[solid_labels[i]] < min_cells &&
               !border[solid_labels[i]]) {
      grid.cells[i] = 1;
    }
  }
  return flipped;
}

}  // namespace autogdm
