#pragma once

#include <vector>

#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// The stages `autogdm run` drives, in the order of the stage catalog
// (autogdm/pipeline/stage_catalog.hpp); a new stage adds its Stage here and its name there.
const std::vector<const Stage*>& pipeline_stages();

}  // namespace autogdm
