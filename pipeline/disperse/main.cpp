#include "disperse_stage.hpp"

int main(int argc, char** argv) {
  return autogdm::stage_main(autogdm::disperse_stage(), argc, argv);
}
