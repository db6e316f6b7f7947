# Configures (never builds) the extension's superbuild with Slicer 5.2.2's own superbuild
# machinery, standing in for what find_package(Slicer) and Slicer_USE_FILE give an extension:
# Slicer's CMake/ folder (SLICER_CMAKE_DIR) for ExternalProjectDependency.cmake and the
# variables the top-level CMakeLists.txt sets before including SuperBuild.cmake. check.cmake
# runs it and reads what ExternalProject generated (Docs/Slicer.md).
cmake_minimum_required(VERSION 3.16)
project(MTFluoroNav C CXX) # the extension's name: ${EXTENSION_NAME}_BINARY_DIR is this tree

foreach(v SLICER_CMAKE_DIR MTFN_SOURCE_DIR)
  if(NOT IS_DIRECTORY "${${v}}")
    message(FATAL_ERROR "${v} must name a folder (got '${${v}}')")
  endif()
endforeach()
set(EXTENSION_NAME MTFluoroNav)
set(EXTENSION_BUILD_SUBDIRECTORY inner-build)
set(SUPERBUILD_TOPLEVEL_PROJECT inner)
set(${EXTENSION_NAME}_SUPERBUILD ON) # the top-level option
set(EXTERNAL_PROJECT_DIR ${MTFN_SOURCE_DIR}/SuperBuild)
set(MTFN_SUPERBUILD_SOURCE_DIR ${MTFN_SOURCE_DIR})
list(APPEND CMAKE_MODULE_PATH ${SLICER_CMAKE_DIR})
include(ExternalProject)
include(ExternalProjectDependency)
set(Slicer_DIR ${CMAKE_BINARY_DIR}/no-Slicer-build)
mark_as_superbuild(Slicer_DIR)
include(${MTFN_SOURCE_DIR}/SuperBuild.cmake)

# What check.cmake compares: each external project's dependencies.
set(summary "")
foreach(t inner Eigen3 nlohmann_json NLopt Leptonica Tesseract tessdata OpenCV OpenCV_contrib)
  if(TARGET ${t})
    get_property(deps TARGET ${t} PROPERTY MANUALLY_ADDED_DEPENDENCIES)
    list(SORT deps)
    string(APPEND summary "${t}: ${deps}\n")
  endif()
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/superbuild-summary.txt "${summary}")
