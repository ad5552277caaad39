configure_file(src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
add_library(autogdm_pipeline_core
  src/child_process.cpp
  src/environment.cpp
  src/log.cpp
  src/occupancy_ops.cpp
  src/option_set.cpp
  src/option_values.cpp
  src/stage.cpp
  src/stage_catalog.cpp
  src/yaml_json.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_include_directories(autogdm_pipeline_core PUBLIC include)
target_link_libraries(autogdm_pipeline_core PUBLIC autogdm_formats
                      PRIVATE CLI11::CLI11 yaml-cpp)
