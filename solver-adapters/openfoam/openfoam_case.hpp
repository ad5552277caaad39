#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// Everything needed to write an OpenFOAM v1912 case for the flow volume: mesh (blockMesh +
// snappyHexMesh on flow_volume.stl), boundary conditions, a steady simpleFoam k-epsilon solve or a
// transient pimpleFoam one. The case runs with plain OpenFOAM commands (see case/README).
struct FoamCaseSpec {
  std::filesystem::path case_dir;
  std::filesystem::path stl;         // flow_volume.stl with one solid per surface
  std::vector<std::string> patches;  // every solid name in the STL
  std::string inlet, outlet;
  double inlet_speed = 1.0;               // m/s into the domain
  double k_inlet = 0, epsilon_inlet = 0;  // from intensity and length scale
  std::array<double, 3> box_min{}, box_max{};
  double background_cell = 0.2;
  int surface_level = 1;
  int floor_level = 1;           // snappyHexMesh level of the floor and ceiling
  int cells_between_levels = 2;  // snappyHexMesh nCellsBetweenLevels
  // Cells of --surface-level within wall_band metres of band_stl (walls.stl: the walls and
  // obstacles as solids), a snappyHexMesh refinement region; 0 = none.
  double wall_band = 0;
  std::filesystem::path band_stl;
  bool snap = true;                 // snappyHexMesh's snapping phase
  bool exact_castellation = false;  // every surface on a face of the castellated mesh (recorded)
  std::array<double, 3> location_in_mesh{};
  double nu = 1e-5;
  // Solver
  std::string solver = "simpleFoam";  // or pimpleFoam
  std::string convection = "upwind";  // momentum convection: upwind or linearUpwind
  int iterations = 400;               // simpleFoam
  double residual = 1e-3;             // simpleFoam: stop when all initial residuals are below
  // simpleFoam watched from outside (autogdm solve): write U every `monitor_every` iterations,
  // no residualControl, and stop at once (without writing) when the file `stop_file` appears in
  // the case folder. 0 = a plain case stopping on its residuals (as the case stage writes it).
  int monitor_every = 0;
  std::string stop_file = "autogdm.stop";
  double relax_u = 0.9, relax_turbulence = 0.7;  // SIMPLEC under-relaxation
  double p_rel_tol = 0.2;                        // GAMG relative tolerance of p
  bool potential_init = false;                   // fvSolution gets potentialFoam's dictionaries
  double end_time = 10, delta_t = 0.01, write_interval = 1, max_courant = 5;  // pimpleFoam
  int processors = 1;

  // The mesh and boundary part (not the solver settings, which the solve sets): what the case
  // stage records for another boundary pair. The STL is named relative to the environment.
  Json to_json() const;
  static FoamCaseSpec from_json(const Json& j, const std::filesystem::path& environment);
};

// Inlet turbulence from intensity I and length scale L: k = 1.5 (U I)^2,
// epsilon = C_mu^(3/4) k^(3/2) / L with C_mu = 0.09.
void set_inlet_turbulence(FoamCaseSpec& spec, double intensity, double length_scale);
// The smallest k and epsilon OpenFOAM's k-epsilon model keeps apart from zero (its kMin and
// epsilonMin default to SMALL, 1e-15): an inlet below them starts a solve that divides by zero.
inline constexpr double kFoamTurbulenceFloor = 1e-15;
// Why OpenFOAM v1912 cannot take PATH (as a case folder or inside one), or empty: its fileName
// refuses whitespace, quotes and backslashes ("For debug level (= 2) > 1 this is considered
// fatal" from blockMesh), and control characters are refused with them. Checked on the absolute
// path, since OpenFOAM is given that.
std::string openfoam_path_problem(const std::filesystem::path& path);

void write_openfoam_case(const FoamCaseSpec& spec);
// Rewrites system/controlDict, fvSchemes, fvSolution and decomposeParDict for spec.solver.
void write_solver_dictionaries(const FoamCaseSpec& spec);

}  // namespace autogdm
