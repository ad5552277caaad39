#pragma once

#include "autogdm/pipeline/stage.hpp"
#include "openfoam_case.hpp"

namespace autogdm {

// Stage case: boundary selection and a complete OpenFOAM case in DIR/case/.
const Stage& case_stage();

// The case for a chosen inlet/outlet pair; `attempt` > 0 draws another pair (solve's retries).
struct CaseChoice {
  FoamCaseSpec spec;
  Json boundaries;  // what boundaries.json records
};
CaseChoice choose_case(const std::filesystem::path& dir, const OptionSet& case_options,
                       int attempt);

}  // namespace autogdm
