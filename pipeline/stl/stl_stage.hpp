#pragma once

#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "extrusion.hpp"
#include "mesh_check.hpp"

namespace autogdm {

// Stage stl: occupancy.png -> flow_volume.stl (named solids floor, ceiling, wall_<k>) and
// walls.stl (the solid part, for viewers), both checked closed and manifold.
const Stage& stl_stage();

struct FlowVolume {
  OccupancyGrid region;  // the cells the volume covers
  ExtrudedVolume volume;
  ExtrudedVolume solids;
  MeshReport volume_report;
  MeshReport solids_report;
  int64_t border_cells_closed = 0;
  int dropped_components = 0;
  int64_t pinches_closed = 0;
  size_t holes = 0;
};

// The stage's work without files, for tests and tools: normalises the grid the same way envgen
// does (closed border, largest region, no pinches), extrudes and checks both meshes.
FlowVolume build_flow_volume(OccupancyGrid grid, double cell, double height,
                             const std::string& what);

}  // namespace autogdm
