# cmake -DSLICER_CMAKE_DIR=<Slicer 5.2.2 source>/CMake -DMTFN_SOURCE_DIR=<this tree>
#       -DWORK_DIR=<scratch folder> [-DOPENCV_CONFIG_DIR=<an OpenCV 4 config with every module>]
#       -P check.cmake
# The superbuild configured three ways with Slicer's own ExternalProjectDependency.cmake:
#   1. alone: every library an external project, in dependency order, and the inner build
#      given each one's <Name>_DIR, MTFluoroNav_SUPERBUILD off and Slicer_DIR;
#   2. with a SlicerOpenCV whose OpenCV has every module (OPENCV_CONFIG_DIR, e.g. Debian's):
#      no OpenCV project, the inner build given that OpenCV_DIR;
#   3. with a SlicerOpenCV whose OpenCV lacks freetype: OpenCV built after all.
# Nothing is downloaded or built. Exit status: 0 passed, 1 failed.
cmake_minimum_required(VERSION 3.16)
foreach(v SLICER_CMAKE_DIR MTFN_SOURCE_DIR WORK_DIR)
  if(NOT ${v})
    message(FATAL_ERROR "check.cmake: -D${v}=... is needed")
  endif()
endforeach()
set(driver ${CMAKE_CURRENT_LIST_DIR})
set(failures 0)

function(expect what condition)
  if(${condition})
    message(STATUS "ok: ${what}")
  else()
    message(STATUS "FAILED: ${what}")
    math(EXPR n "${failures} + 1")
    set(failures ${n} PARENT_SCOPE)
  endif()
endfunction()

# configure(<name> [-D...]) -> ${name}_dir, ${name}_summary, ${name}_cache (the inner build's
# initial cache as ExternalProject wrote it)
macro(configure name)
  set(${name}_dir ${WORK_DIR}/${name})
  file(REMOVE_RECURSE ${${name}_dir})
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${driver} -B ${${name}_dir} -DCMAKE_BUILD_TYPE=Release
                          -DSLICER_CMAKE_DIR=${SLICER_CMAKE_DIR} -DMTFN_SOURCE_DIR=${MTFN_SOURCE_DIR} ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(STATUS "FAILED: configure ${name}:\n${out}\n${err}")
    math(EXPR failures "${failures} + 1")
    set(${name}_summary "")
    set(${name}_cache "")
  else()
    message(STATUS "ok: configure ${name}")
    file(READ ${${name}_dir}/superbuild-summary.txt ${name}_summary)
    file(GLOB cache_files ${${name}_dir}/inner-prefix/tmp/inner-cache-*.cmake)
    if(cache_files)
      list(GET cache_files 0 f)
      file(READ ${f} ${name}_cache)
    else()
      set(${name}_cache "")
    endif()
  endif()
endmacro()

macro(expect_in name text needle)
  string(FIND "${text}" "${needle}" at)
  if(at EQUAL -1)
    expect("${name}: '${needle}'" FALSE)
  else()
    expect("${name}: '${needle}'" TRUE)
  endif()
endmacro()
macro(expect_not_in name text needle)
  string(FIND "${text}" "${needle}" at)
  if(at EQUAL -1)
    expect("${name}: no '${needle}'" TRUE)
  else()
    expect("${name}: no '${needle}'" FALSE)
  endif()
endmacro()

# A variable the inner build's initial cache sets (ExternalProject writes set(NAME "VALUE" CACHE TYPE ...)).
macro(expect_cache name text var type value)
  expect_in(${name} "${text}" "set(${var} \"${value}\" CACHE ${type} ")
endmacro()

# 1. Alone.
configure(alone)
expect_in(alone "${alone_summary}" "inner: Eigen3;NLopt;OpenCV;Tesseract;nlohmann_json;tessdata\n")
expect_in(alone "${alone_summary}" "Tesseract: Leptonica\n")
expect_in(alone "${alone_summary}" "OpenCV: OpenCV_contrib\n")
foreach(p NLopt Leptonica Eigen3 nlohmann_json)
  expect_in(alone "${alone_summary}" "${p}: \n")
