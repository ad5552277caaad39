find_package(GTest QUIET)
if(NOT GTest_FOUND)
  autogdm_missing("GoogleTest" "libgtest-dev libgmock-dev")
endif()
include(GoogleTest)

add_library(autogdm_test_support INTERFACE)
target_include_directories(autogdm_test_support INTERFACE support)
target_compile_definitions(autogdm_test_support INTERFACE
  AUTOGDM_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  AUTOGDM_BIN_DIR="${AUTOGDM_RUNTIME_DIR}"
  AUTOGDM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AUTOGDM_HDF5_PLUGIN_DIR="${CMAKE_BINARY_DIR}/hdf5-plugins")
target_link_libraries(autogdm_test_support INTERFACE GTest::gtest_main autogdm_stages)

function(autogdm_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE autogdm_test_support)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

autogdm_test(formats_test unit/sha256_test.cpp unit/number_format_test.cpp unit/image_probe_test.cpp
             unit/stl_file_test.cpp)
target_link_libraries(formats_test PRIVATE assimp::assimp autogdm_opencv)
autogdm_test(field_file_test unit/field_file_test.cpp)
target_link_libraries(field_file_test PRIVATE autogdm_hdf5)
add_dependencies(field_file_test h5zstd)
autogdm_test(options_test unit/options_test.cpp unit/stage_inputs_test.cpp)
autogdm_test(envgen_test unit/occupancy_ops_test.cpp unit/envgen_test.cpp unit/image_import_test.cpp)
target_link_libraries(envgen_test PRIVATE autogdm_opencv)
autogdm_test(stl_test unit/stl_stage_test.cpp)
target_link_libraries(stl_test PRIVATE assimp::assimp autogdm_case)
autogdm_test(cli_test integration/cli_test.cpp)
add_dependencies(cli_test autogdm autogdm-envgen autogdm-stl)
autogdm_test(field_tools_test integration/field_tools_test.cpp)
target_link_libraries(field_tools_test PRIVATE autogdm_opencv_video)
add_dependencies(field_tools_test autogdm autogdm-inspect autogdm-render)
autogdm_test(disperse_test unit/disperse_test.cpp)
target_link_libraries(disperse_test PRIVATE autogdm_disperse autogdm_hdf5)
# Real OpenFOAM runs (tiny cases); they need the openfoam package (scripts/setup.sh).
autogdm_test(convergence_test unit/convergence_test.cpp)
target_link_libraries(convergence_test PRIVATE autogdm_solve)
autogdm_test(solve_test integration/solve_test.cpp unit/solve_commit_test.cpp)
target_link_libraries(solve_test PRIVATE autogdm_solve autogdm_disperse)
autogdm_test(bench_sim_test unit/bench_sim_test.cpp unit/bench_rules_test.cpp unit/sensors_test.cpp
             unit/report_test.cpp unit/suite_versions_test.cpp
             unit/controller_spec_test.cpp unit/sniffy_bug_fidelity_test.cpp)
target_link_libraries(bench_sim_test PRIVATE autogdm_bench_internals)
autogdm_test(import_test unit/import_test.cpp)
target_link_libraries(import_test PRIVATE autogdm_import autogdm_bench_internals ZLIB::ZLIB)
# Controller plug-ins for the benchmark's failure tests (and the C example, as a working one).
foreach(mode 1 2 3 4 5 6 7 8 9 10 11 12 13 14)
  add_library(misbehaving_controller_${mode} MODULE plugins/misbehaving_controller.c)
  target_compile_definitions(misbehaving_controller_${mode} PRIVATE MISBEHAVE=${mode})
  target_include_directories(misbehaving_controller_${mode} PRIVATE ${PROJECT_SOURCE_DIR}/benchmark/include)
  set_target_properties(misbehaving_controller_${mode} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-plugins)
endforeach()
# The confinement probe (issue 29): a lib: plug-in and the same attacks as an exec: program.
add_library(probe_controller MODULE plugins/probe_controller.c)
target_include_directories(probe_controller PRIVATE ${PROJECT_SOURCE_DIR}/benchmark/include)
set_target_properties(probe_controller PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-plugins)
add_executable(probe_controller_program plugins/probe_controller.c)
target_compile_definitions(probe_controller_program PRIVATE PROBE_PROGRAM=1)
target_include_directories(probe_controller_program PRIVATE ${PROJECT_SOURCE_DIR}/benchmark/include)
set_target_properties(probe_controller_program PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-plugins)
add_library(wrong_abi_controller MODULE plugins/wrong_abi_controller.c)
target_include_directories(wrong_abi_controller PRIVATE ${PROJECT_SOURCE_DIR}/benchmark/include)
set_target_properties(wrong_abi_controller PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-plugins)
autogdm_test(bench_test integration/bench_test.cpp)
target_link_libraries(bench_test PRIVATE autogdm_bench_internals)
target_compile_definitions(bench_test PRIVATE AUTOGDM_TEST_PLUGINS="${CMAKE_BINARY_DIR}/test-plugins"
                           AUTOGDM_EXAMPLE_PLUGINS="${CMAKE_BINARY_DIR}/examples")
