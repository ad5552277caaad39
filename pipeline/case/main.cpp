#include "case_stage.hpp"

int main(int argc, char** argv) {
  return autogdm::stage_main(autogdm::case_stage(), argc, argv);
}
