#include "stage_registry.hpp"

#include <map>

#include "../case/case_stage.hpp"
#include "../disperse/disperse_stage.hpp"
#include "../envgen/envgen_stage.hpp"
#include "../solve/solve_stage.hpp"
#include "../stl/stl_stage.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/stage_catalog.hpp"

namespace autogdm {

const std::vector<const Stage*>& pipeline_stages() {
  static const std::vector<const Stage*> stages = [] {
    // The stage objects this build links; their order comes from the catalog.
    std::map<std::string, const Stage*> linked;
    for (const Stage* s :
         {&envgen_stage(), &stl_stage(), &case_stage(), &solve_stage(), &disperse_stage()})
      linked[s->name] = s;
    std::vector<const Stage*> out;
    for (const std::string& name : pipeline_stage_names()) {
      auto it = linked.find(name);
      if (it == linked.end())
        throw Error("internal: the stage catalog names stage " + name + ", which is not linked");
      out.push_back(it->second);
      linked.erase(it);
    }
    if (!linked.empty())
      throw Error("internal: stage " + linked.begin()->first + " is not in the stage catalog");
    return out;
  }();
  return stages;
}

}  // namespace autogdm
