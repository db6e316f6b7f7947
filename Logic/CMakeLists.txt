# The engine: Slicer-free C++17, namespace mtfn. Each sub-folder is one area with one
# responsibility, built as its own object library; the shared library `mtfn` is all of them.
#
# The layering. An area links only the areas below it, and sees only their headers: each
# area has an include root that holds itself alone, and an area's compile gets the roots
# of the areas it links (directly or through them), so `#include "Registration/..."` in
# Detection/ is a compile error ("No such file"), not a review comment. The graph, each
# area with the areas it links directly (lowest first):
#
#   Core                                   errors, threads, CPU features, progress and cancel
#   Geometry      Core                     rigid transforms, the C-arm camera and its levels
#   Volume        Geometry                 the volume type
#   Case          Geometry                 a case's values, its input conditioning
#   Similarity    Core                     image similarity (PGNCC)
#   Optimization  Core                     CMA-ES, BOBYQA
#   Phantom       Case Volume              digital phantoms
#   DRR           Volume                   ray casting, the exact Siddon tracer
#   Detection     Geometry                 2D fiducial blobs
#   Pose          Case Detection           matching, DLT, PnP, the C-arm pose pipeline, layout check
#   Monitor       Pose                     the grabbed monitor: crop, overlay text (OCR), spacing
#   Simulation    Case DRR Monitor         the fluoroscopy and monitor-frame simulators
#   Calibration   Case Volume              pivot, paired points, CT spheres
#   Registration  Pose DRR Similarity Optimization   fluoro-CT registration
#   Decomposition Registration             artifact-free image and residual (fiducials, coils)
#   Conditioning  Decomposition Monitor    a grabbed monitor frame made ready (crop, OCR, pose, decomposition)
#   Navigation    Registration Conditioning  Eq. 1 roadmap, Eq. 2 3D chain, reslices, the live session
#   Evaluation    Registration Simulation Navigation Monitor   the experiments, tail statistics
#   IO            Evaluation Decomposition files of every area's values (the edge)
#
# Above the engine: the CLI (Apps/mtfn), then the bindings and the Slicer layer, which see
# every area through `mtfn`. A new folder in Logic/ must be added here (configure fails
# otherwise); a new dependency is a new name in its area's line below, which is the point:
# it is visible in review. Testing/Layering proves that an upward include fails.
include(MTFNLayers)

# area  areas it links (directly)
mtfn_area(Core)
mtfn_area(Geometry      Core)
mtfn_area(Volume        Geometry)
mtfn_area(Case          Geometry)
mtfn_area(Similarity    Core)
mtfn_area(Optimization  Core)
mtfn_area(Phantom       Case Volume)
mtfn_area(DRR           Volume)
mtfn_area(Detection     Geometry)
mtfn_area(Pose          Case Detection)
mtfn_area(Monitor       Pose)
mtfn_area(Simulation    Case DRR Monitor)
mtfn_area(Calibration   Case Volume)
mtfn_area(Registration  Pose DRR Similarity Optimization)
mtfn_area(Decomposition Registration)
mtfn_area(Conditioning  Decomposition Monitor)
mtfn_area(Navigation    Registration Conditioning)
mtfn_area(Evaluation    Registration Simulation Navigation Monitor)
mtfn_area(IO            Evaluation Decomposition)
# OpenIGTLink/ is not an area of mtfn: the network edge is its own library mtfn_igtl on top
# of mtfn (standalone only), built below.
mtfn_check_area_folders(${CMAKE_CURRENT_SOURCE_DIR} ${MTFN_AREAS} OpenIGTLink)

# What the areas use from outside. Eigen and OpenCV everywhere (the engine's value types);
# the rest only where it belongs: NLopt behind BOBYQA, JSON, image codecs and ITK in IO.
foreach(_a ${MTFN_AREAS})
  target_link_libraries(mtfn_${_a} PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d Threads::Threads)
endforeach()
target_link_libraries(mtfn_Optimization PRIVATE NLopt::nlopt)
target_link_libraries(mtfn_IO PUBLIC nlohmann_json::nlohmann_json PRIVATE opencv_imgcodecs ZLIB::ZLIB)
# Tesseract behind the overlay reader; FreeType text in the monitor-frame simulator;
# inpainting (photo) and the optional learned model (dnn) in the decomposition.
target_link_libraries(mtfn_Monitor PRIVATE PkgConfig::TESSERACT)
target_link_libraries(mtfn_Simulation PRIVATE opencv_freetype)
target_link_libraries(mtfn_Decomposition PRIVATE opencv_photo opencv_dnn)

# Translation units that include ITK headers end in *ITK.cxx: they are compiled apart
# with ITK's include paths, which must never reach Eigen-using code (Docs/Dependencies.md). They
# see the IO and Core roots only, without the areas' Eigen.
set(_itk_objects)
if(MTFN_IO_ITK_SOURCES)
  add_library(mtfn_itk_io OBJECT ${MTFN_IO_ITK_SOURCES})
  target_include_directories(mtfn_itk_io PRIVATE ${MTFN_AREA_ROOT_IO} ${MTFN_AREA_ROOT_Core})
  target_link_libraries(mtfn_itk_io PRIVATE ${ITK_LIBRARIES} opencv_core)
  set(_itk_objects $<TARGET_OBJECTS:mtfn_itk_io>)
endif()
foreach(_a ${MTFN_AREAS})
  if(MTFN_${_a}_ITK_SOURCES AND NOT _a STREQUAL "IO")
    message(FATAL_ERROR "Logic/${_a}: *ITK.cxx units belong in IO/ (ITK is for files only)")
  endif()
endforeach()

# The sphere fit's AVX2 kernel, chosen at run time (Detection/SphereFitKernels.h): only
# that file is built with AVX2, the rest keeps the x86-64 baseline.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/Detection/SphereFitKernelsAVX2.cxx PROPERTIES COMPILE_OPTIONS "-mavx2")
  target_compile_definitions(mtfn_Detection PRIVATE MTFN_SPHERE_FIT_AVX2=1)
endif()

set(_objects)
foreach(_a ${MTFN_AREAS})
  list(APPEND _objects $<TARGET_OBJECTS:mtfn_${_a}>)
endforeach()
add_library(mtfn SHARED ${_objects} ${_itk_objects})
# Users (the CLI, the tests, the bindings) see every area from the top of Logic/.
target_include_directories(mtfn PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/mtfluoronav>)
target_link_libraries(mtfn
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs NLopt::nlopt ${ITK_LIBRARIES}
          ZLIB::ZLIB PkgConfig::TESSERACT opencv_freetype opencv_photo opencv_dnn ${CMAKE_DL_LIBS})
target_compile_definitions(mtfn PUBLIC MTFN_VERSION="${PROJECT_VERSION}")
set_target_properties(mtfn PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS mtfn LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mtfluoronav
  FILES_MATCHING PATTERN "*.h")

# ---- OpenIGTLink (standalone only; its own target mtfn_igtl, Logic/OpenIGTLink/CMakeLists.txt)
if(NOT MTFN_SLICER_MODE)
  add_subdirectory(OpenIGTLink)
endif()
