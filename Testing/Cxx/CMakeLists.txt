# One test executable per engine area; a file Test<Area>*.cxx joins the executable of its area.
file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx)
set(_areas Geometry Volume IO Case Phantom DRR Simulation Detection Decomposition Pose Calibration Navigation Similarity Optimization Registration CLI)
foreach(_area ${_areas})
  set(_srcs ${_all})
  list(FILTER _srcs INCLUDE REGEX "/Test${_area}[^/]*\\.cxx$")
  if(_srcs)
    mtfn_add_gtest(mtfnTest${_area} ${_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/TestSupport.cxx)
  endif()
endforeach()

# Oracle 1.d's independent reference (ITK's landmark initializer) is compiled apart with
# ITK's include paths, which must not reach Eigen-using test code (DESIGN.md §6); it
# exchanges plain arrays (ITKLandmarkReference.h).
if(TARGET mtfnTestCalibration)
  add_library(mtfnTestITKReference STATIC ITKLandmarkReferenceITK.cxx)
  target_link_libraries(mtfnTestITKReference PRIVATE ${ITK_LIBRARIES} ITKTransform)
  target_link_libraries(mtfnTestCalibration PRIVATE mtfnTestITKReference)
endif()
