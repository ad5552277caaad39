#pragma once

#include <array>
#include <string>
#include <vector>

#include "autogdm/formats/stl_file.hpp"
#include "boundary_loops.hpp"

namespace autogdm {

// Triangles of the region bounded by the loops (nesting parity decides inside), counter-clockwise,
// from CGAL's constrained Delaunay triangulation with the loop edges as constraints. No Steiner
// points are added, so the triangulation meets every wall edge exactly.
std::vector<std::array<LatticePoint, 3>> triangulate_region(const std::vector<BoundaryLoop>& loops);

// k cells in metres, correctly rounded when 1/cell is a whole number (0.1, 0.05, 0.25, ...), so
// 3 cells of 0.1 m print as 0.3 rather than 0.30000000000000004.
double lattice_to_metres(int64_t k, double cell);

struct WallSegment {
  std::string name;
  LatticePoint from, to;  // the region is on the left going from -> to
};

struct ExtrudedVolume {
  StlModel model;  // "floor", "ceiling", then one "wall_<k>" per straight boundary segment
  std::vector<WallSegment> walls;
};

// Extrudes the region to `height` metres: floor at z = 0 facing down, ceiling facing up, each
// boundary segment a vertical rectangle facing out. Lengths in metres = lattice units * cell.
ExtrudedVolume extrude_region(const std::vector<BoundaryLoop>& loops, double cell, double height,
                              bool one_solid_named = false, const std::string& solid_name = "");

}  // namespace autogdm
