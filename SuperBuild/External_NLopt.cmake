# NLopt (BOBYQA, the fine registration stage; Logic/Optimization): static, PIC, C only.
set(proj NLopt)
set(${proj}_DEPENDS "")
ExternalProject_Include_Dependencies(${proj} PROJECT_VAR proj DEPENDS_VAR ${proj}_DEPENDS)

if(${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  unset(NLopt_DIR CACHE)
  find_package(NLopt 2.7 REQUIRED NO_MODULE)
endif()
if(DEFINED NLopt_DIR AND NOT EXISTS ${NLopt_DIR})
  message(FATAL_ERROR "NLopt_DIR variable is defined but corresponds to nonexistent directory")
endif()

if(NOT DEFINED NLopt_DIR AND NOT ${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_REPOSITORY
    "https://github.com/stevengj/nlopt.git" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_TAG
    "v2.7.1" QUIET) # Debian 12's version, which the standalone build is tested with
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
      -DCMAKE_BUILD_TYPE:STRING=${CMAKE_BUILD_TYPE}
      -DCMAKE_INSTALL_PREFIX:PATH=${EP_INSTALL_DIR}
      -DCMAKE_INSTALL_LIBDIR:STRING=lib
      -DCMAKE_POSITION_INDEPENDENT_CODE:BOOL=ON
      -DBUILD_SHARED_LIBS:BOOL=OFF
      -DNLOPT_CXX:BOOL=OFF
      -DNLOPT_FORTRAN:BOOL=OFF
      -DNLOPT_PYTHON:BOOL=OFF
      -DNLOPT_OCTAVE:BOOL=OFF
      -DNLOPT_MATLAB:BOOL=OFF
      -DNLOPT_GUILE:BOOL=OFF
      -DNLOPT_SWIG:BOOL=OFF
      -DNLOPT_TESTS:BOOL=OFF
    DEPENDS ${${proj}_DEPENDS}
    )
  set(NLopt_DIR ${EP_INSTALL_DIR}/lib/cmake/nlopt)
else()
  ExternalProject_Add_Empty(${proj} DEPENDS ${${proj}_DEPENDS})
endif()

mark_as_superbuild(${proj}_DIR:PATH)
ExternalProject_Message(${proj} "${proj}_DIR:${${proj}_DIR}")
