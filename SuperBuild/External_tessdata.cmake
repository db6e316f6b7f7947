# Tesseract's English LSTM model (tessdata_fast 4.1.0, the file Debian 12's tesseract-ocr-eng
# installs), downloaded into a folder the inner build installs beside the panel's resources
# (MTFN_TESSDATA_DIR); the panel points TESSDATA_PREFIX there.
set(proj tessdata)
set(${proj}_DEPENDS "")
ExternalProject_Include_Dependencies(${proj} PROJECT_VAR proj DEPENDS_VAR ${proj}_DEPENDS)

if(NOT DEFINED MTFN_TESSDATA_DIR)
  ExternalProject_SetIfNotDefined(${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_URL
    "https://github.com/tesseract-ocr/tessdata_fast/raw/4.1.0/eng.traineddata" QUIET)
  set(MTFN_TESSDATA_DIR ${CMAKE_BINARY_DIR}/${proj})
  ExternalProject_Add(${proj}
    ${${proj}_EP_ARGS}
    URL "${${SUPERBUILD_TOPLEVEL_PROJECT}_${proj}_URL}"
    DOWNLOAD_NAME eng.traineddata
    DOWNLOAD_DIR ${MTFN_TESSDATA_DIR}
    DOWNLOAD_NO_EXTRACT 1
    CONFIGURE_COMMAND ""
    BUILD_COMMAND ""
    INSTALL_COMMAND ""
    DEPENDS ${${proj}_DEPENDS}
    )
else()
  ExternalProject_Add_Empty(${proj} DEPENDS ${${proj}_DEPENDS})
endif()
ExternalProject_Message(${proj} "MTFN_TESSDATA_DIR:${MTFN_TESSDATA_DIR}")
