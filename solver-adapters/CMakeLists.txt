# One folder per CFD back-end behind SolverBackend (solver_backend.hpp); OpenFOAM v1912 is the one.
add_library(autogdm_openfoam openfoam/openfoam_case.cpp openfoam/openfoam_backend.cpp
            openfoam/process.cpp openfoam/foam_fields.cpp)
target_include_directories(autogdm_openfoam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} openfoam)
target_link_libraries(autogdm_openfoam PUBLIC autogdm_formats)
