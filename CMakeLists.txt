cmake_minimum_required(VERSION 3.16)

# C must be enabled or find_package(ITK) fails on Debian 12 (Docs/Dependencies.md).
project(MTFluoroNav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/CMake)

if(Slicer_DIR)
  # ---------------------------------------------------------------- Slicer extension mode
  set(EXTENSION_NAME MTFluoroNav)
  set(EXTENSION_HOMEPAGE "https://github.com/mtfluoronav/MTFluoroNav")
  set(EXTENSION_CATEGORY "IGT")
  set(EXTENSION_CONTRIBUTORS "MTFluoroNav team")
  set(EXTENSION_DESCRIPTION "Magnetic-tracking-assisted, fluoroscopy-guided navigation: C-arm pose from fiducials, fluoro-CT registration, 2D and 3D needle navigation.")
  set(EXTENSION_ICONURL "")
  set(EXTENSION_SCREENSHOTURLS "")
  set(EXTENSION_DEPENDS "SlicerIGT SlicerOpenIGTLink")
  set(EXTENSION_BUILD_SUBDIRECTORY inner-build)
  set(SUPERBUILD_TOPLEVEL_PROJECT inner)
  find_package(Slicer REQUIRED)
  include(${Slicer_USE_FILE})
  mark_as_superbuild(Slicer_DIR)
  foreach(dep ${EXTENSION_DEPENDS} SlicerOpenCV)
    if(DEFINED ${dep}_DIR)
      mark_as_superbuild(${dep}_DIR)
    endif()
  endforeach()
  # The superbuild (SuperBuild.cmake) builds what Slicer does not bring (NLopt, Tesseract,
  # OpenCV unless SlicerOpenCV has it, Eigen, nlohmann/json), then configures this same
  # tree again as the inner build, with MTFluoroNav_SUPERBUILD off.
  option(${EXTENSION_NAME}_SUPERBUILD "Build ${EXTENSION_NAME} and the projects it depends on." ON)
  mark_as_advanced(${EXTENSION_NAME}_SUPERBUILD)
  if(${EXTENSION_NAME}_SUPERBUILD)
    include("${CMAKE_CURRENT_SOURCE_DIR}/SuperBuild.cmake")
    return()
  endif()
  # The inner build: the engine with Slicer's VTK and ITK and the superbuild's libraries
  # (MTFNDependencies); OpenIGTLink only through SlicerOpenIGTLink, at run time.
  set(MTFN_SLICER_MODE ON)
  include(GNUInstallDirs)
  include(MTFNDependencies)
  add_subdirectory(Logic)
  add_subdirectory(MRML)
  add_subdirectory(MTFluoroNavEngine)  # the hidden loadable module: logic, nodes, the vtkMTFN classes
  add_subdirectory(Widgets)
  add_subdirectory(MTFluoroNav)
  include(${Slicer_EXTENSION_GENERATE_CONFIG})
  include(${Slicer_EXTENSION_CPACK})
  return()
endif()

# ------------------------------------------------------------------ standalone mode
option(MTFN_BUILD_TESTING "Build the tests" ON)
option(MTFN_BUILD_BENCHMARKS "Build the benchmarks" ON)
set(MTFN_SLICER_MODE OFF)

if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -Wno-unused-parameter)
endif()

include(GNUInstallDirs)
# Installed binaries find the engine library next to them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

include(MTFNDependencies)
# -DMTFN_SANITIZE=address,undefined | thread, -DMTFN_FUZZ=ON (Docs/Reliability.md): before
# the first target, so that every compile and link gets the flags.
include(MTFNSanitizers)

add_subdirectory(Logic)
add_subdirectory(Apps/mtfn)

# ---- MRML nodes against MRMLCoreStandalone (Utilities/MRMLCoreStandalone/build.sh; build.sh
# passes MRMLCoreStandalone_DIR). Found before the bindings' VTK: its config finds all of VTK,
# whose imported targets must be defined here, at the top, with every dependency they name.
find_package(MRMLCoreStandalone QUIET
  HINTS "$ENV{MRML_STANDALONE_ROOT}/build" "$ENV{HOME}/.cache/mrmlcore-standalone-5.2.2/build")

# ---- Python bindings (VTK/ wrapped as the package mtfluoronav by Python/; Docs/Python.md).
# On by default where Debian's VTK 9 with its Python wrapping is found (libvtk9-dev,
# python3-vtk9); always with /usr/bin/python3, the interpreter python3-vtk9 is built for.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the bindings and their tests")
endif()
find_package(VTK 9 QUIET COMPONENTS CommonCore CommonDataModel CommonExecutionModel CommonMath Python WrappingPythonCore)
# Off by default in a sanitizer build: /usr/bin/python3 is not instrumented, so an ASan or
# TSan module cannot be loaded into it (without preloading the runtime).
if(VTK_FOUND AND NOT MTFN_SANITIZE)
  set(_mtfn_wrap_default ON)
else()
  set(_mtfn_wrap_default OFF)
endif()
option(MTFN_WRAP_PYTHON "Build the Python bindings (package mtfluoronav)" ${_mtfn_wrap_default})
if(MTFN_WRAP_PYTHON AND MTFN_SANITIZE)
  message(FATAL_ERROR "MTFN_SANITIZE: configure with -DMTFN_WRAP_PYTHON=OFF (the Python interpreter is not instrumented)")
endif()
if(MTFN_WRAP_PYTHON)
  if(NOT VTK_FOUND)
    message(FATAL_ERROR "MTFN_WRAP_PYTHON needs VTK 9 with Python wrapping (Debian: libvtk9-dev python3-vtk9): ${VTK_NOT_FOUND_MESSAGE}")
  endif()
  add_subdirectory(Python)
endif()
# ---- end of the Python bindings


if(MTFN_BUILD_TESTING)
  enable_testing()
  add_subdirectory(Testing)
  if(MTFN_WRAP_PYTHON)
    add_subdirectory(Testing/Python)  # the bindings' tests (with the Python bindings block above)
  endif()
endif()

# The MRML nodes (after enable_testing: their tests are ctest's; skipped, with the reason,
# without MRMLCoreStandalone).
add_subdirectory(MRML)

# A clang build (fuzzing, Docs/Reliability.md) compiles the ITK units with a shim.
mtfn_itk_clang_compat(mtfn_itk_io mtfnTestITKReference)

install(DIRECTORY Resources/Frames Resources/Phantoms Resources/MonitorLayouts Resources/Plus DESTINATION ${CMAKE_INSTALL_DATADIR}/mtfluoronav)
