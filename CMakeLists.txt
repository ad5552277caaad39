cmake_minimum_required(VERSION 3.25)
project(autogdm VERSION 0.1.0 LANGUAGES C CXX)
# Before any find_package: a package config must not get to decide whether tests are built.
include(CTest)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# The Python module links the project's static libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AutogdmDependencies)

set(AUTOGDM_VERSION ${PROJECT_VERSION})
set(AUTOGDM_RUNTIME_DIR ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${AUTOGDM_RUNTIME_DIR})

add_subdirectory(formats)
add_subdirectory(solver-adapters)
add_subdirectory(pipeline)
add_subdirectory(benchmark)
add_subdirectory(datasets)
add_subdirectory(python)

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
