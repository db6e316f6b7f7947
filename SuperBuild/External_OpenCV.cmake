# OpenCV 4.6 (Debian 12's version) with the contrib module freetype, only the modules the
# engine links (SuperBuild/MTFNOpenCVChoice.cmake lists them, with calib3d's features2d and
# flann); static, PIC; image codecs PNG and TIFF from OpenCV's bundled sources. freetype needs
# FreeType and HarfBuzz on the build machine (Debian: libfreetype-dev libharfbuzz-dev); without
# them OpenCV leaves the module out and the inner configure says which is missing.
set(proj OpenCV)
set(${proj}_DEPENDS "")
ExternalProject_Include_Dependencies(${proj} PROJECT_VAR proj DEPENDS_VAR ${proj}_DEPENDS)

if(${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  unset(OpenCV_DIR CACHE)
  find_package(OpenCV 4 REQUIRED NO_MODULE COMPONENTS ${MTFN_OPENCV_MODULES})
endif()
if(DEFINED OpenCV_DIR AND NOT EXISTS ${OpenCV_DIR})
  message(FATAL_ERROR "OpenCV_DIR variable is defined but corresponds to nonexistent directory")
endif()

if(NOT DEFINED OpenCV_DIR AND NOT ${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_REPOSITORY
    "https://github.com/opencv/opencv.git" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_TAG
    "4.6.0" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_contrib_GIT_REPOSITORY
    "https://github.com/opencv/opencv_contrib.git" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_contrib_GIT_TAG
    "4.6.0" QUIET)

  # The contrib sources, only checked out (OpenCV builds the module from them).
  set(${proj}_contrib_SOURCE_DIR ${CMAKE_BINARY_DIR}/${proj}_contrib)
  ExternalProject_Add(${proj}_contrib
    GIT_REPOSITORY "${${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_contrib_GIT_REPOSITORY}"
    GIT_TAG "${${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_contrib_GIT_TAG}"
    SOURCE_DIR ${${proj}_contrib_SOURCE_DIR}
    CONFIGURE_COMMAND ""
    BUILD_COMMAND ""
    INSTALL_COMMAND ""
    )

  # Slicer's zlib where Slicer says which (its config passes ZLIB_* on), else OpenCV's own.
  if(ZLIB_LIBRARY AND ZLIB_INCLUDE_DIR)
    set(_zlib -DBUILD_ZLIB:BOOL=OFF -DZLIB_INCLUDE_DIR:PATH=${ZLIB_INCLUDE_DIR} -DZLIB_LIBRARY:FILEPATH=${ZLIB_LIBRARY})
  else()
    set(_zlib -DBUILD_ZLIB:BOOL=ON)
  endif()
  string(REPLACE ";" "," _modules "${MTFN_OPENCV_MODULES};features2d;flann")
  set(EP_SOURCE_DIR ${CMAKE_BINARY_DIR}/${proj})
  set(EP_BINARY_DIR ${CMAKE_BINARY_DIR}/${proj}-build)
  set(EP_INSTALL_DIR ${CMAKE_BINARY_DIR}/${proj}-install)
  ExternalProject_Add(${proj}
    ${${proj}_EP_ARGS}
    GIT_REPOSITORY "${${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_REPOSITORY}"
    GIT_TAG "${${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_TAG}"
    SOURCE_DIR ${EP_SOURCE_DIR}
    BINARY_DIR ${EP_BINARY_DIR}
    INSTALL_DIR ${EP_INSTALL_DIR}
    CMAKE_CACHE_ARGS
      -DCMAKE_C_COMPILER:FILEPATH=${CMAKE_C_COMPILER}
      -DCMAKE_C_FLAGS:STRING=${ep_common_c_flags}
      -DCMAKE_CXX_COMPILER:FILEPATH=${CMAKE_CXX_COMPILER}
      -DCMAKE_CXX_FLAGS:STRING=${ep_common_cxx_flags}
      -DCMAKE_CXX_STANDARD:STRING=${CMAKE_CXX_STANDARD}
      -DCMAKE_BUILD_TYPE:STRING=${CMAKE_BUILD_TYPE}
      -DCMAKE_INSTALL_PREFIX:PATH=${EP_INSTALL_DIR}
      -DCMAKE_POSITION_INDEPENDENT_CODE:BOOL=ON
      -DBUILD_SHARED_LIBS:BOOL=OFF
      -DBUILD_LIST:STRING=${_modules}
      -DOPENCV_EXTRA_MODULES_PATH:PATH=${${proj}_contrib_SOURCE_DIR}/modules
      -DBUILD_TESTS:BOOL=OFF
      -DBUILD_PERF_TESTS:BOOL=OFF
      -DBUILD_EXAMPLES:BOOL=OFF
      -DBUILD_DOCS:BOOL=OFF
      -DBUILD_opencv_apps:BOOL=OFF
      -DBUILD_JAVA:BOOL=OFF
      -DBUILD_opencv_python3:BOOL=OFF
      -DBUILD_PROTOBUF:BOOL=ON
      -DBUILD_PNG:BOOL=ON
      -DBUILD_TIFF:BOOL=ON
      ${_zlib}
      -DWITH_JPEG:BOOL=OFF
      -DWITH_WEBP:BOOL=OFF
      -DWITH_OPENJPEG:BOOL=OFF
      -DWITH_JASPER:BOOL=OFF
      -DWITH_OPENEXR:BOOL=OFF
      -DWITH_IPP:BOOL=OFF
      -DWITH_EIGEN:BOOL=OFF
      -DWITH_OPENCL:BOOL=OFF
      -DWITH_CUDA:BOOL=OFF
      -DWITH_GTK:BOOL=OFF
      -DWITH_QT:BOOL=OFF
      -DWITH_FFMPEG:BOOL=OFF
      -DWITH_GSTREAMER:BOOL=OFF
      -DWITH_V4L:BOOL=OFF
      -DWITH_ITT:BOOL=OFF
      -DOPENCV_GENERATE_PKGCONFIG:BOOL=OFF
    DEPENDS ${${proj}_DEPENDS} ${proj}_contrib
    )
  set(OpenCV_DIR ${EP_INSTALL_DIR}/lib/cmake/opencv4)
else()
  ExternalProject_Add_Empty(${proj} DEPENDS ${${proj}_DEPENDS})
endif()

mark_as_superbuild(${proj}_DIR:PATH)
ExternalProject_Message(${proj} "${proj}_DIR:${${proj}_DIR}")
