add_library(autogdm_datasets dataset.cpp build.cpp card.cpp verify.cpp publish.cpp executors.cpp)
target_include_directories(autogdm_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(autogdm_datasets PUBLIC autogdm_bench PRIVATE autogdm_opencv autogdm_hdf5 autogdm_zstd yaml-cpp)
add_executable(autogdm-dataset main.cpp)
target_link_libraries(autogdm-dataset PRIVATE autogdm_datasets autogdm_stages CLI11::CLI11 yaml-cpp)
install(TARGETS autogdm-dataset RUNTIME DESTINATION bin)

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/suites/ DESTINATION share/autogdm/suites)
