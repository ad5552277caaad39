#pragma once

#include "autogdm/pipeline/stage.hpp"

namespace autogdm {

// Stage disperse: filaments through wind.h5 -> gas.h5 (+ gas.xdmf).
const Stage& disperse_stage();

}  // namespace autogdm
