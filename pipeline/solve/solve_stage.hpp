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
  // GADEN's openFoam_to_gaden (MAPIRlab/gaden, gaden_preprocessing): each CFD point goes to the
  // grid cell holding it, the last one listed winning, and a cell no point falls in keeps zero
  // wind. Where CFD cells are larger than grid cells most cells stay still: AutoGDM's published
  // winds (the "median 0 m/s" of its sets) come from this; offered to reproduce them.
  gaden,
};

// Resamples OpenFOAM cell data onto the regular grid by `method`; free cells without a value
// take the nearest one (in face steps through free cells; not with gaden); solid cells are zero.
std::vector<float> resample_to_grid(const Grid3& grid, const std::vector<uint8_t>& occupancy,
                                    const std::vector<std::array<double, 3>>& centres,
                                    const std::vector<double>& volumes,
                                    const std::vector<std::array<double, 3>>& velocity,
                                    Resample method);

// The solve's outputs replace the previous ones in a fixed order, with a journal, so that a kill at
// any point leaves the previous case (cfd/) and wind.h5 or the new ones, each pair complete:
//  0. (before) the new case complete in cfd.new/ (absent for --export-only), the new wind in
//     wind.new/ (wind.h5 and wind.xdmf, flushed);
//  1. the journal solve.commit written (flushed): from here on the new outputs win;
//  2. cfd/ renamed to cfd.old/;  3. cfd.new/ to cfd/;  4. wind.new/'s files over wind.h5 and
//     wind.xdmf;  5. the journal removed;  6. cfd.old/ removed;
// each rename followed by an fsync of the folder. AUTOGDM_FAULT_SOLVE_COMMIT=N (tests) kills the
// process right after step N.
void commit_solve_outputs(const std::filesystem::path& dir);
// What every solve does first: a commit with its journal is finished, one without is undone
// (cfd.new/ and wind.new/ removed; a cfd.old/ left by a run killed between the renames of the
// versions before the journal is put back when cfd/ is missing).
void recover_solve_outputs(const std::filesystem::path& dir);

}  // namespace autogdm
