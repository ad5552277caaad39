#pragma once

#include <cstdint>

#include "autogdm/formats/occupancy_image.hpp"

namespace autogdm {

// Raster operations shared by the stages that turn a floor plan into a flow volume.
// Free space is 4-connected (cells sharing an edge), solid space 8-connected: air cannot pass
// between two cells that touch only at a corner.

struct RegionStats {
  int64_t region_cells = 0;  // cells of the largest free region
  int components = 0;        // free components before keeping the largest
};

// Keeps only the largest 4-connected free region (ties: the one met first scanning from (0,0));
// every other cell becomes solid.
RegionStats keep_largest_free_region(OccupancyGrid& grid);

// Free cells on the outermost ring become solid. Returns how many there were.
int64_t close_border(OccupancyGrid& grid);

// A 2x2 block whose free cells touch only diagonally would make the flow-volume boundary pinch at
// a vertex (a non-manifold surface). Closes one free cell of each such block, then keeps the
// largest region again, until none is left. Closing rather than opening keeps a one-pixel
// diagonal wall a wall. Returns the number of cells closed.
int64_t close_pinches(OccupancyGrid& grid);

// Free components (4-connected) and solid components (8-connected, not touching the border)
// smaller than min_cells are flipped. Returns the number of components flipped.
int64_t remove_specks(OccupancyGrid& grid, int64_t min_cells);

}  // namespace autogdm
