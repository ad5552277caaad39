add_library(autogdm_formats
  src/atomic_file.cpp
  src/field_file.cpp
  src/field_sampler.cpp
  src/image_probe.cpp
  src/json_file.cpp
  src/number_format.cpp
  src/occupancy_image.cpp
  src/sha256.cpp
  src/stl_file.cpp)
target_include_directories(autogdm_formats PUBLIC include)
target_link_libraries(autogdm_formats PUBLIC nlohmann_json::nlohmann_json autogdm_opencv
                      PRIVATE assimp::assimp autogdm_hdf5 autogdm_zstd)