add_dependencies(bench_test autogdm autogdm-bench spiral_controller wrong_abi_controller
                 probe_controller probe_controller_program)
foreach(mode 1 2 3 4 5 6 7 8 9 10 11 12 13 14)
  add_dependencies(bench_test misbehaving_controller_${mode})
endforeach()
autogdm_test(evolve_test unit/evolve_test.cpp integration/evolve_test.cpp)
target_link_libraries(evolve_test PRIVATE autogdm_evolution)
add_dependencies(evolve_test autogdm autogdm-evolve autogdm-bench spiral_controller)
# Real OpenFOAM on tiny environments (datasets/presets/tiny.yaml).
autogdm_test(dataset_test integration/dataset_test.cpp)
target_link_libraries(dataset_test PRIVATE autogdm_datasets)
add_dependencies(dataset_test autogdm autogdm-dataset autogdm-bench autogdm-envgen autogdm-stl autogdm-case
                 autogdm-solve autogdm-disperse)
# Ctrl-C during solve and disperse keeps the previous complete outputs (real OpenFOAM, tiny case).
add_test(NAME Cli.InterruptedSolveAndDisperseKeepThePreviousOutputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/interrupt_test.sh ${AUTOGDM_RUNTIME_DIR})
set_tests_properties(Cli.InterruptedSolveAndDisperseKeepThePreviousOutputs PROPERTIES TIMEOUT 300)
# Benchmark suites: built on first use, reused, bad suite files refused (real OpenFOAM, tiny).
add_test(NAME Bench.SuiteBuildsItsDatasetOnceAndRefusesBadSuites
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/suite_test.sh ${AUTOGDM_RUNTIME_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Bench.SuiteBuildsItsDatasetOnceAndRefusesBadSuites PROPERTIES TIMEOUT 600)
# The Slurm executor through a real local Slurm (scripts/slurm_local.sh); 77 = skipped.
add_test(NAME Dataset.SlurmExecutorBuildsThroughARealLocalSlurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/slurm_dataset_test.sh ${AUTOGDM_RUNTIME_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Dataset.SlurmExecutorBuildsThroughARealLocalSlurm PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
# The Python package and py: controllers (pytest, tests/python), when the package is built.
if(TARGET autogdm_python_core)
  add_test(NAME Python.Package
           COMMAND ${AUTOGDM_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Package PROPERTIES TIMEOUT 600 ENVIRONMENT
                       "PYTHONPATH=${CMAKE_BINARY_DIR}/python;AUTOGDM_SOURCE=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg"
                       DEPENDS "")
  add_test(NAME Python.Examples
           COMMAND ${AUTOGDM_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/quickstart.py
                   --out ${CMAKE_BINARY_DIR}/python-example)
  set_tests_properties(Python.Examples PROPERTIES TIMEOUT 300 ENVIRONMENT
                       "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg")
endif()
# Disk full during disperse (a small tmpfs; skipped without root).
if(TARGET autogdm_python_core)
  add_test(NAME Cli.DiskFullDuringDisperseFailsCleanly
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/disk_full_test.sh
                   ${AUTOGDM_RUNTIME_DIR} ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(Cli.DiskFullDuringDisperseFailsCleanly PROPERTIES TIMEOUT 120
                       SKIP_RETURN_CODE 77)
endif()
# Seeded mutation fuzzing of the readers of user input (floor plans, YAML, field files), bounded
# in time: each mutant must be read or refused with autogdm::Error, never crash (tests/fuzz).
add_executable(fuzz-inputs fuzz/fuzz_inputs.cpp)
target_include_directories(fuzz-inputs PRIVATE support)
target_link_libraries(fuzz-inputs PRIVATE autogdm_stages autogdm_import autogdm_bench_internals autogdm_opencv autogdm_hdf5
                      ZLIB::ZLIB)
# scripts/fuzz_long.sh builds it with Clang's libFuzzer instead (coverage-guided, long runs).
option(AUTOGDM_LIBFUZZER "build fuzz-inputs as a libFuzzer target (Clang, -fsanitize=fuzzer)" OFF)
if(AUTOGDM_LIBFUZZER)
  target_compile_definitions(fuzz-inputs PRIVATE AUTOGDM_LIBFUZZER)
  target_link_options(fuzz-inputs PRIVATE -fsanitize=fuzzer)
endif()
add_test(NAME Fuzz.ReadersReadOrRefuseMutatedInputsWithoutCrashing
         COMMAND fuzz-inputs --seconds 5 --seed 1)
set_tests_properties(Fuzz.ReadersReadOrRefuseMutatedInputsWithoutCrashing PROPERTIES TIMEOUT 200)
