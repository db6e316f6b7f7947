# Every external package, found in one place.
#
# Slicer mode (the extension's inner build): VTK, ITK and zlib are Slicer's; the rest comes
# from the superbuild (SuperBuild.cmake passes each <Name>_DIR), built static and linked
# into the engine's shared library, which keeps their symbols to itself.
if(MTFN_SLICER_MODE)
  find_package(Threads REQUIRED)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(nlohmann_json 3 REQUIRED NO_MODULE)
  find_package(OpenCV 4 REQUIRED NO_MODULE COMPONENTS core imgproc imgcodecs calib3d photo dnn freetype)
  find_package(ITK REQUIRED COMPONENTS
    ITKCommon ITKIOImageBase ITKIONRRD ITKIOMeta ITKIONIFTI ITKIOGDCM ITKIOPNG ITKIOTIFF ITKZLIB)
  find_package(NLopt 2.7 REQUIRED NO_MODULE)
  find_package(ZLIB REQUIRED)
  find_package(Tesseract REQUIRED NO_MODULE)
  # Logic/ links Tesseract by the name pkg-config gives it in the standalone build.
  if(NOT TARGET PkgConfig::TESSERACT)
    add_library(PkgConfig::TESSERACT INTERFACE IMPORTED)
    set_target_properties(PkgConfig::TESSERACT PROPERTIES INTERFACE_LINK_LIBRARIES Tesseract::libtesseract)
  endif()
  if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
    # The static libraries' symbols stay inside libmtfn (no clash with another OpenCV, e.g.
    # SlicerOpenCV's, in Slicer's process).
    add_link_options(LINKER:--exclude-libs,ALL)
  endif()
  return()
endif()

# Standalone mode. Debian 12 package names are listed in Utilities/debian-packages.txt.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# photo (inpainting) and dnn (the learned decomposition's ONNX model): Logic/Decomposition.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d photo dnn)
# ITK only for I/O; its headers stay in their own translation units because
# ITK 5.2 bundles Eigen 3.3 which clashes with the system Eigen 3.4 (Docs/Dependencies.md).
find_package(ITK REQUIRED COMPONENTS
  ITKCommon ITKIOImageBase ITKIONRRD ITKIOMeta ITKIONIFTI ITKIOGDCM ITKIOPNG ITKIOTIFF ITKZLIB)
# BOBYQA (fine registration stage).
find_package(NLopt 2.7 REQUIRED)
# zlib-compressed Plus sequence files (Logic/IO/PlusSequenceImages).
find_package(ZLIB REQUIRED)
# --- monitor input (issue 12): Tesseract for the overlay text (pkg-config only on
# Debian 12, Docs/Dependencies.md), OpenCV's FreeType module for the monitor-frame simulator.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TESSERACT REQUIRED IMPORTED_TARGET tesseract lept)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d freetype)
