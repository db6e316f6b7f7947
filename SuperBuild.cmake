# The extension's superbuild (Slicer mode, -DSlicer_DIR=...): the libraries the engine needs
# that Slicer does not bring, each an external project of SuperBuild/External_<name>.cmake,
# then the extension itself as the "inner" project configured against them, the layout
# SlicerOpenIGTLink and SlicerRT use (Slicer's ExternalProjectDependency.cmake, included by
# Slicer_USE_FILE). Slicer brings VTK, ITK and zlib; SlicerOpenIGTLink, a run-time
# dependency of the panel, owns the OpenIGTLink connection (the engine's own client is not
# built in Slicer mode). Docs/Slicer.md says what has been verified of this.
#
# The libraries are built static and position-independent and linked into the engine's
# shared library, which keeps their symbols to itself (MTFNDependencies.cmake): nothing to
# package beside the extension, and no clash with another copy in Slicer's process (e.g.
# SlicerOpenCV's OpenCV).

set(ep_common_c_flags "${CMAKE_C_FLAGS_INIT} ${ADDITIONAL_C_FLAGS}")
set(ep_common_cxx_flags "${CMAKE_CXX_FLAGS_INIT} ${ADDITIONAL_CXX_FLAGS}")
if(NOT DEFINED MTFN_SUPERBUILD_SOURCE_DIR)
  set(MTFN_SUPERBUILD_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# OpenCV: SlicerOpenCV's where it has every module the engine uses, else our own build.
include(${CMAKE_CURRENT_LIST_DIR}/SuperBuild/MTFNOpenCVChoice.cmake)

set(proj ${SUPERBUILD_TOPLEVEL_PROJECT})
set(${proj}_DEPENDS Eigen3 nlohmann_json NLopt Tesseract tessdata)
if(NOT MTFN_OPENCV_FROM_SLICEROPENCV)
  list(APPEND ${proj}_DEPENDS OpenCV)
endif()

ExternalProject_Include_Dependencies(${proj}
  PROJECT_VAR proj
  SUPERBUILD_VAR ${EXTENSION_NAME}_SUPERBUILD
  )

ExternalProject_Add(${proj}
  ${${proj}_EP_ARGS}
  DOWNLOAD_COMMAND ""
  INSTALL_COMMAND ""
  SOURCE_DIR ${MTFN_SUPERBUILD_SOURCE_DIR}
  BINARY_DIR ${EXTENSION_BUILD_SUBDIRECTORY}
  CMAKE_CACHE_ARGS
    # Compiler settings
    -DCMAKE_C_COMPILER:FILEPATH=${CMAKE_C_COMPILER}
    -DCMAKE_C_FLAGS:STRING=${ep_common_c_flags}
    -DCMAKE_CXX_COMPILER:FILEPATH=${CMAKE_CXX_COMPILER}
    -DCMAKE_CXX_FLAGS:STRING=${ep_common_cxx_flags}
    -DCMAKE_CXX_STANDARD:STRING=${CMAKE_CXX_STANDARD}
    -DCMAKE_CXX_STANDARD_REQUIRED:BOOL=${CMAKE_CXX_STANDARD_REQUIRED}
    -DCMAKE_CXX_EXTENSIONS:BOOL=${CMAKE_CXX_EXTENSIONS}
    # Output directories
    -DCMAKE_RUNTIME_OUTPUT_DIRECTORY:PATH=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
    -DCMAKE_LIBRARY_OUTPUT_DIRECTORY:PATH=${CMAKE_LIBRARY_OUTPUT_DIRECTORY}
    -DCMAKE_ARCHIVE_OUTPUT_DIRECTORY:PATH=${CMAKE_ARCHIVE_OUTPUT_DIRECTORY}
    # Superbuild
    -D${EXTENSION_NAME}_SUPERBUILD:BOOL=OFF
    -DEXTENSION_SUPERBUILD_BINARY_DIR:PATH=${${EXTENSION_NAME}_BINARY_DIR}
    -DMTFN_OPENCV_FROM_SLICEROPENCV:BOOL=${MTFN_OPENCV_FROM_SLICEROPENCV}
    -DMTFN_TESSDATA_DIR:PATH=${MTFN_TESSDATA_DIR}
  DEPENDS
    ${${proj}_DEPENDS}
  )

ExternalProject_AlwaysConfigure(${proj})
