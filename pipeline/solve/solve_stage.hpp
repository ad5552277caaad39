#pragma once

#include "autogdm/formats/field_file.hpp"
#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// Stage solve: mesh and solve DIR/case with OpenFOAM, export the flow to wind.h5.
const Stage& solve_stage();

// How OpenFOAM's cell values become values at the export grid's cell centres.
enum class Resample {
  // Each grid cell averages (volume-weighted) the CFD cells whose centres fall in it (solve's
  // export before 2026-12-22): where CFD cells are larger than grid cells, one grid cell of
  // several gets the value and the others copy it, a staircase of the coarse field.
  binned,
  // Each grid cell centre takes the CFD cells around it, weighted by a tent the size of each CFD
  // cell (edge: the cube root of its volume): on a regular mesh that is trilinear interpolation
  // between cell centres, exact for a linear field, and a grid cell as fine as the CFD cell at
  // its centre gets that cell's value. No weight crosses a solid grid cell.
  linear,
};

// Resamples OpenFOAM cell data onto the regular grid by `method`; free cells without a value
// take the nearest one (in face steps through free cells); solid cells are zero.
std::vector<float> resample_to_grid(const Grid3& grid, const std::vector<uint8_t>& occupancy,
                                    const std::vector<std::array<double, 3>>& centres,
                                    const std::vector<double>& volumes,
                                    const std::vector<std::array<double, 3>>& velocity,
                                    Resample method);

}  // namespace autogdm
