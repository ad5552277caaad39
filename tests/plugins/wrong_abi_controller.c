/* A plug-in built for another ABI version: loading it must fail with a clear message. */
#include "autogdm/controller_abi.h"

const autogdm_controller_api* autogdm_controller(void) {
  static const autogdm_controller_api api = {
      AUTOGDM_CONTROLLER_ABI_VERSION + 1, "future", 0, 0, 0, 0};
  return &api;
}
