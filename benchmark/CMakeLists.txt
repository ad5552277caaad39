add_library(autogdm_bench
  bench_runner.cpp controller_spec.cpp suite.cpp
  sim/sensors.cpp sim/sim_options.cpp sim/simulator.cpp sim/synthetic_environment.cpp
  sim/wall_map.cpp sim/world.cpp
  report/report.cpp report/statistics.cpp
  controllers/builtin.cpp controllers/params.cpp controllers/sniffy_bug.cpp controllers/sniffy_bug_prose.cpp controllers/pso.cpp
  controllers/ecoli.cpp controllers/random_walker.cpp controllers/dung_beetle.cpp
  controllers/surge_cast.cpp controllers/gradient.cpp
  controllers/surge_map.cpp
  plugins/lib_controller.cpp plugins/exec_controller.cpp plugins/python_controller.cpp
  report/plume.cpp)
target_include_directories(autogdm_bench PUBLIC include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The benchmark's own headers (sim/, controllers/, ...), for its executables, its tests and the
# Python bindings; other modules (datasets) see only include/, the public headers.
add_library(autogdm_bench_internals INTERFACE)
target_include_directories(autogdm_bench_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(autogdm_bench_internals INTERFACE autogdm_bench)
target_link_libraries(autogdm_bench PUBLIC autogdm_pipeline_core PRIVATE autogdm_opencv ${CMAKE_DL_LIBS})
# py: controllers: the Python bridge is looked for beside an installed tool, then in this build.
set_source_files_properties(plugins/python_controller.cpp PROPERTIES COMPILE_DEFINITIONS
                            AUTOGDM_PYTHON_BRIDGE_BUILD="${CMAKE_BINARY_DIR}/lib/libautogdm_python.so")
# py: --py-isolation host: the interpreter the Python package was built for, and this build's
# package (used when the running tool is this build's).
if(NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE python3)
endif()
set_source_files_properties(controller_spec.cpp PROPERTIES COMPILE_DEFINITIONS
                            "AUTOGDM_PYTHON_PACKAGE_BUILD=\"${CMAKE_BINARY_DIR}/python\";AUTOGDM_PYTHON_EXECUTABLE=\"${Python3_EXECUTABLE}\"")
# Suites are looked for in the source tree too, so a build runs `--suite NAME` without installing.
set_source_files_properties(suite.cpp PROPERTIES COMPILE_DEFINITIONS
                            AUTOGDM_SOURCE_SUITES="${PROJECT_SOURCE_DIR}/datasets/suites")

# lib: plug-ins run in this process, one per run (plugins/plugin_host.cpp).
add_executable(autogdm-plugin-host plugins/plugin_host.cpp)
target_include_directories(autogdm-plugin-host PRIVATE include)
target_link_libraries(autogdm-plugin-host PRIVATE ${CMAKE_DL_LIBS})
install(TARGETS autogdm-plugin-host RUNTIME DESTINATION bin)
set_property(SOURCE plugins/lib_controller.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             AUTOGDM_PLUGIN_HOST_BUILD="${AUTOGDM_RUNTIME_DIR}/autogdm-plugin-host")

add_executable(autogdm-bench main.cpp)
target_link_libraries(autogdm-bench PRIVATE autogdm_bench_internals)
add_dependencies(autogdm_bench autogdm-plugin-host)
install(TARGETS autogdm-bench RUNTIME DESTINATION bin)
install(FILES include/autogdm/controller_abi.h DESTINATION include/autogdm)

add_executable(bench-sim benchmarks/sim_bench.cpp)
target_link_libraries(bench-sim PRIVATE autogdm_bench_internals)

# The C plug-in example (examples/controllers/spiral_c.c), built so users and tests can run it.
add_library(spiral_controller MODULE ${PROJECT_SOURCE_DIR}/examples/controllers/spiral_c.c)
target_include_directories(spiral_controller PRIVATE include)
target_link_libraries(spiral_controller PRIVATE m)
set_target_properties(spiral_controller PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

# autogdm evolve (pagmo2).
add_library(autogdm_evolution evolution/evolution.cpp)
target_link_libraries(autogdm_evolution PUBLIC autogdm_bench_internals PRIVATE Pagmo::pagmo autogdm_opencv)
add_executable(autogdm-evolve evolution/evolve_main.cpp)
target_link_libraries(autogdm-evolve PRIVATE autogdm_evolution)
install(TARGETS autogdm-evolve RUNTIME DESTINATION bin)
