# Tesseract 5 (OCR of the C-arm monitor's overlay text, Logic/Monitor), LSTM engine; static,
# PIC; no training tools, no network or archive support. Its language data comes from
# External_tessdata.cmake.
set(proj Tesseract)
set(${proj}_DEPENDS Leptonica)
ExternalProject_Include_Dependencies(${proj} PROJECT_VAR proj DEPENDS_VAR ${proj}_DEPENDS)

if(${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  unset(Tesseract_DIR CACHE)
  find_package(Tesseract 5 REQUIRED NO_MODULE)
endif()
if(DEFINED Tesseract_DIR AND NOT EXISTS ${Tesseract_DIR})
  message(FATAL_ERROR "Tesseract_DIR variable is defined but corresponds to nonexistent directory")
endif()

if(NOT DEFINED Tesseract_DIR AND NOT ${SUPERBUILD_TOPLEVEL_PROJECT}_USE_SYSTEM_${proj})
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_REPOSITORY
    "https://github.com/tesseract-ocr/tesseract.git" QUIET)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_GIT_TAG
    "5.3.0" QUIET) # Debian 12's version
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
      -DCMAKE_INSTALL_LIBDIR:STRING=lib
      -DCMAKE_POSITION_INDEPENDENT_CODE:BOOL=ON
      -DBUILD_SHARED_LIBS:BOOL=OFF
      -DBUILD_TRAINING_TOOLS:BOOL=OFF
      -DBUILD_TESTS:BOOL=OFF
      -DSW_BUILD:BOOL=OFF
      -DOPENMP_BUILD:BOOL=OFF
      -DGRAPHICS_DISABLED:BOOL=ON
      -DDISABLE_ARCHIVE:BOOL=ON
      -DDISABLE_CURL:BOOL=ON
      -DENABLE_LTO:BOOL=OFF
      -DLeptonica_DIR:PATH=${Leptonica_DIR}
    DEPENDS ${${proj}_DEPENDS}
    )
  set(Tesseract_DIR ${EP_INSTALL_DIR}/lib/cmake/tesseract)
else()
  ExternalProject_Add_Empty(${proj} DEPENDS ${${proj}_DEPENDS})
endif()

mark_as_superbuild(${proj}_DIR:PATH)
mark_as_superbuild(Leptonica_DIR:PATH) # TesseractConfig.cmake finds Leptonica again
ExternalProject_Message(${proj} "${proj}_DIR:${${proj}_DIR}")