endforeach()
expect_cache(alone "${alone_cache}" MTFluoroNav_SUPERBUILD BOOL OFF)
expect_cache(alone "${alone_cache}" NLopt_DIR PATH ${alone_dir}/NLopt-install/lib/cmake/nlopt)
expect_cache(alone "${alone_cache}" Tesseract_DIR PATH ${alone_dir}/Tesseract-install/lib/cmake/tesseract)
expect_cache(alone "${alone_cache}" Leptonica_DIR PATH ${alone_dir}/Leptonica-install/lib/cmake/leptonica)
expect_cache(alone "${alone_cache}" OpenCV_DIR PATH ${alone_dir}/OpenCV-install/lib/cmake/opencv4)
expect_cache(alone "${alone_cache}" Eigen3_DIR PATH ${alone_dir}/Eigen3-install/share/eigen3/cmake)
expect_cache(alone "${alone_cache}" nlohmann_json_DIR PATH ${alone_dir}/nlohmann_json-install/share/cmake/nlohmann_json)
expect_cache(alone "${alone_cache}" MTFN_TESSDATA_DIR PATH ${alone_dir}/tessdata)
expect_cache(alone "${alone_cache}" MTFN_OPENCV_FROM_SLICEROPENCV BOOL OFF)
expect_cache(alone "${alone_cache}" Slicer_DIR STRING ${alone_dir}/no-Slicer-build)
# The static, PIC builds the engine's shared library links.
file(GLOB nlopt_cache ${alone_dir}/NLopt-prefix/tmp/NLopt-cache-*.cmake)
if(nlopt_cache)
  file(READ ${nlopt_cache} c)
  expect_cache(alone-NLopt "${c}" BUILD_SHARED_LIBS BOOL OFF)
  expect_cache(alone-NLopt "${c}" CMAKE_POSITION_INDEPENDENT_CODE BOOL ON)
else()
  expect("alone: NLopt's initial cache written" FALSE)
endif()

# 2. and 3. With a SlicerOpenCV (a config file as SlicerOpenCV's build tree has one).
if(OPENCV_CONFIG_DIR)
  set(full ${WORK_DIR}/SlicerOpenCV-full)
  file(WRITE ${full}/SlicerOpenCVConfig.cmake "set(OpenCV_DIR \"${OPENCV_CONFIG_DIR}\")\nset(SlicerOpenCV_FOUND 1)\n")
  configure(with_slicer_opencv -DSlicerOpenCV_DIR=${full})
  expect_not_in(with_slicer_opencv "${with_slicer_opencv_summary}" "OpenCV:")
  expect_in(with_slicer_opencv "${with_slicer_opencv_summary}" "inner: Eigen3;NLopt;Tesseract;nlohmann_json;tessdata\n")
  expect_cache(with_slicer_opencv "${with_slicer_opencv_cache}" OpenCV_DIR PATH ${OPENCV_CONFIG_DIR})
  expect_cache(with_slicer_opencv "${with_slicer_opencv_cache}" MTFN_OPENCV_FROM_SLICEROPENCV BOOL ON)

  # An OpenCV without the contrib module freetype: the real config, less that module.
  set(partial ${WORK_DIR}/SlicerOpenCV-partial)
  file(WRITE ${partial}/opencv/OpenCVConfig.cmake
"list(FIND OpenCV_FIND_COMPONENTS freetype _at)
if(_at GREATER -1)
  set(OpenCV_FOUND FALSE)
  return()
endif()
include(\"${OPENCV_CONFIG_DIR}/OpenCVConfig.cmake\")
")
  file(WRITE ${partial}/SlicerOpenCVConfig.cmake "set(OpenCV_DIR \"${partial}/opencv\")\nset(SlicerOpenCV_FOUND 1)\n")
  configure(with_partial_opencv -DSlicerOpenCV_DIR=${partial})
  expect_in(with_partial_opencv "${with_partial_opencv_summary}" "OpenCV: OpenCV_contrib\n")
  expect_cache(with_partial_opencv "${with_partial_opencv_cache}" OpenCV_DIR PATH
               ${with_partial_opencv_dir}/OpenCV-install/lib/cmake/opencv4)
  expect_cache(with_partial_opencv "${with_partial_opencv_cache}" MTFN_OPENCV_FROM_SLICEROPENCV BOOL OFF)
endif()

if(failures GREATER 0)
  message(FATAL_ERROR "${failures} check(s) failed")
endif()
message(STATUS "superbuild checks passed")
