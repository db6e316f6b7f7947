# One test executable per engine area; a file Test<Area>*.cxx joins the executable of its area.
file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx)
set(_areas Geometry Volume IO Case Phantom DRR Simulation Detection Decomposition Pose Calibration Navigation Similarity Optimization Registration Evaluation Monitor CLI IGTL Failure)
foreach(_area ${_areas})
  set(_srcs ${_all})
  list(FILTER _srcs INCLUDE REGEX "/Test${_area}[^/]*\\.cxx$")
  if(_srcs)
    mtfn_add_gtest(mtfnTest${_area} ${_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/TestSupport.cxx)
  endif()
endforeach()

# Failure injection (Docs/BadInput.md): files, JSON, outputs, the network and cancellation;
# the network tests share the IGTL tests' scripted peers and run the CLI.
if(TARGET mtfnTestFailure)
  target_sources(mtfnTestFailure PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/TestIGTLSupport.cxx)
  add_dependencies(mtfnTestFailure mtfn_cli)
  if(TARGET mtfn_igtl)
    target_link_libraries(mtfnTestFailure PRIVATE mtfn_igtl)
  endif()
endif()

# Oracle 1.d's independent reference (ITK's landmark initializer) is compiled apart with
# ITK's include paths, which must not reach Eigen-using test code (Docs/Dependencies.md); it
# exchanges plain arrays (ITKLandmarkReference.h).
if(TARGET mtfnTestCalibration)
  add_library(mtfnTestITKReference STATIC ITKLandmarkReferenceITK.cxx)
  target_link_libraries(mtfnTestITKReference PRIVATE ${ITK_LIBRARIES} ITKTransform)
  target_link_libraries(mtfnTestCalibration PRIVATE mtfnTestITKReference)
endif()

# ---- OpenIGTLink (issue 13): the network library mtfn_igtl, libOpenIGTLink 1.11 as an
# independent implementation of the version-1 messages, and Debian's openigtlink-examples
# programs (shipped as sources) built here as real peers; the tests skip when absent.
if(TARGET mtfnTestIGTL)
  target_link_libraries(mtfnTestIGTL PRIVATE mtfn_igtl mtfn::OpenIGTLink ZLIB::ZLIB)
  add_dependencies(mtfnTestIGTL mtfn_cli)
  find_path(MTFN_IGTL_EXAMPLES_DIR Tracker/TrackerServer.cxx
    PATHS /usr/share/doc/openigtlink-examples/examples NO_DEFAULT_PATH)
  if(MTFN_IGTL_EXAMPLES_DIR)
    foreach(_ex Tracker/TrackerServer Imager/ImagerServer Receiver/ReceiveClient)
      get_filename_component(_name ${_ex} NAME)
      add_executable(igtlExample${_name} ${MTFN_IGTL_EXAMPLES_DIR}/${_ex}.cxx)
      target_link_libraries(igtlExample${_name} PRIVATE mtfn::OpenIGTLink Threads::Threads)
      target_compile_options(igtlExample${_name} PRIVATE -w)
      add_dependencies(mtfnTestIGTL igtlExample${_name})
      target_compile_definitions(mtfnTestIGTL PRIVATE MTFN_IGTL_${_name}="$<TARGET_FILE:igtlExample${_name}>")
    endforeach()
    target_compile_definitions(mtfnTestIGTL PRIVATE MTFN_IGTL_EXAMPLE_IMAGES="${MTFN_IGTL_EXAMPLES_DIR}/Imager/img")
  else()
    message(STATUS "openigtlink-examples sources not found: the interoperability tests will skip")
  endif()
endif()
