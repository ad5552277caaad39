#include "solve_stage.hpp"

int main(int argc, char** argv) {
  return autogdm::stage_main(autogdm::solve_stage(), argc, argv);
}
