#pragma once

#include <string>

#include "autogdm/formats/stl_file.hpp"

namespace autogdm {

struct MeshReport {
  size_t triangles = 0;
  size_t vertices = 0;
  size_t edges = 0;
  size_t components = 0;
  double volume = 0;
  double area = 0;
};

// Checks that the solids of `model`, welded at equal vertices, form a closed, manifold, outward
// oriented surface without degenerate triangles or self-intersections, bounding `expected_volume`
// within a relative 1e-6 (skipped when it is negative). Uses CGAL Polygon Mesh Processing.
// Throws autogdm::Error starting with `what` and naming the first defect found.
MeshReport check_closed_mesh(const StlModel& model, const std::string& what,
                             double expected_volume);

}  // namespace autogdm
