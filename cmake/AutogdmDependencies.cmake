# Every dependency comes from a Debian package. A missing one stops the configure step with the
# package to install, so nobody has to guess from a linker error.
function(autogdm_missing what debian_package)
  message(FATAL_ERROR
    "autogdm: ${what} not found. Install the Debian package: apt-get install ${debian_package} "
    "(or run scripts/setup.sh, which installs everything).")
endfunction()

find_package(nlohmann_json 3.10 QUIET)
if(NOT nlohmann_json_FOUND)
  autogdm_missing("nlohmann-json" nlohmann-json3-dev)
endif()

find_package(CLI11 QUIET)
if(NOT CLI11_FOUND)
  autogdm_missing("CLI11" libcli11-dev)
endif()

find_package(yaml-cpp QUIET)
if(NOT yaml-cpp_FOUND)
  autogdm_missing("yaml-cpp" libyaml-cpp-dev)
endif()

find_package(CGAL QUIET)
if(NOT CGAL_FOUND)
  autogdm_missing("CGAL" "libcgal-dev libgmp-dev libmpfr-dev")
endif()

find_package(assimp QUIET)
if(NOT assimp_FOUND)
  autogdm_missing("assimp" libassimp-dev)
endif()

# Debian's split OpenCV packages (libopencv-imgproc-dev, ...) ship no CMake config; the
# monolithic libopencv-dev does. Accept either.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
if(OpenCV_FOUND)
  add_library(autogdm_opencv INTERFACE)
  target_include_directories(autogdm_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(autogdm_opencv INTERFACE ${OpenCV_LIBS})
else()
  find_path(AUTOGDM_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4)
  find_library(AUTOGDM_OPENCV_CORE opencv_core)
  find_library(AUTOGDM_OPENCV_IMGPROC opencv_imgproc)
  find_library(AUTOGDM_OPENCV_IMGCODECS opencv_imgcodecs)
  if(NOT AUTOGDM_OPENCV_INCLUDE OR NOT AUTOGDM_OPENCV_CORE OR NOT AUTOGDM_OPENCV_IMGPROC
     OR NOT AUTOGDM_OPENCV_IMGCODECS)
    autogdm_missing("OpenCV (core, imgproc, imgcodecs)"
                    "libopencv-imgproc-dev libopencv-imgcodecs-dev")
  endif()
  add_library(autogdm_opencv INTERFACE)
  target_include_directories(autogdm_opencv SYSTEM INTERFACE ${AUTOGDM_OPENCV_INCLUDE})
  target_link_libraries(autogdm_opencv INTERFACE ${AUTOGDM_OPENCV_IMGCODECS}
                        ${AUTOGDM_OPENCV_IMGPROC} ${AUTOGDM_OPENCV_CORE})
endif()
# Video (the render tool's MJPG output) only where it is used.
add_library(autogdm_opencv_video INTERFACE)
target_link_libraries(autogdm_opencv_video INTERFACE autogdm_opencv)
if(OpenCV_FOUND)
  target_link_libraries(autogdm_opencv_video INTERFACE opencv_videoio)
else()
  find_library(AUTOGDM_OPENCV_VIDEOIO opencv_videoio)
  if(NOT AUTOGDM_OPENCV_VIDEOIO)
    autogdm_missing("OpenCV videoio" libopencv-videoio-dev)
  endif()
  target_link_libraries(autogdm_opencv_video INTERFACE ${AUTOGDM_OPENCV_VIDEOIO})
endif()

find_package(HDF5 QUIET COMPONENTS C)
if(NOT HDF5_FOUND)
  autogdm_missing("HDF5 (C library)" libhdf5-dev)
endif()
add_library(autogdm_hdf5 INTERFACE)
target_include_directories(autogdm_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(autogdm_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(autogdm_hdf5 INTERFACE ${HDF5_DEFINITIONS})

find_package(zstd QUIET)
add_library(autogdm_zstd INTERFACE)
if(TARGET zstd::libzstd_shared)
  target_link_libraries(autogdm_zstd INTERFACE zstd::libzstd_shared)
else()
  find_path(AUTOGDM_ZSTD_INCLUDE zstd.h)
  find_library(AUTOGDM_ZSTD_LIBRARY zstd)
  if(NOT AUTOGDM_ZSTD_INCLUDE OR NOT AUTOGDM_ZSTD_LIBRARY)
    autogdm_missing("zstd" libzstd-dev)
  endif()
  target_include_directories(autogdm_zstd INTERFACE ${AUTOGDM_ZSTD_INCLUDE})
  target_link_libraries(autogdm_zstd INTERFACE ${AUTOGDM_ZSTD_LIBRARY})
endif()

# zlib: GADEN's result frames (autogdm import swarmulator).
find_package(ZLIB QUIET)
if(NOT ZLIB_FOUND)
  autogdm_missing("zlib" zlib1g-dev)
endif()

# Python: the package and py: controllers (python/), for the system interpreter, not a python3 that
# comes first in PATH (pyenv, conda): Debian's pybind11 and numpy are the system's.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module Development.Embed QUIET)

find_package(Pagmo QUIET)
if(NOT Pagmo_FOUND)
  autogdm_missing("pagmo2" libpagmo-dev)
endif()
