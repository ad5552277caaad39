#pragma once

#include "autogdm/formats/field_file.hpp"
#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// Stage solve: mesh and solve DIR/case with OpenFOAM, export the flow to wind.h5.
const Stage& solve_stage();

// Resamples OpenFOAM cell data onto the regular grid: each grid cell averages (volume-weighted)
// the CFD cells whose centres fall in it; free cells without a sample take the nearest sampled
// value; solid cells are zero.
std::vector<float> resample_to_grid(const Grid3& grid, const std::vector<uint8_t>& occupancy,
                                    const std::vector<std::array<double, 3>>& centres,
                                    const std::vector<double>& volumes,
                                    const std::vector<std::array<double, 3>>& velocity);

}  // namespace autogdm
