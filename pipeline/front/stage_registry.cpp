#include "stage_registry.hpp"

#include "../case/case_stage.hpp"
#include "../disperse/disperse_stage.hpp"
#include "../envgen/envgen_stage.hpp"
#include "../solve/solve_stage.hpp"
#include "../stl/stl_stage.hpp"

namespace autogdm {

const std::vector<const Stage*>& pipeline_stages() {
  static const std::vector<const Stage*> stages = {&envgen_stage(), &stl_stage(), &case_stage(),
                                                   &solve_stage(), &disperse_stage()};
  return stages;
}

}  // namespace autogdm
