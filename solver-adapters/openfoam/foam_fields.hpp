#pragma once

#include <array>
#include <filesystem>
#include <vector>

namespace autogdm {

// The internalField of an OpenFOAM field file, ASCII or binary (as the FoamFile header says),
// (volScalarField or volVectorField), uniform or nonuniform; `cells` gives the length of a uniform
// field. Throws naming the file on bad input.
std::vector<std::array<double, 3>> read_foam_vectors(const std::filesystem::path& path,
                                                     size_t cells = 0);
std::vector<double> read_foam_scalars(const std::filesystem::path& path, size_t cells = 0);
// A labelList file such as processorN/constant/polyMesh/cellProcAddressing.
std::vector<long long> read_foam_labels(const std::filesystem::path& path);
// A vectorField list file such as constant/polyMesh/points.
std::vector<std::array<double, 3>> read_foam_points(const std::filesystem::path& path);

}  // namespace autogdm
