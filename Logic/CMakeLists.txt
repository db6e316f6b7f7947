# The engine: Slicer-free C++17, namespace mtfn.
# Each sub-folder is one responsibility; its sources are picked up here.
set(_engine_dirs Core Geometry Volume Case Phantom DRR Simulation Detection Decomposition Pose Calibration Navigation Similarity Optimization Registration Monitor Evaluation IO)

set(_sources)
foreach(_d ${_engine_dirs})
  file(GLOB _s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/*.cxx)
  list(APPEND _sources ${_s})
endforeach()
# Translation units that include ITK headers end in *ITK.cxx: they are compiled apart
# with ITK's include paths, which must never reach Eigen-using code (DESIGN.md §6).
set(_itk_sources ${_sources})
list(FILTER _itk_sources INCLUDE REGEX "ITK\\.cxx$")
list(FILTER _sources EXCLUDE REGEX "ITK\\.cxx$")

set(_itk_objects)
if(_itk_sources)
  add_library(mtfn_itk_io OBJECT ${_itk_sources})
  target_include_directories(mtfn_itk_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mtfn_itk_io PRIVATE ${ITK_LIBRARIES} opencv_core)
  set(_itk_objects $<TARGET_OBJECTS:mtfn_itk_io>)
endif()

add_library(mtfn SHARED ${_sources} ${_itk_objects})
# The sphere fit's AVX2 kernel, chosen at run time (Detection/SphereFitKernels.h): only
# that file is built with AVX2, the rest keeps the x86-64 baseline.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/Detection/SphereFitKernelsAVX2.cxx PROPERTIES COMPILE_OPTIONS "-mavx2")
  target_compile_definitions(mtfn PRIVATE MTFN_SPHERE_FIT_AVX2=1)
endif()
target_include_directories(mtfn PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/mtfluoronav>)
target_link_libraries(mtfn
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs NLopt::nlopt ${ITK_LIBRARIES})
# zlib: the compressed image data of Plus sequence files (IO/PlusSequenceImages.cxx).
target_link_libraries(mtfn PRIVATE ZLIB::ZLIB)
# --- monitor input (issue 12): Monitor/OverlayReader.cxx (Tesseract; dlsym for OpenMP),
# Simulation/MonitorFrameSimulator.cxx (FreeType text).
target_link_libraries(mtfn PRIVATE PkgConfig::TESSERACT opencv_freetype ${CMAKE_DL_LIBS})
target_compile_definitions(mtfn PUBLIC MTFN_VERSION="${PROJECT_VERSION}")
# Decomposition (Logic/Decomposition): inpainting (photo) and the optional learned model (dnn).
target_link_libraries(mtfn PRIVATE opencv_photo opencv_dnn)
set_target_properties(mtfn PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS mtfn LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mtfluoronav
  FILES_MATCHING PATTERN "*.h")

# ---- OpenIGTLink (standalone only; its own target mtfn_igtl, Logic/OpenIGTLink/CMakeLists.txt)
if(NOT MTFN_SLICER_MODE)
  add_subdirectory(OpenIGTLink)
endif()
