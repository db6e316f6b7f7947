# Leptonica, Tesseract's image library (the engine hands Tesseract pixels, so none of
# Leptonica's image codecs are built): static, PIC.
set(proj Leptonica)
set(${proj}_DEPENDS "")
ExternalProject_Include_Dependencies(${proj} PROJECT_VAR proj DEPENDS_VAR ${proj}_DEPENDS)

if(${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  unset(Leptonica_DIR CACHE)
  find_package(Leptonica REQUIRED NO_MODULE)
endif()
if(DEFINED Leptonica_DIR AND NOT EXISTS ${Leptonica_DIR})
  message(FATAL_ERROR "Leptonica_DIR variable is defined but corresponds to nonexistent directory")
endif()

if(NOT DEFINED Leptonica_DIR AND NOT ${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_REPOSITORY
    "https://github.com/DanBloomberg/leptonica.git" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_TAG
    "1.83.1" QUIET)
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
      -DCMAKE_BUILD_TYPE:STRING=${CMAKE_BUILD_TYPE}
      -DCMAKE_INSTALL_PREFIX:PATH=${EP_INSTALL_DIR}
      -DCMAKE_INSTALL_LIBDIR:STRING=lib
      -DCMAKE_POSITION_INDEPENDENT_CODE:BOOL=ON
      -DBUILD_SHARED_LIBS:BOOL=OFF
      -DBUILD_PROG:BOOL=OFF
      -DSW_BUILD:BOOL=OFF
      -DENABLE_ZLIB:BOOL=OFF
      -DENABLE_PNG:BOOL=OFF
      -DENABLE_GIF:BOOL=OFF
      -DENABLE_JPEG:BOOL=OFF
      -DENABLE_TIFF:BOOL=OFF
      -DENABLE_WEBP:BOOL=OFF
      -DENABLE_OPENJPEG:BOOL=OFF
    DEPENDS ${${proj}_DEPENDS}
    )
  set(Leptonica_DIR ${EP_INSTALL_DIR}/lib/cmake/leptonica)
else()
  ExternalProject_Add_Empty(${proj} DEPENDS ${${proj}_DEPENDS})
endif()

mark_as_superbuild(${proj}_DIR:PATH)
ExternalProject_Message(${proj} "${proj}_DIR:${${proj}_DIR}")
