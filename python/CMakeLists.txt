# The Python package `autogdm` (python/autogdm + the _core extension) and the bridge that runs py:
# controllers inside autogdm bench (docs/python.md). Built for the system's python3.
# The interpreter was found with the dependencies (cmake/AutogdmDependencies.cmake).
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_Development.Embed_FOUND)
  message(WARNING "pybind11 not found (Debian: pybind11-dev python3-dev): no Python package, "
                  "no py: controllers")
  return()
endif()
set(Python_EXECUTABLE ${Python3_EXECUTABLE})
set(AUTOGDM_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "")

set(package_dir ${CMAKE_BINARY_DIR}/python/autogdm)
pybind11_add_module(autogdm_python_core src/module.cpp)
set_target_properties(autogdm_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(autogdm_python_core PRIVATE autogdm_bench_internals)

add_library(autogdm_python_bridge MODULE src/controller_bridge.cpp)
set_target_properties(autogdm_python_bridge PROPERTIES OUTPUT_NAME autogdm_python
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib CXX_VISIBILITY_PRESET hidden)
target_include_directories(autogdm_python_bridge PRIVATE
                           $<TARGET_PROPERTY:autogdm_bench_internals,INTERFACE_INCLUDE_DIRECTORIES>
                           $<TARGET_PROPERTY:autogdm_bench,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(autogdm_python_bridge PRIVATE pybind11::embed)
target_compile_definitions(autogdm_python_bridge PRIVATE
                           AUTOGDM_PYTHON_PACKAGE_BUILD="${CMAKE_BINARY_DIR}/python")

# The pure-Python part, copied beside _core so PYTHONPATH=build/python works without installing.
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/autogdm/*.py)
set(copied)
foreach(source ${package_sources})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${package_dir}/${name} COMMAND ${CMAKE_COMMAND} -E copy_if_different
                     ${source} ${package_dir}/${name} DEPENDS ${source})
  list(APPEND copied ${package_dir}/${name})
endforeach()
# Where the package finds the tools: the build's, or the installed ones.
file(GENERATE OUTPUT ${package_dir}/_paths.py CONTENT
     "BUILD_BIN = '${AUTOGDM_RUNTIME_DIR}'\nINSTALL_BIN = '${CMAKE_INSTALL_PREFIX}/bin'\n")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/installed_paths.py CONTENT
     "INSTALL_BIN = '${CMAKE_INSTALL_PREFIX}/bin'\n")
add_custom_target(autogdm_python_package ALL DEPENDS ${copied})

# Installed into the interpreter's site folder under the prefix (Debian: /usr/local/lib/
# python3.X/dist-packages), and the bridge into PREFIX/lib/autogdm.
if(NOT AUTOGDM_PYTHON_INSTALL_DIR)
  # Debian's interpreter reads PREFIX/lib/python3.X/dist-packages; others use site-packages.
  execute_process(COMMAND ${Python_EXECUTABLE} -c
                  "import sys, sysconfig; v = '%d.%d' % sys.version_info[:2]; p = '${CMAKE_INSTALL_PREFIX}'; print(p + '/lib/python' + v + '/dist-packages' if 'deb_system' in sysconfig.get_scheme_names() else sysconfig.get_path('platlib', 'posix_prefix', vars={'base': p, 'platbase': p}))"
                  OUTPUT_VARIABLE AUTOGDM_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
install(TARGETS autogdm_python_core LIBRARY DESTINATION ${AUTOGDM_PYTHON_INSTALL_DIR}/autogdm)
install(FILES ${package_sources} DESTINATION ${AUTOGDM_PYTHON_INSTALL_DIR}/autogdm)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/installed_paths.py
        DESTINATION ${AUTOGDM_PYTHON_INSTALL_DIR}/autogdm RENAME _paths.py)
install(TARGETS autogdm_python_bridge LIBRARY DESTINATION lib/autogdm)
