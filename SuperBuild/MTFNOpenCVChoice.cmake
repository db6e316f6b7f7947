# Which OpenCV the extension uses. SlicerOpenCV's when it is given (SlicerOpenCV_DIR, as
# EXTENSION_DEPENDS or a -D brings it) and has every module the engine links; otherwise the
# superbuild builds one (External_OpenCV.cmake). Sets MTFN_OPENCV_FROM_SLICEROPENCV and, when
# true, OpenCV_DIR (passed to the inner build by mark_as_superbuild).
#
# The modules: core, imgproc, imgcodecs and calib3d everywhere; photo (inpainting) and dnn
# (the learned decomposition) in Logic/Decomposition; freetype (contrib, text of the monitor
# simulator) in Logic/Simulation.
set(MTFN_OPENCV_MODULES core imgproc imgcodecs calib3d photo dnn freetype)
set(MTFN_OPENCV_FROM_SLICEROPENCV OFF)
if(SlicerOpenCV_DIR)
  find_package(SlicerOpenCV QUIET NO_MODULE)
  if(SlicerOpenCV_FOUND AND OpenCV_DIR)
    find_package(OpenCV QUIET NO_MODULE COMPONENTS ${MTFN_OPENCV_MODULES} PATHS ${OpenCV_DIR} NO_DEFAULT_PATH)
    if(OpenCV_FOUND)
      set(MTFN_OPENCV_FROM_SLICEROPENCV ON)
      message(STATUS "MTFluoroNav: OpenCV ${OpenCV_VERSION} from SlicerOpenCV (${OpenCV_DIR})")
    else()
      message(STATUS "MTFluoroNav: SlicerOpenCV's OpenCV at ${OpenCV_DIR} lacks one of ${MTFN_OPENCV_MODULES}; building OpenCV")
      unset(OpenCV_DIR)
      unset(OpenCV_DIR CACHE)
    endif()
  else()
    message(STATUS "MTFluoroNav: SlicerOpenCV not found at ${SlicerOpenCV_DIR}; building OpenCV")
  endif()
endif()
if(MTFN_OPENCV_FROM_SLICEROPENCV)
  mark_as_superbuild(OpenCV_DIR:PATH)
endif()
