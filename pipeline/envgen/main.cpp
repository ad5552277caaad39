#include "envgen_stage.hpp"

int main(int argc, char** argv) {
  return autogdm::stage_main(autogdm::envgen_stage(), argc, argv);
}
