add_library(autogdm_formats
  src/atomic_file.cpp
  src/chunk_encoder.cpp
  src/field_file.cpp
  src/field_sampler.cpp
  src/image_probe.cpp
  src/json_file.cpp
  src/number_format.cpp
  src/occupancy_image.cpp
  src/png_file.cpp
  src/sha256.cpp
  src/stl_file.cpp
  src/temp_files.cpp
  src/zstd_filter.cpp)
target_include_directories(autogdm_formats PUBLIC include)
target_link_libraries(autogdm_formats PUBLIC nlohmann_json::nlohmann_json autogdm_opencv
                      PRIVATE assimp::assimp autogdm_hdf5 autogdm_zstd ZLIB::ZLIB)

# The same filter as an HDF5 plugin for other programs (h5py, h5dump, ParaView).
add_library(h5zstd MODULE src/h5zstd_plugin.cpp src/zstd_filter.cpp)
target_link_libraries(h5zstd PRIVATE autogdm_hdf5 autogdm_zstd)
set_target_properties(h5zstd PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/hdf5-plugins)
set(AUTOGDM_HDF5_PLUGIN_DIR ${CMAKE_BINARY_DIR}/hdf5-plugins PARENT_SCOPE)
install(TARGETS h5zstd LIBRARY DESTINATION lib/hdf5/plugins)

add_executable(bench-gas-tensor benchmarks/gas_tensor_bench.cpp)
target_link_libraries(bench-gas-tensor PRIVATE autogdm_formats)
