add_subdirectory(core)

add_library(autogdm_envgen envgen/envgen_stage.cpp envgen/image_import.cpp envgen/layout_generator.cpp)
target_include_directories(autogdm_envgen PUBLIC envgen)
target_link_libraries(autogdm_envgen PUBLIC autogdm_pipeline_core)
add_executable(autogdm-envgen envgen/main.cpp)
target_link_libraries(autogdm-envgen PRIVATE autogdm_envgen)

add_library(autogdm_stl stl/boundary_loops.cpp stl/extrusion.cpp stl/mesh_check.cpp stl/stl_stage.cpp)
target_include_directories(autogdm_stl PUBLIC stl)
target_link_libraries(autogdm_stl PUBLIC autogdm_pipeline_core PRIVATE CGAL::CGAL)
add_executable(autogdm-stl stl/main.cpp)
target_link_libraries(autogdm-stl PRIVATE autogdm_stl)


add_library(autogdm_inspect inspect/field_summary.cpp)
target_include_directories(autogdm_inspect PUBLIC inspect)
target_link_libraries(autogdm_inspect PUBLIC autogdm_formats)
add_executable(autogdm-inspect inspect/main.cpp)
target_link_libraries(autogdm-inspect PRIVATE autogdm_inspect autogdm_pipeline_core CLI11::CLI11)

add_library(autogdm_render render/field_render.cpp)
target_include_directories(autogdm_render PUBLIC render)
target_link_libraries(autogdm_render PUBLIC autogdm_formats autogdm_opencv_video)
add_executable(autogdm-render render/main.cpp)
target_link_libraries(autogdm-render PRIVATE autogdm_render autogdm_pipeline_core CLI11::CLI11)

install(TARGETS autogdm-inspect autogdm-render RUNTIME DESTINATION bin)

add_library(autogdm_disperse disperse/disperse_stage.cpp disperse/filament_engine.cpp disperse/gaussian.cpp
            disperse/source_placement.cpp)
target_include_directories(autogdm_disperse PUBLIC disperse)
# The stamping kernel is built for several vector widths (target_clones); without contraction to
# fused multiply-adds every clone rounds the same, so gas.h5 does not depend on the CPU's vector unit.
set_source_files_properties(disperse/filament_engine.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(autogdm_disperse PUBLIC autogdm_pipeline_core)
add_executable(autogdm-disperse disperse/main.cpp)
target_link_libraries(autogdm-disperse PRIVATE autogdm_disperse)
install(TARGETS autogdm-disperse RUNTIME DESTINATION bin)
add_executable(bench-disperse disperse/benchmarks/disperse_bench.cpp)
target_link_libraries(bench-disperse PRIVATE autogdm_disperse)

add_library(autogdm_case case/case_stage.cpp case/openings.cpp)
target_include_directories(autogdm_case PUBLIC case)
target_link_libraries(autogdm_case PUBLIC autogdm_pipeline_core autogdm_openfoam)
add_executable(autogdm-case case/main.cpp)
target_link_libraries(autogdm-case PRIVATE autogdm_case)

add_library(autogdm_solve solve/solve_stage.cpp solve/convergence.cpp)
target_include_directories(autogdm_solve PUBLIC solve)
target_link_libraries(autogdm_solve PUBLIC autogdm_case autogdm_openfoam PRIVATE autogdm_opencv)
add_executable(autogdm-solve solve/main.cpp)
target_link_libraries(autogdm-solve PRIVATE autogdm_solve)

add_library(autogdm_import import/swarmulator_import.cpp)
target_include_directories(autogdm_import PUBLIC import)
target_link_libraries(autogdm_import PUBLIC autogdm_formats PRIVATE ZLIB::ZLIB)
add_executable(autogdm-import import/main.cpp)
target_link_libraries(autogdm-import PRIVATE autogdm_import autogdm_pipeline_core CLI11::CLI11)
install(TARGETS autogdm-import RUNTIME DESTINATION bin)

add_library(autogdm_stages front/stage_registry.cpp front/run_command.cpp)
target_include_directories(autogdm_stages PUBLIC front)
target_link_libraries(autogdm_stages PUBLIC autogdm_envgen autogdm_stl autogdm_case autogdm_solve autogdm_disperse PRIVATE CLI11::CLI11)
add_executable(autogdm front/main.cpp)
target_link_libraries(autogdm PRIVATE autogdm_stages)

install(TARGETS autogdm autogdm-envgen autogdm-stl autogdm-case autogdm-solve RUNTIME DESTINATION bin)
