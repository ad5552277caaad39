#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "autogdm/formats/field_file.hpp"

namespace autogdm {

// Whether a box of grid cells holds a solid one, in constant time: 3-D prefix sums of the solid
// cells, (nz+1)(ny+1)(nx+1) counts (Crow 1984's summed-area table in three dimensions).
class SolidBoxes {
 public:
  SolidBoxes() = default;
  SolidBoxes(const Grid3& g, const std::vector<uint8_t>& occupancy)
      : px_(size_t(g.nx) + 1), py_(size_t(g.ny) + 1), prefix_(px_ * py_ * (size_t(g.nz) + 1), 0) {
    for (int k = 1; k <= g.nz; ++k)
      for (int j = 1; j <= g.ny; ++j)
        for (int i = 1; i <= g.nx; ++i)
          at(i, j, k) = uint32_t(occupancy[g.index(i - 1, j - 1, k - 1)] == kCellSolid) +
                        at(i - 1, j, k) + at(i, j - 1, k) + at(i, j, k - 1) - at(i - 1, j - 1, k) -
                        at(i - 1, j, k - 1) - at(i, j - 1, k - 1) + at(i - 1, j - 1, k - 1);
  }

  // Cells i0..i1, j0..j1, k0..k1, bounds included, all inside the grid.
  bool any(int i0, int i1, int j0, int j1, int k0, int k1) const {
    ++i1;
    ++j1;
    ++k1;
    int64_t sum = int64_t(at(i1, j1, k1)) - at(i0, j1, k1) - at(i1, j0, k1) - at(i1, j1, k0) +
                  at(i0, j0, k1) + at(i0, j1, k0) + at(i1, j0, k0) - at(i0, j0, k0);
    return sum > 0;
  }

 private:
  uint32_t& at(int i, int j, int k) {
    return prefix_[(size_t(k) * py_ + size_t(j)) * px_ + size_t(i)];
  }
  uint32_t at(int i, int j, int k) const {
    return prefix_[(size_t(k) * py_ + size_t(j)) * px_ + size_t(i)];
  }
  size_t px_ = 0, py_ = 0;
  std::vector<uint32_t> prefix_;
};

}  // namespace autogdm
