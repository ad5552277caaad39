#pragma once

#include <vector>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/occupancy_image.hpp"

namespace autogdm {

// Geometry of candidate inlet/outlet surfaces on the plan (occupancy.png, `cell` metres per
// pixel). A surface is a wall record of the stl stage: from, to (metres) and outward_normal.

// The free cells just inside the surface (half a cell against its outward normal), as
// y * width + x, each once, in order along the surface.
std::vector<int> cells_along(const OccupancyGrid& plan, double cell, const Json& wall);

// The narrowest passage between two surfaces, in cells: the fewest free cells whose removal
// separates every cell along `a` from every cell along `b` in the 4-connected free plan (a
// minimum vertex cut, by augmenting paths; the surfaces' own cells count, so it is never more
// than the shorter surface). 0 when they are not connected.
int narrowest_passage_cells(const OccupancyGrid& plan, const std::vector<int>& a,
                            const std::vector<int>& b);

// True when the surface is part of the building's envelope: from at least half of the points
// along it, the ray along the outward normal leaves the plan without meeting a free cell (an
// interior partition or an obstacle has a room behind it).
bool on_envelope(const OccupancyGrid& plan, double cell, const Json& wall);

}  // namespace autogdm
