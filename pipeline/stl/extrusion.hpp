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
