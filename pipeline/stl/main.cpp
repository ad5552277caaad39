#include "stl_stage.hpp"

int main(int argc, char** argv) {
  return autogdm::stage_main(autogdm::stl_stage(), argc, argv);
}
