#pragma once

#include <vector>

#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// The stages `autogdm run` drives, in pipeline order. A new stage adds itself here.
const std::vector<const Stage*>& pipeline_stages();

}  // namespace autogdm
