#pragma once

#include <cstdint>
#include <vector>

#include "autogdm/formats/occupancy_image.hpp"

namespace autogdm {

struct LatticePoint {
  int64_t x = 0, y = 0;  // cell corners, in cells
  bool operator==(const LatticePoint&) const = default;
};

// A closed boundary polygon on cell edges with the mask on its left: counter-clockwise around
// the outside of a region, clockwise around a hole. Only corners are kept: each edge is a maximal
// straight run of cell edges.
using BoundaryLoop = std::vector<LatticePoint>;

// Traces every boundary of the free cells of `mask` (outside the raster counts as not free).
// Requires a mask without pinches (see close_pinches); throws autogdm::Error otherwise.
std::vector<BoundaryLoop> trace_boundary_loops(const OccupancyGrid& mask);

// Twice the signed area enclosed (positive for counter-clockwise).
int64_t twice_signed_area(const BoundaryLoop& loop);

}  // namespace autogdm
