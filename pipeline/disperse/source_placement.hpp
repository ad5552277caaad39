#pragma once

#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"

namespace autogdm {

// "random", "random:N", or ';'-separated "point:x,y,z", "sphere:x,y,z,r", "box:x,y,z,sx,sy,sz"
// (metres). Random sources are drawn (seeded) at `height` among free cells of the region that
// reaches an outlet (so the plume can develop and leave), at least `clearance` metres from any
// wall horizontally. Throws for a source inside a wall or outside the grid, or no place to draw.
std::vector<GasSource> place_sources(const std::string& spec, const FieldMetadata& wind,
                                     double height, double clearance, uint64_t seed);

}  // namespace autogdm
