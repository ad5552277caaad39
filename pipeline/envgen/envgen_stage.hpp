#pragma once

#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// Stage envgen: a procedural indoor environment (presets classic, cluttered, office) or a user's
// floor plan, normalised to occupancy.png (1 px = 1 cell) and recorded in env.json.
const Stage& envgen_stage();

}  // namespace autogdm
